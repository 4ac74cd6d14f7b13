// The ball's depth residual in the sensor's measurement (residuals/sphere_depth_residual.h): values
// worked out by hand from the ray-sphere intersection and Herrera's conversion, derivatives against
// central differences.
#include "residuals/sphere_depth_residual.h"

#include <cmath>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "residuals/sphere.h"

namespace rigcal {
namespace {

// Centre (0, 0, 2000), r 100: the axis ray meets the ball at 1900 mm; the ray (0.03, 0, 1) at the
// smaller root of 1.0009 t^2 - 4000 t + 3990000 = 0, t = (2000 - sqrt(6409)) / 1.0009 = 1918.2174 (by
// hand); the ray (0.06, 0, 1) passes 119.78 mm from the centre, misses, and gives its closest
// approach's depth 2000 / 1.0036 = 1992.8258.
TEST(BallDepthAlongRay, MatchesTheIntersectionWorkedByHand) {
  const double c[3] = {0, 0, 2000};
  double z = 0;
  const double axis[3] = {0, 0, 1}, off[3] = {0.03, 0, 1}, miss[3] = {0.06, 0, 1};
  EXPECT_TRUE(BallDepthAlongRay(axis, c, 100.0, &z));
  EXPECT_NEAR(z, 1900.0, 1e-9);
  EXPECT_TRUE(BallDepthAlongRay(off, c, 100.0, &z));
  EXPECT_NEAR(z, 1918.2174, 1e-3);
  EXPECT_FALSE(BallDepthAlongRay(miss, c, 100.0, &z));
  EXPECT_NEAR(z, 1992.8258, 1e-3);
}

// A Kinect's disparity at the ball: the principal point's ray through a ball at (0, 0, 2000) in the
// depth camera's frame (R0 = I, dr = t = 0) meets it at 1900 mm, where c0 3.0946, c1 -0.0028 predict
// d = (1000 / 1900 - 3.0946) / -0.0028 = 917.2444; a measurement of 920 leaves 2.7556 / 0.7.
struct Fixture {
  const DepthModel& model = *FindDepthModel("herrera");
  std::vector<double> file = {3.0946, -0.0028, 0.0, 0.0};
  DepthGauge gauge = model.MakeGauge(file, DepthEncoding::kKinectDisparity);
  std::vector<double> solve = std::vector<double>(3);
  Fixture() {
    double k = 0;
    model.ToSolve(gauge, file, solve.data(), &k);
  }
};

TEST(BallMeasurementCost, PredictsHerrerasDisparityAtTheBall) {
  Fixture f;
  BallMeasurementCost cost({320, 240, 920.0}, 100.0, 0.7, Eigen::Matrix3d::Identity(), f.model, f.gauge);
  std::vector<double> k = {580, 580, 320, 240, 0, 0, 0, 0, 0};
  double dr[3] = {0, 0, 0}, t[3] = {0, 0, 0}, c[3] = {0, 0, 2000};
  const double* blocks[5] = {k.data(), dr, t, c, f.solve.data()};
  double r = 0;
  ASSERT_TRUE(cost.Evaluate(blocks, &r, nullptr));
  EXPECT_NEAR(r, (920.0 - (1000.0 / 1900.0 - 3.0946) / -0.0028) / 0.7, 1e-6);
  EXPECT_NEAR(r, 2.7556 / 0.7, 1e-3);
  // Behind the camera there is no prediction.
  c[2] = -2000;
  EXPECT_FALSE(cost.Evaluate(blocks, &r, nullptr));
}

// Off-axis (the pixel 0.33 of f from the principal point, where k3's r^6 shows), rotated and
// translated, through a distorted lens: every block's derivative (the nine
// pinhole intrinsics, dr, t, centre, the model's c0 and c1) against central differences.
TEST(BallMeasurementCost, JacobiansMatchCentralDifferences) {
  Fixture f;
  const Eigen::Matrix3d R0 = Eigen::AngleAxisd(0.01, Eigen::Vector3d(0.3, 0.5, 0.8).normalized()).toRotationMatrix();
  BallMeasurementCost cost({480, 350, 900}, 120.0, 0.7, R0, f.model, f.gauge);
  std::vector<double> k = {580, 581, 320, 240, -0.05, 0.12, 0.001, -0.002, -0.08};
  double dr[3] = {0.001, -0.002, 0.003}, t[3] = {-25, 1, 2}, c[3] = {575, 380, 2000};  // the ray meets the ball
  double* blocks[5] = {k.data(), dr, t, c, f.solve.data()};
  const int sizes[5] = {9, 3, 3, 3, 3};
  std::vector<std::vector<double>> J(5);
  double* jp[5];
  for (int b = 0; b < 5; ++b) J[b].assign(sizes[b], NAN), jp[b] = J[b].data();
  double r = 0;
  ASSERT_TRUE(cost.Evaluate(blocks, &r, jp));
  int compared = 0;
  for (int b = 0; b < 5; ++b)
    for (int i = 0; i < sizes[b]; ++i) {
      const double h = 1e-6 * std::max(1.0, std::abs(blocks[b][i])), save = blocks[b][i];
      double rp = 0, rm = 0;
      blocks[b][i] = save + h;
      ASSERT_TRUE(cost.Evaluate(blocks, &rp, nullptr));
      blocks[b][i] = save - h;
      ASSERT_TRUE(cost.Evaluate(blocks, &rm, nullptr));
      blocks[b][i] = save;
      const double numeric = (rp - rm) / (2 * h);
      EXPECT_NEAR(J[b][i], numeric, 1e-5 * (1 + std::abs(numeric))) << "block " << b << " parameter " << i;
      compared += numeric != 0.0;
    }
  EXPECT_GE(compared, 9 + 3 + 3 + 3 + 2);  // every parameter moves the residual (a1 does not: D is zero)
}

}  // namespace
}  // namespace rigcal
