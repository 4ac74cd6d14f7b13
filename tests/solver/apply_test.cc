#include "solver/apply.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "io/calibration_file.h"
#include "io/error.h"
#include "io/simulate.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

// Correcting simulated wall maps with the true calibration: the true depth to the noise level.
TEST(Apply, CorrectDepthMapRecoversTrueDepth) {
  Scenario sc = ReadScenario(std::string(RIGCAL_SOURCE_DIR) + "/datasets/scenarios/default.yaml");
  const Eigen::Vector4d wall(0.0, 0.0, 1.0, 2000.0);
  cv::Mat1b id;
  const cv::Mat1d truth = TrueDepthMap(sc.rig, sc.depth, sc.board, nullptr, &wall, &id);
  const cv::Mat1w raw = MeasureDepth(truth, id, *sc.rig.depth, sc.depth, 3);
  const CorrectedDepth c = CorrectDepthMap(*sc.rig.depth, raw);
  EXPECT_EQ(c.out_of_range, 0);
  double sq_raw = 0, sq = 0;
  int n = 0;
  for (int v = 0; v < raw.rows; ++v)
    for (int u = 0; u < raw.cols; ++u) {
      EXPECT_EQ(raw(v, u) == 0, c.depth(v, u) == 0) << "0 stays 0, measurements stay measurements";
      if (raw(v, u) == 0) continue;
      sq_raw += std::pow(raw(v, u) - truth(v, u), 2);
      sq += std::pow(c.depth(v, u) - truth(v, u), 2);
      ++n;
    }
  const double noise = std::hypot(sc.depth.noise_mm_at_1m * 4.0, std::sqrt(2.0 / 12));  // noise, two roundings
  EXPECT_NEAR(std::sqrt(sq / n), noise, 0.1 * noise);
  EXPECT_GT(std::sqrt(sq_raw / n), 1.5 * noise);
  DepthCalibration small = *sc.rig.depth;
  small.distortion_map = cv::Mat1f::zeros(10, 10);
  EXPECT_THROW(CorrectDepthMap(small, raw), Error);
}

TEST(Apply, CorrectDepthCommandSkipsBadMapsAndGoesOn) {
  test::TempDir dir;
  Scenario sc = ReadScenario(std::string(RIGCAL_SOURCE_DIR) + "/datasets/scenarios/default.yaml");
  WriteCalibration(dir / "c.yaml", sc.rig);
  const Eigen::Vector4d wall(0.0, 0.0, 1.0, 1500.0);
  cv::Mat1b id;
  const cv::Mat1w raw = MeasureDepth(TrueDepthMap(sc.rig, sc.depth, sc.board, nullptr, &wall, &id), id, *sc.rig.depth, sc.depth, 4);
  ASSERT_TRUE(cv::imwrite(dir / "a.png", raw));
  ASSERT_TRUE(cv::imwrite(dir / "small.png", cv::Mat1w(48, 64, uint16_t(1000))));
  const auto r = test::Run(test::RigcalBinary() + " correct-depth " + (dir / "c.yaml") + " " + (dir / "a.png") + " " +
                           (dir / "small.png") + " " + (dir / "missing.png") + " --out " + (dir / "out"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("small.png: depth map is 64x48 but the calibration's D is 640x480"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("missing.png"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("corrected 1 of 3"), std::string::npos) << r.output;
  const cv::Mat out = cv::imread(dir / "out/a.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(out.type(), CV_16UC1);
  EXPECT_EQ(cv::norm(cv::Mat1w(out), CorrectDepthMap(*sc.rig.depth, raw).depth, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace rigcal
