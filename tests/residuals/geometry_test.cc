// Planes: FitPlane, FitPlaneAlongRays and DepthAlongRay against planes written down by hand, and their
// edge cases.
#include "residuals/geometry.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace rigcal {
namespace {

// Points of z = 1000 + 0.5 x on a grid: the normal is (-0.5, 0, 1) / sqrt(1.25), oriented so that
// d = 1000 / sqrt(1.25) = 894.4272 mm is positive.
std::vector<Eigen::Vector3d> TiltedPlanePoints() {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) {
      const double x = -300 + 60 * i, y = -200 + 45 * j;
      pts.emplace_back(x, y, 1000 + 0.5 * x);
    }
  return pts;
}

TEST(FitPlane, ExactPlaneByHand) {
  Plane p;
  ASSERT_TRUE(FitPlane(TiltedPlanePoints(), &p));
  const Eigen::Vector3d n = Eigen::Vector3d(-0.5, 0, 1) / std::sqrt(1.25);
  EXPECT_LT((p.n - n).norm(), 1e-12);
  EXPECT_NEAR(p.d, 894.427191, 1e-6);
  EXPECT_NEAR(p.rms_mm, 0.0, 1e-9);
  EXPECT_EQ(p.points, 100);
  // Three points are enough: z = 2000 - y (n = (0, 1, 1) / sqrt 2, d = 2000 / sqrt 2).
  ASSERT_TRUE(FitPlane({{0, 0, 2000}, {100, 0, 2000}, {0, 100, 1900}}, &p));
  EXPECT_LT((p.n - Eigen::Vector3d(0, 1, 1) / std::sqrt(2.0)).norm(), 1e-12);
  EXPECT_NEAR(p.d, 1414.213562, 1e-6);
  EXPECT_EQ(p.points, 3);
}

// The normal points away from the origin whichever side the plane lies on.
TEST(FitPlane, NormalOrientedAwayFromTheOrigin) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) pts.emplace_back(10.0 * i, 10.0 * j, -800.0);
  Plane p;
  ASSERT_TRUE(FitPlane(pts, &p));
  EXPECT_LT((p.n - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
  EXPECT_NEAR(p.d, 800.0, 1e-9);
}

// Residuals of +-1 mm alternate over the grid (RMS exactly 1); one point 50 mm off the plane. Without
// outlier rejection it is kept (101 points, RMS near sqrt((100 + 2500) / 101) = 5.1); with 3 sigmas it
// is dropped and the plane and RMS are those of the 100 points.
TEST(FitPlane, OutliersDroppedOnlyWhenAsked) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) pts.emplace_back(-300 + 60 * i, -200 + 45 * j, 1500 + ((i + j) % 2 ? 1.0 : -1.0));
  pts.emplace_back(0, 0, 1550);
  Plane all, robust;
  ASSERT_TRUE(FitPlane(pts, &all));
  EXPECT_EQ(all.points, 101);
  EXPECT_GT(all.rms_mm, 4.0);
  EXPECT_LT(all.rms_mm, 5.2);
  ASSERT_TRUE(FitPlane(pts, &robust, 3.0));
  EXPECT_EQ(robust.points, 100);
  EXPECT_NEAR(robust.rms_mm, 1.0, 1e-9);
  EXPECT_LT((robust.n - Eigen::Vector3d::UnitZ()).norm(), 1e-9);
  EXPECT_NEAR(robust.d, 1500.0, 1e-9);
}

TEST(FitPlane, TooFewCollinearOrCoincidentPointsFail) {
  Plane p;
  EXPECT_FALSE(FitPlane({}, &p));
  EXPECT_FALSE(FitPlane({{0, 0, 1000}, {1, 0, 1000}}, &p));
  EXPECT_FALSE(FitPlane({{0, 0, 1000}, {1, 1, 1001}, {2, 2, 1002}, {5, 5, 1005}}, &p)) << "collinear";
  EXPECT_FALSE(FitPlane(std::vector<Eigen::Vector3d>(10, Eigen::Vector3d(1, 2, 3)), &p)) << "one point ten times";
}

TEST(FitPlaneAlongRays, ExactPlaneByHand) {
  Plane p;
  ASSERT_TRUE(FitPlaneAlongRays(TiltedPlanePoints(), &p));
  EXPECT_LT((p.n - Eigen::Vector3d(-0.5, 0, 1) / std::sqrt(1.25)).norm(), 1e-12);
  EXPECT_NEAR(p.d, 894.427191, 1e-6);
  EXPECT_NEAR(p.rms_mm, 0.0, 1e-9);
  EXPECT_EQ(p.points, 100);
}

// A print of 168 x 96 mm (the inner corners of kinect-v1-handheld's 8x5 board shrunk to 80%) at 1.9 m,
// its short side receding at 60 deg, 8 mm of depth noise along each ray (Kinect disparity there): the
// plane's normal is n = e1 x e2 = (0, -sin 60, cos 60), d = 1900 cos 60 = 950 mm. Total least squares
// takes the noise as isotropic and tilts the plane towards the rays (by about s^2 sin 2a / (2 q^2) for
// noise s and points spread q = w / sqrt 12 across the receding width w: 2.1 deg for w = 96 mm);
// along the rays the fit is unbiased. Over 200 draws (seeds 0-199):
// along the rays d off by 0.06 mm on average, at worst 0.69 deg and 20 mm; total least squares d
// off by -53 mm on average, at least 1.24 deg and 35 mm. This draw: 0.24 deg and 6.9 mm against 2.0 deg
// and 58 mm.
TEST(FitPlaneAlongRays, DepthNoiseAlongTheRaysDoesNotTiltThePlane) {
  const double a = 60 * M_PI / 180;
  const Eigen::Vector3d centre(0, 0, 1900), e1(1, 0, 0), e2(0, std::cos(a), std::sin(a));
  const Eigen::Vector3d n_true(0, -std::sin(a), std::cos(a));
  const double d_true = 1900 * std::cos(a);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 8.0);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 48; ++i)
    for (int j = 0; j < 28; ++j) {
      const Eigen::Vector3d on = centre + (-84 + 168.0 * i / 47) * e1 + (-48 + 96.0 * j / 27) * e2;
      pts.push_back(on * (1.0 + noise(rng) / on.z()));  // the depth z + e along the point's own ray
    }
  Plane rays, tls;
  ASSERT_TRUE(FitPlaneAlongRays(pts, &rays));
  ASSERT_TRUE(FitPlane(pts, &tls));
  auto deg = [&](const Plane& p) { return std::acos(std::min(1.0, p.n.dot(n_true))) * 180 / M_PI; };
  EXPECT_LT(deg(rays), 1.0);
  EXPECT_LT(std::abs(rays.d - d_true), 25.0);
  EXPECT_GT(deg(tls), 1.0) << "the bias this fit exists to avoid";
  EXPECT_GT(std::abs(tls.d - d_true), 30.0);
  EXPECT_NEAR(rays.rms_mm, 8.0 * n_true.z(), 1.0) << "the noise along z seen across the plane";
}

TEST(FitPlaneAlongRays, TooFewPointsBehindTheCameraOrRaysOnALineFail) {
  Plane p;
  EXPECT_FALSE(FitPlaneAlongRays({{0, 0, 1000}, {100, 0, 1000}}, &p));
  EXPECT_FALSE(FitPlaneAlongRays({{0, 0, 1000}, {100, 0, 1000}, {0, 100, -1000}}, &p)) << "a point behind the camera";
  EXPECT_FALSE(FitPlaneAlongRays({{0, 0, 1000}, {100, 0, 1000}, {200, 0, 1100}, {-50, 0, 900}}, &p)) << "rays in one plane y = 0";
}

// z = 1000 + 0.5 x along the ray (0.2, 0.1, 1): z = 1000 + 0.1 z, z = 1000 / 0.9. The depth is the
// point's z, whatever the ray's length; a ray within the plane's direction meets it nowhere.
TEST(Plane, DepthAlongRayByHand) {
  Plane p;
  ASSERT_TRUE(FitPlane(TiltedPlanePoints(), &p));
  EXPECT_NEAR(p.DepthAlongRay({0.2, 0.1, 1.0}), 1000.0 / 0.9, 1e-9);
  EXPECT_NEAR(p.DepthAlongRay({0.4, 0.2, 2.0}), 1000.0 / 0.9, 1e-9);
  EXPECT_NEAR(p.DepthAlongRay({0.0, 0.0, 1.0}), 1000.0, 1e-9);
  EXPECT_TRUE(std::isnan(p.DepthAlongRay({1.0, 0.3, 0.5}))) << "(-0.5, 0, 1) . (1, 0.3, 0.5) = 0";
  // The plane z = 1000 + 0.5 x comes nearer on the left: the ray (-3, 0, 1) meets it at z = 1000 / 2.5 ...
  EXPECT_NEAR(p.DepthAlongRay({-3.0, 0.0, 1.0}), 400.0, 1e-9);
  // ... and the ray (3, 0, 1) only behind the camera, at z = 1000 / -0.5: a negative depth, never a hit.
  EXPECT_NEAR(p.DepthAlongRay({3.0, 0.0, 1.0}), -2000.0, 1e-9);
}

}  // namespace
}  // namespace rigcal
