#include "solver/evaluate/compare.h"

#include <cmath>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <glog/logging.h>
#include <opencv2/imgproc.hpp>

#include "residuals/depth_model.h"
#include "residuals/rigid.h"

namespace rigcal {

namespace {

// Pixel of the estimated camera for a true ray rotated by the axis-angle w, against the true pixel.
template <typename Model>
struct AlignedProjection {
  AlignedProjection(const std::vector<double>* params, Eigen::Vector3d ray, Eigen::Vector2d px)
      : params(params), ray(ray), px(px) {}
  template <typename T>
  bool operator()(const T* w, T* residual) const {
    const T r[3] = {T(ray.x()), T(ray.y()), T(ray.z())};
    T p[3], q[2], k[Model::kNumParams];
    for (int i = 0; i < Model::kNumParams; ++i) k[i] = T((*params)[i]);
    ceres::AngleAxisRotatePoint(w, r, p);
    if (!Model::Project(k, p, q)) return false;
    residual[0] = q[0] - T(px.x());
    residual[1] = q[1] - T(px.y());
    return true;
  }
  const std::vector<double>* params;
  Eigen::Vector3d ray;
  Eigen::Vector2d px;
};

}  // namespace

CameraError CompareCamera(const Camera& truth, const Camera& est, int step_px) {
  CameraError e;
  e.fx_px = std::abs(truth.fx() - est.fx());
  e.fy_px = std::abs(truth.fy() - est.fy());
  e.cx_px = std::abs(truth.cx() - est.cx());
  e.cy_px = std::abs(truth.cy() - est.cy());
  double sq = 0, mx = 0;
  int n = 0;
  for (int v = 0; v < truth.height; v += step_px) {
    for (int u = 0; u < truth.width; u += step_px) {
      const Eigen::Vector2d px(u, v);
      Eigen::Vector3d ray;
      Eigen::Vector2d back;
      if (!truth.Unproject(px, &ray) || !est.Project(ray, &back)) continue;
      const double d = (back - px).norm();
      sq += d * d;
      mx = std::max(mx, d);
      ++n;
    }
  }
  e.samples = n;
  if (n == 0) return e;
  e.projection_rms_px = std::sqrt(sq / n);
  e.projection_max_px = mx;
  // Best aligning rotation (a 3-parameter least squares over the same rays).
  double w[3] = {0, 0, 0};
  ceres::Problem problem;
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector2d>> samples;
  for (int v = 0; v < truth.height; v += step_px)
    for (int u = 0; u < truth.width; u += step_px) {
      Eigen::Vector3d ray;
      if (truth.Unproject(Eigen::Vector2d(u, v), &ray)) samples.emplace_back(ray.normalized(), Eigen::Vector2d(u, v));
    }
  DispatchModel(est.model, [&](auto m) {
    using Model = decltype(m);
    for (const auto& [ray, px] : samples)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AlignedProjection<Model>, 2, 3>(
                                   new AlignedProjection<Model>(&est.params, ray, px)),
                               nullptr, w);
    return 0;
  });
  ceres::Solver::Options options;
  options.max_num_iterations = 50;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  const Eigen::Vector3d axis(w[0], w[1], w[2]);
  e.aligned_rotation_deg = axis.norm() * 180 / M_PI;
  const Eigen::Matrix3d R = RotationFromAxisAngle(axis);
  sq = 0;
  mx = 0;
  int m = 0;
  for (const auto& [ray, px] : samples) {
    Eigen::Vector2d back;
    if (!est.Project(R * ray, &back)) continue;
    const double d = (back - px).norm();
    sq += d * d, mx = std::max(mx, d), ++m;
  }
  if (m > 0) e.aligned_rms_px = std::sqrt(sq / m), e.aligned_max_px = mx;
  return e;
}

TransformError CompareTransform(const Eigen::Matrix4d& truth, const Eigen::Matrix4d& est) {
  TransformError e;
  e.rotation_deg = RotationDifferenceDeg(truth, est);
  e.translation_mm = (truth.topRightCorner<3, 1>() - est.topRightCorner<3, 1>()).norm();
  e.rpy_deg = (RollPitchYawDeg(truth.topLeftCorner<3, 3>()) - RollPitchYawDeg(est.topLeftCorner<3, 3>())).cwiseAbs();
  return e;
}

double DepthCorrectionRms(const DepthCalibration& truth, const DepthCalibration& est, double z_mm) {
  const int rows = truth.distortion_map.empty() ? est.distortion_map.rows : truth.distortion_map.rows;
  const int cols = truth.distortion_map.empty() ? est.distortion_map.cols : truth.distortion_map.cols;
  if (rows == 0) return 0.0;
  // What the true sensor reports for z_mm at each pixel, corrected by the estimated model: whatever
  // the two models are, this is the corrected depth's error (for two polynomial models f_e D_e - f_t D_t).
  const DepthCorrector t = truth.Corrector(), e = est.Corrector();
  double sq = 0;
  long n = 0;
  for (int v = 0; v < rows; ++v)
    for (int u = 0; u < cols; ++u) {
      double m, z;
      if (!t.Measured(truth.D(u, v), z_mm, &m)) continue;
      if (!e.Corrected(est.D(u, v), m, &z)) return INFINITY;  // the estimate has no depth where the truth has one
      sq += (z - z_mm) * (z - z_mm);
      ++n;
    }
  return n ? std::sqrt(sq / n) : NAN;
}

}  // namespace rigcal

namespace rigcal {

RegisteredDepthAgreement CompareRegisteredDepth(const cv::Mat1f& registered, const ViewDepthTruth& truth,
                                                const DepthSimulation& noise, double unit_mm, int edge_radius_px) {
  CHECK(registered.size() == truth.depth_mm.size());
  // Checked pixels: per surface, seen by the depth sensor, eroded by the radius.
  cv::Mat1b check(truth.depth_mm.size(), uchar(0));
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * edge_radius_px + 1, 2 * edge_radius_px + 1));
  for (uchar id : {uchar(1), uchar(2)}) {
    cv::Mat1b region = (truth.surface_id == id) & (truth.seen_by_depth > 0), eroded;
    cv::erode(region, eroded, kernel, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    check |= eroded;
  }
  auto sigma = [&](double z) {
    const double s = noise.SigmaMm(z);
    return std::sqrt(s * s + unit_mm * unit_mm / 12.0);
  };
  RegisteredDepthAgreement a;
  double n = 0, s1 = 0, s2 = 0, q2 = 0;
  int filled = 0;
  for (int y = 0; y < check.rows; ++y) {
    for (int x = 0; x < check.cols; ++x) {
      const double r = registered(y, x);
      if (r > 0) {
        ++a.filled_total;
        bool near = false;
        for (int dy = -2; dy <= 2 && !near; ++dy)
          for (int dx = -2; dx <= 2 && !near; ++dx) {
            const int yy = y + dy, xx = x + dx;
            if (yy < 0 || xx < 0 || yy >= check.rows || xx >= check.cols) continue;
            const double t = truth.depth_mm(yy, xx);
            near = t > 0 && std::abs(r - t) <= 5 * sigma(t) + 0.01 * t;
          }
        if (!near) ++a.stray;
      }
      if (!check(y, x)) continue;
      ++a.pixels;
      if (!(r > 0)) continue;
      ++filled;
      const double t = truth.depth_mm(y, x);
      const double e = r - t;
      n += 1, s1 += e, s2 += e * e, q2 += (e / sigma(t)) * (e / sigma(t));
    }
  }
  if (a.pixels > 0) a.filled = static_cast<double>(filled) / a.pixels;
  if (n > 1) {
    a.error_mean_mm = s1 / n;
    a.error_std_mm = std::sqrt(std::max(0.0, s2 / n - a.error_mean_mm * a.error_mean_mm));
    a.normalised_std = std::sqrt(q2 / n);  // about zero mean: a bias counts against it
  }
  return a;
}

}  // namespace rigcal

#include <iomanip>
#include <sstream>

namespace rigcal {

std::string DescribeErrors(const RigCalibration& truth, const RigCalibration& est) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(4);
  for (const char* name : {"left", "right", "ir"}) {
    if (!truth.Has(name) || !est.Has(name)) continue;
    const CameraError e = CompareCamera(truth.cameras.at(name), est.cameras.at(name));
    s << name << ": |dfx| " << e.fx_px << " |dfy| " << e.fy_px << " |dcx| " << e.cx_px << " |dcy| " << e.cy_px
      << " px; projection difference over the image: RMS " << e.projection_rms_px << " max " << e.projection_max_px
      << " px; after the best rotation (" << e.aligned_rotation_deg << " deg): RMS " << e.aligned_rms_px << " max "
      << e.aligned_max_px << " px\n";
  }
  for (const auto& [label, a, b] : {std::make_tuple("T_left_right", truth.T_left_right, est.T_left_right),
                                    std::make_tuple("T_left_ir", truth.T_left_ir, est.T_left_ir)}) {
    if (!a || !b) continue;
    const TransformError e = CompareTransform(*a, *b);
    s << label << ": rotation " << e.rotation_deg << " deg (roll " << e.rpy_deg.x() << " pitch " << e.rpy_deg.y() << " yaw "
      << e.rpy_deg.z() << "), translation " << e.translation_mm << " mm\n";
  }
  if (truth.depth && est.depth) {
    s << "depth: |dshift_u| " << std::abs(truth.depth->shift_u_px - est.depth->shift_u_px) << " |dshift_v| "
      << std::abs(truth.depth->shift_v_px - est.depth->shift_v_px) << " px; f(Z) D difference RMS";
    for (double z : {1000.0, 2000.0, 3000.0}) s << " " << DepthCorrectionRms(*truth.depth, *est.depth, z) << " mm at " << z / 1000 << " m";
    s << "\n";
    // Where the depth map looks: the ir principal point plus the shift. A depth-only calibration
    // (no ir corners) holds the shift at 0 and finds the sum alone.
    if (truth.Has("ir") && est.Has("ir")) {
      const Camera& a = truth.cameras.at("ir");
      const Camera& b = est.cameras.at("ir");
      s << "depth map principal point (ir c + shift): |du| " << std::abs(a.cx() + truth.depth->shift_u_px - b.cx() - est.depth->shift_u_px)
        << " |dv| " << std::abs(a.cy() + truth.depth->shift_v_px - b.cy() - est.depth->shift_v_px) << " px\n";
    }
  }
  return s.str();
}

}  // namespace rigcal
