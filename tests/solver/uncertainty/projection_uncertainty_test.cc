// The projection uncertainty (solver/uncertainty/projection_uncertainty.h) against its equations for a
// distortion-free pinhole camera.
#include "solver/uncertainty/projection_uncertainty.h"

#include <cmath>

#include <gtest/gtest.h>

#include "residuals/rigid.h"

namespace rigcal {
namespace {

// A distortion-free pinhole: u = fx x / z + cx, so du/dfx = (u - cx) / fx and du/dcx = 1.
TEST(ProjectionUncertainty, PinholeAgainstItsEquations) {
  RigCalibration calib;
  calib.cameras["left"] = Camera::Make(CameraModelType::kPinhole, 640, 480, 500, 500, 320, 240, {0, 0, 0, 0, 0});
  calib.cameras["right"] = calib.cameras["left"];
  calib.T_left_right = MakeTransform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(60, 0, 0));
  MarginalCovariance cov;
  for (const char* cam : {"left", "right"})
    for (const auto& n : IntrinsicNames(CameraModelType::kPinhole)) cov.names.push_back(std::string(cam) + "." + n);
  for (const auto& n : TransformParameterNames("T_right_left")) cov.names.push_back(n);
  const int q = static_cast<int>(cov.names.size());
  cov.covariance = Eigen::MatrixXd::Zero(q, q);
  cov.determined.assign(q, 1);
  cov.covariance(cov.Find("left.fx"), cov.Find("left.fx")) = 0.1 * 0.1;
  cov.covariance(cov.Find("right.cx"), cov.Find("right.cx")) = 0.05 * 0.05;
  cov.covariance(cov.Find("T_right_left.tx"), cov.Find("T_right_left.tx")) = 0.2 * 0.2;
  const CameraProjectionUncertainty left = ProjectionUncertainty(calib, "left", cov, 16);
  ASSERT_TRUE(left.ok) << left.problem;
  // Probe top-left at (0.05 * 640, 0.05 * 480) = (32, 24): |u - cx| / fx * 0.1 = 288 / 500 * 0.1.
  for (double s : left.at.at("top-left")) EXPECT_NEAR(s, 288.0 / 500 * 0.1, 1e-9);
  for (double s : left.at.at("centre")) EXPECT_NEAR(s, 0.5 * 0.1 / 500, 1e-9);  // the centre probe is at u = 319.5
  // Right: cx shifts every pixel by 0.05; tx moves a point at distance Z by fx tx / Z px, nothing at infinity.
  const CameraProjectionUncertainty right = ProjectionUncertainty(calib, "right", cov, 16);
  ASSERT_TRUE(right.ok) << right.problem;
  const std::vector<double>& c = right.at.at("centre");
  EXPECT_NEAR(c[0], std::hypot(0.05, 500 * 0.2 / 1000.0), 1e-6);
  EXPECT_NEAR(c[1], std::hypot(0.05, 500 * 0.2 / 3000.0), 1e-6);
  EXPECT_NEAR(c[2], 0.05, 1e-9);
  // An undetermined parameter: no numbers, and the reason.
  cov.determined[cov.Find("left.k1")] = 0;
  const CameraProjectionUncertainty none = ProjectionUncertainty(calib, "left", cov, 16);
  EXPECT_FALSE(none.ok);
  EXPECT_NE(none.problem.find("left.k1"), std::string::npos);
}

}  // namespace
}  // namespace rigcal
