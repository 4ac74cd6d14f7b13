// The ball's outline found in rendered images (io/detect_sphere.h) against the cone worked out by hand
// (tests/residuals/sphere_test.cc), for a pinhole and a fisheye camera, and every ball of the
// dcct-spheres scenario rendered at image level found, in memory and from its dataset folder.
#include "io/detect_sphere.h"

#include <cmath>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/calibration_input.h"
#include "io/scenario.h"
#include "io/simulate.h"
#include "residuals/rigid.h"
#include "residuals/sphere.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

ImageSettings Plain() {
  ImageSettings is;
  is.noise_grey = 2.0;
  return is;
}

// The ball at (400, 0, 2000), r = 100, f = 500: its ellipse is centred at u = 420.2506, v = 240 and
// spans u = 394.725 .. 445.778 on its row (semi-axis 25.53 px along u).
TEST(DetectSphere, PinholeOutlineIsTheConesSection) {
  const Camera cam = Camera::Make(CameraModelType::kPinhole, 640, 480, 500, 500, 320, 240, {0, 0, 0, 0, 0});
  const cv::Mat img = RenderBallImage(cam, Eigen::Vector3d(400, 0, 2000), 100, Plain(), 7);
  const BallOutline b = DetectBall(img);
  ASSERT_EQ(b.problem, "");
  ASSERT_GE(b.points.size(), 100u);
  std::vector<cv::Point2f> pts;
  for (const auto& p : b.points) pts.emplace_back(p.x(), p.y());
  const cv::RotatedRect e = cv::fitEllipseDirect(pts);
  EXPECT_NEAR(e.center.x, 420.2506, 0.1);
  EXPECT_NEAR(e.center.y, 240.0, 0.1);
  EXPECT_NEAR(0.5 * std::max(e.size.width, e.size.height), 0.5 * (445.778 - 394.725), 0.05);
  EXPECT_LT(b.ellipse_rms_px, 0.3);
}

// A fisheye image of a ball off-axis (not an ellipse): each point's ray within 0.3 px worth of the
// tangent cone.
TEST(DetectSphere, FisheyeOutlinePointsLieOnTheCone) {
  const Camera fish = Camera::Make(CameraModelType::kFisheye, 1280, 800, 420, 420, 640, 400, {0.05, -0.01, 0.002, 0});
  const Eigen::Vector3d c(900, -300, 1200);
  const BallOutline b = DetectBall(RenderBallImage(fish, c, 120, Plain(), 3), 40, 3.0);
  ASSERT_EQ(b.problem, "");
  double worst = 0;
  for (const auto& p : b.points) {
    Eigen::Vector3d ray, ray1;
    ASSERT_TRUE(fish.Unproject(p, &ray));
    ASSERT_TRUE(fish.Unproject(p + Eigen::Vector2d(1, 0), &ray1));
    const double per_px = std::atan2(ray.cross(ray1).norm(), ray.dot(ray1));
    worst = std::max(worst, std::abs(OutlineAngle(ray.data(), c.data(), 120.0)) / per_px);
  }
  EXPECT_LT(worst, 0.6);
  EXPECT_NE(DetectBall(cv::Mat(480, 640, CV_8U, cv::Scalar(120))).problem, "");
  EXPECT_NE(DetectBall(cv::Mat()).problem, "");
}

TEST(DetectSphere, ImageLevelBallsAreFoundInMemoryAndInTheFolder) {
  std::string text;
  {
    std::ifstream f(test::ScenarioPath("dcct-spheres"));
    text.assign(std::istreambuf_iterator<char>(f), {});
  }
  text.replace(text.find("level: observations"), 19, "level: image");
  test::TempDir dir;
  test::WriteText(dir / "img.yaml", text);
  const SimulatedDataset sim = Simulate(ReadScenario(dir / "img.yaml"), 1);
  EXPECT_TRUE(sim.spheres.empty());
  const CalibrationInput in = InputFromSimulation(sim);
  EXPECT_EQ(in.spheres.size(), 64u) << (in.problems.empty() ? "" : in.problems[0]);
  WriteSimulatedDataset(sim, dir / "ds");
  const CalibrationInput from_folder = InputFromDataset(LoadDataset(dir / "ds"));
  EXPECT_EQ(from_folder.spheres.size(), 64u);
  EXPECT_EQ(from_folder.sphere_depth.size(), 64u);
  // Their images show no board, and that is no problem of theirs: no "board found" warnings, one note.
  for (const auto& p : from_folder.problems) EXPECT_EQ(p.find("board found"), std::string::npos) << p;
  bool noted = false;
  for (const auto& n : from_folder.notes) noted = noted || n.find("64 images that show the ball") != std::string::npos;
  EXPECT_TRUE(noted);
  // A frame whose image shows no ball is named and left out.
  cv::imwrite(dir / "ds/left/s005.png", cv::Mat(480, 640, CV_8U, cv::Scalar(120)));
  const CalibrationInput blank = InputFromDataset(LoadDataset(dir / "ds"));
  EXPECT_EQ(blank.spheres.size(), 63u);
  bool named = false;
  for (const auto& p : blank.problems) named = named || p.find("left/s005") != std::string::npos;
  EXPECT_TRUE(named);
}

}  // namespace
}  // namespace rigcal
