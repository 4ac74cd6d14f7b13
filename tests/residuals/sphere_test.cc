// The sphere target's geometry against values worked out by hand from the tangent cone
// (d . c)^2 = |d|^2 (|c|^2 - r^2) (residuals/sphere.h).
#include "residuals/sphere.h"

#include <cmath>

#include <ceres/jet.h>
#include <gtest/gtest.h>

namespace rigcal {
namespace {

Camera Pinhole500() { return Camera::Make(CameraModelType::kPinhole, 640, 480, 500, 500, 320, 240, {0, 0, 0, 0, 0}); }

double ConicAt(const double* E, double u, double v) {
  const double x[3] = {u, v, 1};
  double s = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) s += x[i] * E[3 * i + j] * x[j];
  return s;
}

// On the axis at 2 m, r = 100 mm: a circle of radius f tan(asin(0.05)) = 500 x 0.0500626 = 25.0313 px.
TEST(Sphere, OutlineOnTheAxisIsTheConeCircle) {
  const auto pts = SphereOutline(Pinhole500(), Eigen::Vector3d(0, 0, 2000), 100, 36);
  ASSERT_EQ(pts.size(), 36u);
  for (const auto& p : pts) EXPECT_NEAR((p - Eigen::Vector2d(320, 240)).norm(), 25.0313, 1e-3);
}

// Centre (400, 0, 2000), r = 100, f = 500: on the image row of the centre the outline solves
// 3.99e6 x^2 - 1.6e6 x + 1.5e5 = 0 (x = (u - 320) / 500), x = 0.149450 and 0.251556, i.e.
// u = 394.725 and 445.778; the ellipse's centre u = 420.2506 is beyond the projected centre 420.
TEST(Sphere, ImageConicAndProjectedCentreByHand) {
  const double k[4] = {500, 500, 320, 240};
  const double c[3] = {400, 0, 2000};
  double E[9];
  SphereImageConic(k, c, 100.0, E);
  double norm = 0;
  for (double e : E) norm += e * e;
  norm = std::sqrt(norm);
  EXPECT_NEAR(ConicAt(E, 394.725, 240) / norm, 0.0, 1e-5);
  EXPECT_NEAR(ConicAt(E, 445.778, 240) / norm, 0.0, 1e-5);
  EXPECT_GT(ConicAt(E, 420, 240), 0.0);   // inside
  EXPECT_LT(ConicAt(E, 460, 240), 0.0);   // outside
  EXPECT_GT(std::abs(ConicAt(E, 420, 240) / norm), 1e-3);
  // Every outline point lies on the conic.
  for (const auto& p : SphereOutline(Pinhole500(), Eigen::Vector3d(400, 0, 2000), 100, 24))
    EXPECT_NEAR(ConicAt(E, p.x(), p.y()) / norm, 0.0, 1e-7);
  const double xe[2] = {0.5 * (394.725 + 445.778), 240}, pp[2] = {320, 240};
  double xc[2];
  ProjectedCentre(xe, pp, 2000.0, 100.0, xc);
  EXPECT_NEAR(xc[0], 420.0, 2e-3);
  EXPECT_NEAR(xc[1], 240.0, 1e-12);
}

// The outline angle: zero on the outline rays (any camera model), -asin(r / |c|) on the centre's ray.
TEST(Sphere, OutlineAngleIsZeroOnTheOutlineForAFisheyeToo) {
  const Camera fish = Camera::Make(CameraModelType::kFisheye, 1280, 800, 420, 420, 640, 400, {0.05, -0.01, 0.002, 0});
  const Eigen::Vector3d c(900, -300, 1200);
  const auto pts = SphereOutline(fish, c, 120, 40);
  ASSERT_EQ(pts.size(), 40u);
  for (const auto& p : pts) {
    Eigen::Vector3d ray;
    ASSERT_TRUE(fish.Unproject(p, &ray));
    EXPECT_NEAR(OutlineAngle(ray.data(), c.data(), 120.0), 0.0, 1e-9);
  }
  const double expected = -std::asin(120.0 / c.norm());
  EXPECT_NEAR(OutlineAngle(c.data(), c.data(), 120.0), expected, 1e-9);
  // The sign follows the radius: the 120 mm outline is outside a 110 mm ball's cone, inside a 130 mm one's.
  Eigen::Vector3d ray;
  ASSERT_TRUE(fish.Unproject(pts[7], &ray));
  EXPECT_GT(OutlineAngle(ray.data(), c.data(), 110.0), 1e-4);
  EXPECT_LT(OutlineAngle(ray.data(), c.data(), 130.0), -1e-4);
}

std::vector<Eigen::Vector3d> CapPoints(const Eigen::Vector3d& c, double r) {
  // The cap a camera at the origin sees: directions within 60 deg of -c.
  std::vector<Eigen::Vector3d> pts;
  const Eigen::Vector3d a = -c.normalized();
  const Eigen::Vector3d e1 = a.cross(Eigen::Vector3d::UnitX()).normalized(), e2 = a.cross(e1);
  for (int i = 1; i <= 6; ++i)
    for (int j = 0; j < 12; ++j) {
      const double t = i * 10.0 * M_PI / 180, p = j * 30.0 * M_PI / 180;
      pts.push_back(c + r * (std::cos(t) * a + std::sin(t) * (std::cos(p) * e1 + std::sin(p) * e2)));
    }
  pts.push_back(c + r * a);
  return pts;
}

TEST(Sphere, FitRecoversTheCentreOfACap) {
  const Eigen::Vector3d c(100, -50, 1500);
  SphereFit fit;
  ASSERT_TRUE(FitSphere(CapPoints(c, 120), 0.0, &fit));
  EXPECT_LT((fit.centre - c).norm(), 1e-6);
  EXPECT_NEAR(fit.radius_mm, 120, 1e-6);
  EXPECT_NEAR(fit.rms_mm, 0, 1e-6);
  ASSERT_TRUE(FitSphere(CapPoints(c, 120), 120.0, &fit));
  EXPECT_LT((fit.centre - c).norm(), 1e-6);
  // Too few points, points on a plane: no sphere.
  EXPECT_FALSE(FitSphere({{0, 0, 1000}, {1, 0, 1000}, {0, 1, 1000}}, 0.0, &fit));
  std::vector<Eigen::Vector3d> plane;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) plane.emplace_back(10 * i, 10 * j, 1000);
  EXPECT_FALSE(FitSphere(plane, 120.0, &fit));
}

// The differentiable centre: moving every point by delta along x moves the centre by delta along x,
// so its derivative is (1, 0, 0); its value is FitSphere's.
TEST(Sphere, DifferentiableCentreHasTheTranslationsDerivative) {
  using J = ceres::Jet<double, 1>;
  const Eigen::Vector3d c(-200, 80, 2200);
  std::vector<Eigen::Matrix<J, 3, 1>> pts;
  for (const auto& p : CapPoints(c, 120)) {
    Eigen::Matrix<J, 3, 1> q(J(p.x(), 0), J(p.y()), J(p.z()));
    pts.push_back(q);
  }
  Eigen::Matrix<J, 3, 1> out;
  ASSERT_TRUE(SphereCentre(pts, 120.0, 5, &out));
  EXPECT_NEAR(out[0].a, c.x(), 1e-6);
  EXPECT_NEAR(out[1].a, c.y(), 1e-6);
  EXPECT_NEAR(out[2].a, c.z(), 1e-6);
  EXPECT_NEAR(out[0].v[0], 1.0, 1e-6);
  EXPECT_NEAR(out[1].v[0], 0.0, 1e-6);
  EXPECT_NEAR(out[2].v[0], 0.0, 1e-6);
}

}  // namespace
}  // namespace rigcal
