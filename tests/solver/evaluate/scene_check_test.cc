#include "solver/evaluate/scene_check.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>

#include <gtest/gtest.h>

#include "io/error.h"
#include "io/simulate.h"
#include "residuals/rigid.h"
#include "solver/apply/fuse.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

// Sensor disparity a tilted plane's (20 to 40 px across), stereo the same plus 0.2 px noise; in the
// top left ninth of the view the sensor is 0.3 px off. Depth: fB = 20000 px mm, so 0.5-1 m.
TEST(SceneCheck, NamesTheRegionWhereStereoAndSensorDisagree) {
  const cv::Size size(300, 240);
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0, 0.2f);
  cv::Mat1f stereo(size), sigma(size, 0.25f), sensor(size);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      const float d = 20.0f + 20.0f * x / size.width;
      stereo(y, x) = d + noise(rng);
      sensor(y, x) = d + (x < 100 && y < 80 ? 0.3f : 0.0f);
    }
  SceneCheckOptions o;
  o.block_px = 20, o.min_blocks = 8, o.distance_edges_mm = {};
  SceneCheck check(size, 20000, o);
  check.Add(stereo, sigma, sensor, {});
  const SceneCheckResult r = check.Finish();
  std::cout << r.Markdown();
  ASSERT_EQ(r.groups.size(), 9u);
  EXPECT_FALSE(r.consistent);
  EXPECT_NEAR(r.limit, 3.2608, 1e-3);  // 1% over the 9 judged groups: the two-sided z of 0.01 / 9 (3.26 in tables)
  for (const SceneGroup& g : r.groups) {
    ASSERT_TRUE(g.judged) << g.region;
    if (g.region == "top left") {
      EXPECT_NEAR(g.mean_px, -0.3, 0.03);
      EXPECT_FALSE(g.consistent);
    } else {
      EXPECT_NEAR(g.mean_px, 0.0, 0.03) << g.region;
      EXPECT_TRUE(g.consistent) << g.region;
    }
  }
  // In depth: the top left has d = 20..26.7 px, Z = 20000 / d = 0.75..1 m, and the sensor's disparity
  // 0.3 px larger puts it nearer by Z^2 0.3 / fB: 8.4..15 mm. mean_mm (the sensor's depth minus the
  // stereo's) is that at the group's median depth, negative.
  for (const SceneGroup& g : r.groups) {
    if (g.region != "top left") continue;
    EXPECT_GT(g.depth_mm, 750);
    EXPECT_LT(g.depth_mm, 1000);
    EXPECT_NEAR(g.mean_mm, -0.3 * g.depth_mm * g.depth_mm / 20000, 0.1 * 0.3 * g.depth_mm * g.depth_mm / 20000);
  }
}

// The photometric shift: a smooth texture L(x, y), the right image R(x, y) = L(x + 10.3, y) (true
// disparity 10.3 px), the sensor saying 10.0: stereo minus sensor is +0.3 px in every region, and
// the check (a floor of 0.02 px) calls it inconsistent; with the sensor at 10.3 it is consistent.
// The right camera as bright (gain 1, offset 0) and as a real pair's other camera may be: gain 0.7
// and an offset of +25 grey levels (another exposure and lens vignetting at the block's scale). The
// shift against the sensor's disparity is the same, 0.3 px where the sensor says 10.0 for 10.3.
TEST(SceneCheck, PhotometricShiftMeasuresTheSensorsDisparityError) {
  const cv::Size size(300, 240);
  auto texture = [](double x, double y) { return 128 + 50 * std::sin(0.7 * x + 0.3 * y) + 40 * std::sin(0.23 * x - 0.5 * y); };
  for (const double gain : {1.0, 0.7}) {
    const double offset = gain == 1.0 ? 0.0 : 25.0;
    cv::Mat1b left(size), right(size);
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x) {
        left(y, x) = cv::saturate_cast<uchar>(texture(x, y));
        right(y, x) = cv::saturate_cast<uchar>(offset + gain * texture(x + 10.3, y));
      }
    const cv::Mat1f stereo(size, 10.3f), sigma(size, 0.25f);
    SceneCheckOptions o;
    o.block_px = 20, o.distance_edges_mm = {};
    for (const float said : {10.0f, 10.3f}) {
      SceneCheck check(size, 20000, o);
      check.Add(stereo, sigma, cv::Mat1f(size, said), {}, left, right);
      const SceneCheckResult r = check.Finish();
      ASSERT_EQ(r.groups.size(), 9u);
      for (const SceneGroup& g : r.groups) EXPECT_NEAR(g.mean_px, 10.3 - said, 0.02) << g.region << " sensor " << said << " gain " << gain;
      EXPECT_EQ(r.consistent, said == 10.3f) << said << " gain " << gain;
    }
  }
}

TEST(SceneCheck, LimitIsTheFamilysNormalQuantile) {
  EXPECT_NEAR(TwoSidedNormalQuantile(0.05), 1.959964, 1e-5);
  EXPECT_NEAR(TwoSidedNormalQuantile(0.01 / 18), 3.4524, 1e-4);  // 18 groups, 1% for the family
  EXPECT_THROW(SceneCheck(cv::Size(10, 10), 0, SceneCheckOptions()), Error);
  // Nothing to judge is not a pass.
  const SceneCheckResult none = SceneCheck(cv::Size(10, 10), 1000, SceneCheckOptions()).Finish();
  EXPECT_FALSE(none.consistent);
  EXPECT_NE(none.Summary().find("not judged"), std::string::npos) << none.Summary();
  SceneCheckOptions bad;
  bad.distance_edges_mm = {2000, 1000};
  EXPECT_FALSE(bad.Validate().empty());
}

// fusion-default (the paper's rig in textured scenes): with the true calibration the check is
// consistent on 5 seeds; with T_left_ir moved 3 mm along the view's axis, or turned 0.3 deg about the
// horizontal axis, it says so (8 frames each; seeds 1-2). What it does not see at that size (moves
// across the view and roll: a lateral move changes depth on slopes only, and depth edges are left
// out) is in docs/apply.md, "Scene check".
TEST(SceneCheck, FusionDefaultTrueIsConsistentMovedIsNot) {
  Scenario sc = ReadScenario(test::ScenarioPath("fusion-default"));
  sc.scene_frames.count = 8;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const SimulatedDataset sim = Simulate(sc, seed);
    const Rectification rect = ComputeRectification(sim.truth);
    auto run = [&](const Eigen::Matrix4d& move) {
      RigCalibration c = sim.truth;
      c.T_left_ir = move * *sim.truth.T_left_ir;
      const FusionPipeline p(c, rect, RegistrationOptions(), StereoOptions(), FusionOptions(), sc.depth.noise_mm_at_1m);
      SceneCheck check(rect.size, rect.FocalPx() * rect.BaselineMm(), SceneCheckOptions());
      for (const std::string& stem : sim.scene_stems) {
        const FusedFrame f = p.Run(sim.images.at("left").at(stem), sim.images.at("right").at(stem), sim.images.at("depth").at(stem));
        check.Add(f.stereo.disparity, f.stereo.sigma, f.sensor, {}, f.left_rect, f.right_rect);
      }
      return check.Finish();
    };
    const SceneCheckResult truth = run(Eigen::Matrix4d::Identity());
    std::cout << "seed " << seed << " truth: " << truth.Summary() << "\n";
    EXPECT_TRUE(truth.consistent) << seed;
    if (seed > 2) continue;
    const SceneCheckResult tz = run(MakeTransform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 3)));
    const SceneCheckResult rx = run(MakeTransform(RotationFromAxisAngle(Eigen::Vector3d(0.3 * M_PI / 180, 0, 0)), Eigen::Vector3d::Zero()));
    std::cout << "seed " << seed << " tz 3 mm: " << tz.Summary() << "\nseed " << seed << " rx 0.3 deg: " << rx.Summary() << "\n";
    EXPECT_FALSE(tz.consistent) << seed;
    EXPECT_FALSE(rx.consistent) << seed;
    if (seed > 1) continue;
    // A gross error (100 mm) is judged in as many groups as the truth, not left out as a disagreement
    // too large to align (the first version kept blocks within 1 px only: 6 of 12 groups judged).
    const SceneCheckResult gross = run(MakeTransform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 100)));
    std::cout << "seed 1 tz 100 mm: " << gross.Summary() << "\n";
    EXPECT_FALSE(gross.consistent);
    auto judged = [](const SceneCheckResult& r) { return std::count_if(r.groups.begin(), r.groups.end(), [](const SceneGroup& g) { return g.judged; }); };
    EXPECT_GE(judged(gross), judged(truth) - 2);
  }
}

}  // namespace
}  // namespace rigcal
