// The camera models checked three ways: against OpenCV's own projection, by project/unproject round
// trips over a grid out to the edge of the usable field of view, and autodiff against central
// differences.
#include "residuals/camera_models.h"

#include <cmath>
#include <vector>

#include <ceres/jet.h>
#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "residuals/camera.h"

namespace rigcal {
namespace {

// A wide fisheye like the paper's (about 165 degrees across the diagonal of 1280x800).
const std::vector<double> kFisheye = {420.0, 421.5, 641.3, 398.7, 0.021, -0.012, 0.0041, -0.0007};
// An IR pinhole like the Structure Sensor's with noticeable distortion.
const std::vector<double> kPinhole = {572.0, 573.5, 318.2, 241.9, -0.12, 0.21, 0.0012, -0.0008, -0.09};

// Directions on a grid in angle off axis theta (0..max) and azimuth phi.
std::vector<Eigen::Vector3d> DirectionGrid(double max_theta_deg, int n_theta = 40, int n_phi = 36) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i <= n_theta; ++i) {
    const double theta = max_theta_deg * M_PI / 180.0 * i / n_theta;
    for (int j = 0; j < n_phi; ++j) {
      const double phi = 2 * M_PI * j / n_phi;
      const double range = 300.0 + 50.0 * j;  // any range: projection only sees the direction
      pts.emplace_back(range * std::sin(theta) * std::cos(phi), range * std::sin(theta) * std::sin(phi),
                       range * std::cos(theta));
      if (i == 0) break;
    }
  }
  return pts;
}

double AngleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

TEST(FisheyeModel, AgreesWithOpenCvOutTo85Degrees) {
  const auto pts = DirectionGrid(85.0);
  std::vector<cv::Point3d> obj;
  for (const auto& p : pts) obj.emplace_back(p.x(), p.y(), p.z());
  cv::Matx33d K(kFisheye[0], 0, kFisheye[2], 0, kFisheye[1], kFisheye[3], 0, 0, 1);
  cv::Vec4d D(kFisheye[4], kFisheye[5], kFisheye[6], kFisheye[7]);
  std::vector<cv::Point2d> cv_px;
  cv::fisheye::projectPoints(obj, cv_px, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D);
  double worst = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    double px[2];
    ASSERT_TRUE(FisheyeModel::Project(kFisheye.data(), pts[i].data(), px));
    worst = std::max(worst, std::hypot(px[0] - cv_px[i].x, px[1] - cv_px[i].y));
  }
  EXPECT_LT(worst, 1e-9) << "max deviation from cv::fisheye::projectPoints [px]";
}

TEST(FisheyeModel, RoundTripOutTo89Degrees) {
  double worst = 0;
  for (const auto& p : DirectionGrid(89.0)) {
    double px[2], ray[3];
    ASSERT_TRUE(FisheyeModel::Project(kFisheye.data(), p.data(), px));
    ASSERT_TRUE(FisheyeModel::Unproject(kFisheye.data(), px, ray)) << p.transpose();
    worst = std::max(worst, AngleBetween(p, Eigen::Vector3d(ray[0], ray[1], ray[2])));
  }
  EXPECT_LT(worst, 1e-9) << "max ray angle error [rad]";
}

TEST(FisheyeModel, RejectsRaysBehindAndPixelsBeyond90Degrees) {
  const double behind[3] = {1.0, 0.5, -0.2}, sideways[3] = {1.0, 0.0, 0.0};
  double px[2];
  EXPECT_FALSE(FisheyeModel::Project(kFisheye.data(), behind, px));
  EXPECT_FALSE(FisheyeModel::Project(kFisheye.data(), sideways, px));
  // theta_d(90 deg) = 1.5708 (1 + ...) * fx: a pixel further out than that has no ray.
  const double theta = M_PI / 2 + 0.05;
  const double far_px[2] = {kFisheye[2] + kFisheye[0] * FisheyeModel::DistortTheta(kFisheye.data(), theta), kFisheye[3]};
  double ray[3];
  EXPECT_FALSE(FisheyeModel::Unproject(kFisheye.data(), far_px, ray));
}

TEST(FisheyeModel, UnprojectsEveryPixelOfTheImageWithinTheModel) {
  // Pixels over the whole 1280x800 image: where a ray exists, projecting it returns the pixel.
  double worst = 0;
  int with_ray = 0, total = 0;
  for (double v = -0.5; v <= 799.5; v += 20) {
    for (double u = -0.5; u <= 1279.5; u += 20) {
      ++total;
      const double px[2] = {u, v};
      double ray[3], back[2];
      if (!FisheyeModel::Unproject(kFisheye.data(), px, ray)) continue;
      ++with_ray;
      ASSERT_TRUE(FisheyeModel::Project(kFisheye.data(), ray, back));
      worst = std::max(worst, std::hypot(back[0] - u, back[1] - v));
    }
  }
  EXPECT_GT(with_ray, total * 9 / 10);
  EXPECT_LT(worst, 1e-9);
}

TEST(PinholeModel, AgreesWithOpenCvOverTheImage) {
  // Normalised points covering the 640x480 image plus a margin.
  std::vector<Eigen::Vector3d> pts;
  for (double y = -0.5; y <= 0.5; y += 0.02)
    for (double x = -0.62; x <= 0.62; x += 0.02) pts.emplace_back(x * 800, y * 800, 800);
  std::vector<cv::Point3d> obj;
  for (const auto& p : pts) obj.emplace_back(p.x(), p.y(), p.z());
  cv::Matx33d K(kPinhole[0], 0, kPinhole[2], 0, kPinhole[1], kPinhole[3], 0, 0, 1);
  std::vector<double> D(kPinhole.begin() + 4, kPinhole.end());
  std::vector<cv::Point2d> cv_px;
  cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, cv_px);
  double worst = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    double px[2];
    ASSERT_TRUE(PinholeModel::Project(kPinhole.data(), pts[i].data(), px));
    worst = std::max(worst, std::hypot(px[0] - cv_px[i].x, px[1] - cv_px[i].y));
  }
  EXPECT_LT(worst, 1e-9) << "max deviation from cv::projectPoints [px]";
}

TEST(PinholeModel, RoundTripOverTheImageToItsCorners) {
  double worst_px = 0, worst_rad = 0;
  for (double v = -0.5; v <= 479.5; v += 8) {
    for (double u = -0.5; u <= 639.5; u += 8) {
      const double px[2] = {u, v};
      double ray[3], back[2];
      ASSERT_TRUE(PinholeModel::Unproject(kPinhole.data(), px, ray)) << u << " " << v;
      ASSERT_TRUE(PinholeModel::Project(kPinhole.data(), ray, back));
      worst_px = std::max(worst_px, std::hypot(back[0] - u, back[1] - v));
      // And from the ray side: re-unprojecting gives the same ray.
      double ray2[3];
      ASSERT_TRUE(PinholeModel::Unproject(kPinhole.data(), back, ray2));
      worst_rad = std::max(worst_rad, AngleBetween(Eigen::Vector3d(ray[0], ray[1], ray[2]),
                                                   Eigen::Vector3d(ray2[0], ray2[1], ray2[2])));
    }
  }
  EXPECT_LT(worst_px, 1e-9);
  EXPECT_LT(worst_rad, 1e-9);
}

TEST(PinholeModel, RayRoundTripOverTheFieldOfView) {
  // Rays out to the image corners (about 36 degrees off axis for this camera).
  double worst = 0;
  for (const auto& p : DirectionGrid(36.0)) {
    double px[2], ray[3];
    ASSERT_TRUE(PinholeModel::Project(kPinhole.data(), p.data(), px));
    ASSERT_TRUE(PinholeModel::Unproject(kPinhole.data(), px, ray));
    worst = std::max(worst, AngleBetween(p, Eigen::Vector3d(ray[0], ray[1], ray[2])));
  }
  EXPECT_LT(worst, 1e-9);
}

// Autodiff (Jets) against central differences, for projection (w.r.t. intrinsics and point) and for
// unprojection (w.r.t. intrinsics and pixel), which the depth residual differentiates through.
template <typename Model, int kIn, typename F>
void CheckJacobian(const std::vector<double>& params, const double* x, F f, int out_dim, double tol) {
  constexpr int N = Model::kNumParams + kIn;
  using J = ceres::Jet<double, N>;
  std::vector<J> pj(Model::kNumParams);
  for (int i = 0; i < Model::kNumParams; ++i) pj[i] = J(params[i], i);
  J xj[kIn];
  for (int i = 0; i < kIn; ++i) xj[i] = J(x[i], Model::kNumParams + i);
  J out[3];
  ASSERT_TRUE(f(pj.data(), xj, out));
  for (int k = 0; k < N; ++k) {
    std::vector<double> p_hi = params, p_lo = params;
    double x_hi[kIn], x_lo[kIn];
    std::copy(x, x + kIn, x_hi);
    std::copy(x, x + kIn, x_lo);
    const double h = k < Model::kNumParams ? 1e-6 * std::max(1.0, std::abs(params[k])) : 1e-5 * std::max(1.0, std::abs(x[k - Model::kNumParams]));
    if (k < Model::kNumParams) {
      p_hi[k] += h;
      p_lo[k] -= h;
    } else {
      x_hi[k - Model::kNumParams] += h;
      x_lo[k - Model::kNumParams] -= h;
    }
    double o_hi[3], o_lo[3];
    ASSERT_TRUE(f(p_hi.data(), x_hi, o_hi));
    ASSERT_TRUE(f(p_lo.data(), x_lo, o_lo));
    for (int r = 0; r < out_dim; ++r) {
      const double numeric = (o_hi[r] - o_lo[r]) / (2 * h);
      EXPECT_NEAR(out[r].v[k], numeric, tol * std::max(1.0, std::abs(numeric))) << "output " << r << " wrt " << k;
    }
  }
}

template <typename Model>
void CheckModelJacobians(const std::vector<double>& params, const std::vector<Eigen::Vector3d>& points) {
  for (const auto& p : points) {
    CheckJacobian<Model, 3>(params, p.data(),
                            [](const auto* q, const auto* x, auto* o) { return Model::Project(q, x, o); }, 2, 1e-5);
    double px[2];
    ASSERT_TRUE(Model::Project(params.data(), p.data(), px));
    CheckJacobian<Model, 2>(params, px,
                            [](const auto* q, const auto* x, auto* o) { return Model::Unproject(q, x, o); }, 2, 1e-5);
  }
}

TEST(FisheyeModel, AutodiffMatchesCentralDifferences) {
  CheckModelJacobians<FisheyeModel>(kFisheye, {{0.0, 0.0, 1000.0},
                                               {1e-9, -1e-9, 1000.0},
                                               {120.0, -80.0, 900.0},
                                               {900.0, 400.0, 300.0},
                                               {-2000.0, 1500.0, 200.0}});
}

TEST(PinholeModel, AutodiffMatchesCentralDifferences) {
  CheckModelJacobians<PinholeModel>(kPinhole, {{0.0, 0.0, 1000.0},
                                               {150.0, -90.0, 1000.0},
                                               {-480.0, 350.0, 900.0},
                                               {520.0, 380.0, 1000.0}});
}

TEST(Camera, DispatchesToTheModelAndValidates) {
  Camera fe = Camera::Make(CameraModelType::kFisheye, 1280, 800, kFisheye[0], kFisheye[1], kFisheye[2],
                           kFisheye[3], {kFisheye.begin() + 4, kFisheye.end()});
  EXPECT_EQ(fe.Validate(), "");
  Eigen::Vector2d px;
  Eigen::Vector3d ray;
  ASSERT_TRUE(fe.Project(Eigen::Vector3d(100, 50, 400), &px));
  ASSERT_TRUE(fe.Unproject(px, &ray));
  EXPECT_NEAR(ray.x(), 0.25, 1e-12);
  EXPECT_NEAR(ray.y(), 0.125, 1e-12);
  Camera bad = fe;
  bad.params[0] = -1;
  EXPECT_NE(bad.Validate(), "");
  bad = fe;
  bad.params.pop_back();
  EXPECT_NE(bad.Validate(), "");
  EXPECT_EQ(NumIntrinsics(CameraModelType::kFisheye), 8);
  EXPECT_EQ(NumIntrinsics(CameraModelType::kPinhole), 9);
  CameraModelType t;
  EXPECT_TRUE(ParseCameraModel("fisheye", &t));
  EXPECT_FALSE(ParseCameraModel("omni", &t));
}

}  // namespace
}  // namespace rigcal
