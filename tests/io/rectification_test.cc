// The stereo rectification: a pair whose rectification is known by hand, the maps against the point
// function, and the rectification file's round trip and errors.
#include "io/rectification.h"

#include <cmath>
#include <iostream>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "io/error.h"
#include "io/simulate.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

// Two identical distortion-free pinhole cameras, the right one 60 mm along the left one's x axis and
// not rotated: rectification leaves both unrotated (R1 = R2 = I), gives both one focal length f' and
// P2(0, 3) = -f' 60. A point at (100, 50, 2000) mm is seen on one row, with disparity f' 60 / 2000.
TEST(Rectification, ParallelPinholePairByHand) {
  RigCalibration rig;
  rig.cameras["left"] = Camera::Make(CameraModelType::kPinhole, 640, 480, 500, 500, 319.5, 239.5, {0, 0, 0, 0, 0});
  rig.cameras["right"] = rig.cameras["left"];
  rig.T_left_right = Eigen::Matrix4d::Identity();
  (*rig.T_left_right)(0, 3) = 60.0;
  const Rectification rect = ComputeRectification(rig);
  EXPECT_LT(cv::norm(rect.R1, cv::Mat::eye(3, 3, CV_64F), cv::NORM_INF), 1e-12);
  EXPECT_LT(cv::norm(rect.R2, cv::Mat::eye(3, 3, CV_64F), cv::NORM_INF), 1e-12);
  const double f = rect.FocalPx();
  EXPECT_NEAR(rect.P2.at<double>(0, 0), f, 1e-9);
  EXPECT_NEAR(rect.P2.at<double>(0, 3), -60.0 * f, 1e-6);
  EXPECT_NEAR(rect.BaselineMm(), 60.0, 1e-9);
  EXPECT_GT(f, 450.0);  // no distortion: alpha 0 changes the focal length little
  EXPECT_LT(f, 550.0);
  Eigen::Vector2d pl, pr, rl, rr;
  ASSERT_TRUE(rig.cameras["left"].Project({100, 50, 2000}, &pl));
  ASSERT_TRUE(rig.cameras["right"].Project({40, 50, 2000}, &pr));  // X_right = X_left - (60, 0, 0)
  ASSERT_TRUE(RectifyPoint(rig.cameras["left"], rect.R1, rect.P1, pl, &rl));
  ASSERT_TRUE(RectifyPoint(rig.cameras["right"], rect.R2, rect.P2, pr, &rr));
  EXPECT_NEAR(rl.x() - rr.x(), f * 60.0 / 2000.0, 1e-9);
  EXPECT_NEAR(rl.y(), rr.y(), 1e-9);
  EXPECT_NEAR(rl.x(), f * 100.0 / 2000.0 + rect.P1.at<double>(0, 2), 1e-9);
  EXPECT_TRUE(rect.RectFromLeft().isIdentity(1e-12));
  // A pair of different models, or no pair at all, is refused by name.
  RigCalibration mixed = rig;
  mixed.cameras["right"] = Camera::Make(CameraModelType::kFisheye, 640, 480, 300, 300, 319.5, 239.5, {0, 0, 0, 0});
  EXPECT_THROW(ComputeRectification(mixed), Error);
  rig.T_left_right.reset();
  EXPECT_THROW(ComputeRectification(rig), Error);
}

// Each rectified pixel's source pixel in the maps (cv::initUndistortRectifyMap, CV_16SC2: 1/32 px
// steps) rectifies back onto that pixel by RectifyPoint, for both cameras of both shipped rigs.
void CheckMapsAgainstRectifyPoint(const std::string& scenario) {
  const Scenario sc = ReadScenario(test::ScenarioPath(scenario));
  const Rectification rect = ComputeRectification(sc.rig);
  for (const char* name : {"left", "right"}) {
    const Camera& cam = sc.rig.cameras.at(name);
    const cv::Mat& R = std::string(name) == "left" ? rect.R1 : rect.R2;
    const cv::Mat& P = std::string(name) == "left" ? rect.P1 : rect.P2;
    cv::Mat m1, m2, mx, my;
    RectificationMaps(cam, R, P, rect.size, &m1, &m2);
    ASSERT_EQ(m1.size(), rect.size);
    cv::convertMaps(m1, m2, mx, my, CV_32FC1);
    double worst = 0;
    int n = 0;
    for (int v = 0; v < rect.size.height; v += 37)
      for (int u = 0; u < rect.size.width; u += 41) {
        const Eigen::Vector2d src(mx.at<float>(v, u), my.at<float>(v, u));
        if (!cam.InImage(src, 1.0)) continue;
        Eigen::Vector2d back;
        ASSERT_TRUE(RectifyPoint(cam, R, P, src, &back)) << scenario << " " << name << " " << u << "," << v;
        worst = std::max(worst, (back - Eigen::Vector2d(u, v)).norm());
        ++n;
      }
    EXPECT_GT(n, 200) << scenario << " " << name;
    // The maps hold source pixels in 1/32 px steps; the rectified image magnifies a fisheye's
    // periphery, so a step grows there. Measured worst: pinhole 0.02-0.03 px, fisheye 0.066 (left)
    // and 0.071 px (right); a swapped R1 / R2 or P1 / P2 is pixels off.
    std::cout << scenario << " " << name << ": worst " << worst << " px over " << n << " pixels\n";
    EXPECT_LT(worst, 0.15) << scenario << " " << name;
  }
}

TEST(Rectification, MapsAgreeWithRectifyPointFisheye) { CheckMapsAgainstRectifyPoint("default"); }
TEST(Rectification, MapsAgreeWithRectifyPointPinhole) { CheckMapsAgainstRectifyPoint("pinhole-stereo"); }

TEST(Rectification, FileRoundTripAndErrors) {
  test::TempDir dir;
  const Scenario sc = ReadScenario(test::ScenarioPath("default"));
  const Rectification rect = ComputeRectification(sc.rig, 0.3, 1.2);
  WriteRectification(dir / "r.yaml", rect);
  const Rectification back = ReadRectification(dir / "r.yaml");
  EXPECT_EQ(back.size, rect.size);
  EXPECT_DOUBLE_EQ(back.balance, 0.3);
  EXPECT_DOUBLE_EQ(back.fov_scale, 1.2);
  for (const auto& [a, b] : {std::pair(&rect.R1, &back.R1), {&rect.R2, &back.R2}, {&rect.P1, &back.P1}, {&rect.P2, &back.P2}, {&rect.Q, &back.Q}})
    EXPECT_LE(cv::norm(*a, *b, cv::NORM_INF), 1e-12 * std::max(1.0, cv::norm(*a, cv::NORM_INF)));
  // The file alone, through FileStorage, as another program reads it.
  cv::FileStorage fs(dir / "r.yaml", cv::FileStorage::READ);
  const double baseline = sc.rig.T_left_right->topRightCorner<3, 1>().norm();
  EXPECT_NEAR(static_cast<double>(fs["baseline_mm"]), baseline, 1e-6);
  EXPECT_EQ(static_cast<int>(fs["map_width"]), 1280);
  // A missing or misshapen matrix, and a missing file, are errors naming the file.
  const std::string text = test::ReadText(dir / "r.yaml");
  const size_t p2 = text.find("P2:"), q = text.find("Q:");
  ASSERT_NE(p2, std::string::npos);
  ASSERT_NE(q, std::string::npos);
  test::WriteText(dir / "nop2.yaml", text.substr(0, p2) + text.substr(q));
  try {
    ReadRectification(dir / "nop2.yaml");
    ADD_FAILURE() << "no P2 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("nop2.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("P2"), std::string::npos) << e.what();
  }
  Rectification small = rect;
  small.R1 = cv::Mat::eye(2, 2, CV_64F);
  WriteRectification(dir / "small.yaml", small);
  EXPECT_THROW(ReadRectification(dir / "small.yaml"), Error);
  EXPECT_THROW(ReadRectification(dir / "missing.yaml"), Error);
}

}  // namespace
}  // namespace rigcal
