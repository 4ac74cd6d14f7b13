#include "solver/sphere/radius_check.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include <ceres/ceres.h>

#include "residuals/camera_models.h"
#include "residuals/rigid.h"
#include "residuals/sphere.h"

namespace rigcal {

namespace {

constexpr int kMinBalls = 5;

// A depth point's depth against the ball's along its ray through the depth camera (9 pinhole
// intrinsics), the radius a parameter.
struct RadiusCost {
  double u, v, z;
  template <typename T>
  bool operator()(const T* k, const T* c, const T* r, T* res) const {
    const T px[2] = {T(u), T(v)};
    T d[3];
    if (!PinholeModel::Unproject(k, px, d)) return false;
    T depth;
    BallDepthAlongRay(d, c, r[0], &depth);
    res[0] = T(z) - depth;
    return true;
  }
};

}  // namespace

RadiusCheck CheckBallRadius(const CalibrationInput& in, const RigCalibration& calib, const std::vector<DcctFrame>& frames) {
  RadiusCheck out;
  out.declared_mm = in.spec.sphere_radius_mm;
  std::ostringstream note;
  if (in.spec.depth.encoding != DepthEncoding::kDepthMm) {
    out.note = "ball radius: not checked (raw disparity: the conversion's scale is set by the declared radius)";
    return out;
  }
  // One problem over the depth data alone: every ball's centre, the radius, and the depth camera's
  // focal lengths and radial distortion (what the refinement fitted to the declared radius: with
  // them held at the refinement's, a radius declared 6 mm too large was "measured" 2.2 mm larger
  // still). The depth's own scale (mm) and the balls' curvature decide.
  std::vector<double> k = calib.cameras.at("ir").params;
  double r = out.declared_mm;
  std::vector<std::array<double, 3>> centres;
  ceres::Problem P;
  for (const auto& f : frames) {
    std::vector<Eigen::Vector3d> pts;
    std::vector<Eigen::Vector3d> rays;
    for (const auto& p : f.ball_pixels) {
      const double px[2] = {p.x(), p.y()};
      Eigen::Vector3d ray;
      if (!PinholeModel::Unproject(k.data(), px, ray.data())) continue;
      pts.push_back(ray * p.z());
    }
    SphereFit start;
    if (!FitSphere(pts, out.declared_mm, &start)) continue;
    centres.push_back({start.centre.x(), start.centre.y(), start.centre.z()});
  }
  if (static_cast<int>(centres.size()) < kMinBalls) {
    out.note = "ball radius: not checked (" + std::to_string(centres.size()) + " balls fitted, " + std::to_string(kMinBalls) + " needed)";
    return out;
  }
  // The depth map's pixels around each ball, not the detection's inliers: those were gated against a
  // sphere of the declared radius (within 5 mm), and the fit inherited the radius it was to check
  // (126 declared, 120 true: 121.0 +- 0.1 mm). Only pixels whose ray passes within the ball's cone
  // at the declared radius (a choice by ray, not by measurement) and whose depth lies within a loose
  // window about the ball (the background is far behind it) are used.
  int rows = 0;
  size_t b = 0;
  for (const auto& f : frames) {
    if (b >= centres.size()) break;
    double* c = centres[b++].data();
    const auto map = std::find_if(in.sphere_depth.begin(), in.sphere_depth.end(), [&](const auto& m) { return m.first == f.stem; });
    if (map == in.sphere_depth.end()) continue;
    const cv::Mat1w& raw = map->second;
    const Eigen::Vector3d C(c[0], c[1], c[2]);
    const double sigma = std::max(1.0, 0.003 * C.z());
    Eigen::Vector2d centre_px;
    if (!calib.cameras.at("ir").Project(C, &centre_px)) continue;
    const int half = static_cast<int>(std::ceil(1.5 * k[0] * r / C.z())) + 2;
    const int step = std::max(1, half / 12);  // about 400 rays per ball
    for (int v = std::max(0, static_cast<int>(centre_px.y()) - half); v <= std::min(raw.rows - 1, static_cast<int>(centre_px.y()) + half); v += step)
      for (int u = std::max(0, static_cast<int>(centre_px.x()) - half); u <= std::min(raw.cols - 1, static_cast<int>(centre_px.x()) + half); u += step) {
        if (!in.spec.depth.IsMeasurement(raw(v, u))) continue;
        const double z = in.spec.depth.Value(raw(v, u));
        const double px[2] = {static_cast<double>(u), static_cast<double>(v)};
        Eigen::Vector3d ray;
        if (!PinholeModel::Unproject(k.data(), px, ray.data())) continue;
        if (!RayAwayFromRim(ray, C, r)) continue;
        if (!(z > C.z() - 2 * r && z < C.z() + r)) continue;
        P.AddResidualBlock(new ceres::AutoDiffCostFunction<RadiusCost, 1, PinholeModel::kNumParams, 3, 1>(new RadiusCost{px[0], px[1], z}),
                           new ceres::HuberLoss(3 * sigma), k.data(), c, &r);
        ++rows;
      }
  }
  // Free with the radius: the focal lengths and the lens's radial terms, which the refinement fitted
  // to the declared radius (with them held, 126 declared gave 121.0 mm).
  const std::vector<int> held = {2, 3, 6, 7};
  P.SetManifold(k.data(), new ceres::SubsetManifold(PinholeModel::kNumParams, held));
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::SPARSE_SCHUR;
  // The radius and the focal lengths trade along a long valley: with Ceres' default tolerances the
  // solve stopped part-way from a wrong declared radius (126 declared, 120 true: 121.0 +- 0.1 mm).
  o.function_tolerance = 1e-12;
  o.parameter_tolerance = 1e-12;
  o.gradient_tolerance = 1e-14;
  o.max_num_iterations = 200;
  ceres::Solver::Summary s;
  ceres::Solve(o, &P, &s);
  const double rms = std::sqrt(2.0 * s.final_cost / std::max(1, rows));
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::SPARSE_QR;
  ceres::Covariance cov(co);
  const std::vector<std::pair<const double*, const double*>> block = {{&r, &r}};
  double var = NAN;
  if (s.termination_type == ceres::CONVERGENCE && cov.Compute(block, &P)) cov.GetCovarianceBlock(&r, &r, &var);
  out.balls = static_cast<int>(centres.size());
  out.radius_mm = r;
  out.se_mm = std::sqrt(std::max(0.0, var)) * rms;
  out.measured = std::isfinite(out.se_mm) && r > 0;
  if (!out.measured) {
    out.note = "ball radius: not checked (the depth-only fit did not converge)";
    return out;
  }
  const double limit = std::max(3.0 * out.se_mm, 0.005 * out.declared_mm);
  out.consistent = std::abs(out.radius_mm - out.declared_mm) <= limit;
  note.setf(std::ios::fixed);
  note.precision(1);
  note << "ball radius: the depth alone measures " << out.radius_mm << " +- " << out.se_mm << " mm (" << out.balls
       << " balls, the depth camera's f and lens free), the dataset declares " << out.declared_mm << " mm";
  if (!out.consistent)
    note << ": INCONSISTENT (beyond " << limit << " mm); every distance and the colour f scale with the radius: check "
         << "dataset.yaml's sphere.radius_mm";
  out.note = note.str();
  return out;
}

}  // namespace rigcal
