// The yardstick under every accuracy assertion (solver/evaluate/compare.h), against figures computed here by
// hand from explicit matrices and the contract's equations: a compare that halves an error, swaps
// roll and yaw, or compares a camera with itself fails these.
#include "solver/evaluate/compare.h"

#include <cmath>

#include <gtest/gtest.h>

#include "residuals/rigid.h"

namespace rigcal {
namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Matrix3d Rx(double deg) {
  const double c = std::cos(deg * kDeg), s = std::sin(deg * kDeg);
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, c, -s, 0, s, c;
  return R;
}
Eigen::Matrix3d Ry(double deg) {
  const double c = std::cos(deg * kDeg), s = std::sin(deg * kDeg);
  Eigen::Matrix3d R;
  R << c, 0, s, 0, 1, 0, -s, 0, c;
  return R;
}
Eigen::Matrix3d Rz(double deg) {
  const double c = std::cos(deg * kDeg), s = std::sin(deg * kDeg);
  Eigen::Matrix3d R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  return R;
}

Eigen::Matrix4d T(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = R;
  M.topRightCorner<3, 1>() = t;
  return M;
}

// Translation error: |(3, 4, 12)| = 13 mm exactly; rotation: a 0.3 deg roll is 0.3 deg, in roll only.
TEST(Compare, TransformErrorsAreTheHandComputedOnes) {
  const Eigen::Matrix4d truth = T(Rz(10) * Ry(-5) * Rx(2), Eigen::Vector3d(60, 1, -2));
  const TransformError e = CompareTransform(truth, T(Rz(10) * Ry(-5) * Rx(2.3), Eigen::Vector3d(63, 5, 10)));
  EXPECT_NEAR(e.translation_mm, 13.0, 1e-12);
  EXPECT_NEAR(e.rotation_deg, 0.3, 1e-9);
  EXPECT_NEAR(e.rpy_deg.x(), 0.3, 1e-9) << "roll";
  EXPECT_NEAR(e.rpy_deg.y(), 0.0, 1e-9) << "pitch";
  EXPECT_NEAR(e.rpy_deg.z(), 0.0, 1e-9) << "yaw";
  // A yaw and a pitch together: the angle of Rz(0.2) Ry(0.1) from its trace, computed here.
  const Eigen::Matrix3d D = Rz(0.2) * Ry(0.1);
  const double angle = std::acos((D.trace() - 1) / 2) / kDeg;
  const TransformError f = CompareTransform(T(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()), T(D, Eigen::Vector3d::Zero()));
  EXPECT_NEAR(f.rotation_deg, angle, 1e-9);
  EXPECT_GT(f.rotation_deg, 0.22);  // sqrt(0.2^2 + 0.1^2) = 0.2236 for small angles
  EXPECT_LT(f.rotation_deg, 0.225);
  EXPECT_NEAR(f.rpy_deg.z(), 0.2, 1e-9) << "yaw";
  EXPECT_NEAR(f.rpy_deg.y(), 0.1, 1e-9) << "pitch";
  EXPECT_NEAR(f.translation_mm, 0.0, 1e-15);
}

// A pinhole camera without distortion against one with cx 1.5 px larger: every pixel's ray lands
// 1.5 px to the right, so the projection difference is 1.5 px RMS and max; fx +2 px: |dfx| = 2. A
// rotation about y by t moves pixel x by about t f (1 + x^2 / f^2): it absorbs most of the shift, not
// all (x / f reaches 0.64 here), with t below the centre's atan(1.5 / f).
TEST(Compare, CameraErrorsAreTheHandComputedOnes) {
  const Camera truth = Camera::Make(CameraModelType::kPinhole, 640, 480, 500, 500, 320, 240, {0, 0, 0, 0, 0});
  const CameraError shifted = CompareCamera(truth, Camera::Make(CameraModelType::kPinhole, 640, 480, 500, 500, 321.5, 240, {0, 0, 0, 0, 0}));
  EXPECT_NEAR(shifted.cx_px, 1.5, 1e-12);
  EXPECT_NEAR(shifted.fx_px, 0.0, 1e-12);
  EXPECT_NEAR(shifted.projection_rms_px, 1.5, 1e-9);
  EXPECT_NEAR(shifted.projection_max_px, 1.5, 1e-9);
  EXPECT_GT(shifted.aligned_rms_px, 0.05);
  EXPECT_LT(shifted.aligned_rms_px, 0.5);
  EXPECT_GT(shifted.aligned_rotation_deg, 0.6 * std::atan(1.5 / 500) / kDeg);
  EXPECT_LT(shifted.aligned_rotation_deg, std::atan(1.5 / 500) / kDeg);
  EXPECT_GT(shifted.samples, 1000);
  // fx 2 px larger: a ray at x px from the centre lands at x (502 / 500): RMS of 2 |x| / 500 over the
  // 16 px grid of the image, computed here.
  const CameraError scaled = CompareCamera(truth, Camera::Make(CameraModelType::kPinhole, 640, 480, 502, 500, 320, 240, {0, 0, 0, 0, 0}));
  double sq = 0;
  int n = 0;
  for (int v = 0; v < 480; v += 16)
    for (int u = 0; u < 640; u += 16) sq += std::pow((u - 320) * 2.0 / 500, 2), ++n;
  EXPECT_NEAR(scaled.fx_px, 2.0, 1e-12);
  EXPECT_NEAR(scaled.projection_rms_px, std::sqrt(sq / n), 0.02 * std::sqrt(sq / n));
  const CameraError same = CompareCamera(truth, truth);
  EXPECT_EQ(same.projection_rms_px, 0.0);
}

// Depth: truth without correction (W = 0), estimate W0 = 3 mm over D = {1, -1, 2, 0}: corrected errors
// 3, -3, 6, 0 mm at any depth, RMS sqrt(54 / 4). With W1 = 0.002 (f(Z) = 0.002 Z) and D = 1: 2 mm at 1 m
// and 6 mm at 3 m.
TEST(Compare, DepthCorrectionErrorIsTheHandComputedOne) {
  DepthCalibration truth, est;
  truth.params = {0, 0, 0};
  truth.distortion_map = (cv::Mat1f(2, 2) << 1, -1, 2, 0);
  est = truth;
  est.params = {3, 0, 0};
  EXPECT_NEAR(DepthCorrectionRms(truth, est, 1500), std::sqrt(54.0 / 4), 1e-6);
  est.params = {0, 0.002, 0};
  est.distortion_map = cv::Mat1f(2, 2, 1.0f);
  EXPECT_NEAR(DepthCorrectionRms(truth, est, 1000), 2.0, 1e-6);
  EXPECT_NEAR(DepthCorrectionRms(truth, est, 3000), 6.0, 1e-6);
  EXPECT_NEAR(DepthCorrectionRms(truth, truth, 2000), 0.0, 1e-9);
}

}  // namespace
}  // namespace rigcal
