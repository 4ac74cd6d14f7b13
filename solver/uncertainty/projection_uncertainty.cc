#include "solver/uncertainty/projection_uncertainty.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <ceres/jet.h>
#include <ceres/rotation.h>
#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>

#include "residuals/rigid.h"

namespace rigcal {

std::vector<std::string> TransformParameterNames(const std::string& solved) {
  std::vector<std::string> n;
  for (const char* f : {"tx", "ty", "tz", "rx", "ry", "rz"}) n.push_back(solved + "." + f);
  return n;
}

namespace {

// The covariance among `names`; false (with the first missing or undetermined name) when one lacks.
bool Gather(const MarginalCovariance& cov, const std::vector<std::string>& names, Eigen::MatrixXd* S, std::string* missing) {
  std::vector<int> idx;
  for (const auto& n : names) {
    const int i = cov.Find(n);
    if (i < 0 || !cov.determined[i]) {
      *missing = n;
      return false;
    }
    idx.push_back(i);
  }
  S->resize(idx.size(), idx.size());
  for (size_t a = 0; a < idx.size(); ++a)
    for (size_t b = 0; b < idx.size(); ++b) (*S)(a, b) = cov.covariance(idx[a], idx[b]);
  return true;
}

double WorstSigma(const Eigen::MatrixXd& J, const Eigen::MatrixXd& S) {
  const Eigen::Matrix2d P = J * S * J.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(P);
  return std::sqrt(std::max(0.0, es.eigenvalues()(1)));
}

std::vector<std::pair<std::string, Eigen::Vector2d>> Probes(int w, int h) {
  const double a = 0.05;
  return {{"centre", {0.5 * (w - 1), 0.5 * (h - 1)}},
          {"top-left", {a * w, a * h}},
          {"top-right", {(1 - a) * w, a * h}},
          {"bottom-left", {a * w, (1 - a) * h}},
          {"bottom-right", {(1 - a) * w, (1 - a) * h}}};
}

template <class Model>
struct ProjectionFunction {
  // theta = [intrinsics, dt (mm), dr (deg)] of T_cam_left = [Exp(dr) R0 | t0 + dt].
  template <typename T>
  static bool Eval(const T* intr, const T* dt, const T* dr, const Eigen::Matrix4d& T0, const Eigen::Vector3d& X_left,
                   bool at_infinity, T* px) {
    const Eigen::Vector3d RX = T0.topLeftCorner<3, 3>() * X_left;
    const T p0[3] = {T(RX.x()), T(RX.y()), T(RX.z())};
    const T w[3] = {dr[0] * T(M_PI / 180), dr[1] * T(M_PI / 180), dr[2] * T(M_PI / 180)};
    T p[3];
    ceres::AngleAxisRotatePoint(w, p0, p);
    if (!at_infinity)
      for (int i = 0; i < 3; ++i) p[i] += T(T0(i, 3)) + dt[i];
    return Model::Project(intr, p, px);
  }
};

// Sigma (px, worst direction) of the projection of the point at `dist` along the pixel's ray.
template <class Model>
double PixelSigma(const Camera& cam, const Eigen::Matrix4d& T0, bool with_transform, const Eigen::MatrixXd& S,
                  const Eigen::Vector2d& pixel, double dist) {
  constexpr int kMax = Model::kNumParams + 6;
  using J = ceres::Jet<double, kMax>;
  Eigen::Vector3d ray;
  if (!cam.Unproject(pixel, &ray)) return NAN;
  const bool inf = !std::isfinite(dist);
  const Eigen::Vector3d X_c = inf ? Eigen::Vector3d(ray.normalized()) : Eigen::Vector3d(dist * ray.normalized());
  // The point in the rig's frame; at infinity only its direction matters.
  const Eigen::Vector3d X_left = inf ? Eigen::Vector3d(T0.topLeftCorner<3, 3>().transpose() * X_c) : ApplyTransform(InverseTransform(T0), X_c);
  J intr[Model::kNumParams], dt[3], dr[3], px[2];
  for (int i = 0; i < Model::kNumParams; ++i) intr[i] = J(cam.params[i], i);
  for (int i = 0; i < 3; ++i) dt[i] = J(0.0, Model::kNumParams + i), dr[i] = J(0.0, Model::kNumParams + 3 + i);
  if (!ProjectionFunction<Model>::Eval(intr, dt, dr, T0, X_left, inf, px)) return NAN;
  const int n = Model::kNumParams + (with_transform ? 6 : 0);
  Eigen::MatrixXd Jm(2, n);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < n; ++c) Jm(r, c) = px[r].v[c];
  return WorstSigma(Jm, S);
}

}  // namespace

CameraProjectionUncertainty ProjectionUncertainty(const RigCalibration& calib, const std::string& camera,
                                                  const MarginalCovariance& cov, int step) {
  CameraProjectionUncertainty out;
  out.camera = camera;
  out.distances_mm = {1000.0, 3000.0, std::numeric_limits<double>::infinity()};
  const Camera& cam = calib.cameras.at(camera);
  std::vector<std::string> names;
  for (const auto& n : IntrinsicNames(cam.model)) names.push_back(camera + "." + n);
  const bool with_transform = camera != "left";
  if (with_transform) {
    const auto t = TransformParameterNames("T_" + camera + "_left");
    names.insert(names.end(), t.begin(), t.end());
  }
  Eigen::MatrixXd S;
  std::string missing;
  if (!Gather(cov, names, &S, &missing)) {
    out.problem = missing + " is not determined";
    return out;
  }
  const Eigen::Matrix4d T0 = calib.CameraFromLeft(camera);
  auto sigma = [&](const Eigen::Vector2d& px, double dist) {
    return DispatchModel(cam.model, [&](auto m) { return PixelSigma<decltype(m)>(cam, T0, with_transform, S, px, dist); });
  };
  if (step <= 0) step = std::max(4, cam.width / 80);
  out.map_step_px = step;
  const int gw = (cam.width - 1) / step + 1, gh = (cam.height - 1) / step + 1;
  for (double dist : out.distances_mm) {
    cv::Mat1f grid(gh, gw);
    cv::parallel_for_(cv::Range(0, gh), [&](const cv::Range& rows) {
      for (int j = rows.start; j < rows.end; ++j)
        for (int i = 0; i < gw; ++i) grid(j, i) = static_cast<float>(sigma(Eigen::Vector2d(i * step, j * step), dist));
    });
    out.maps.push_back(grid);
  }
  for (const auto& [label, px] : Probes(cam.width, cam.height))
    for (double dist : out.distances_mm) out.at[label].push_back(sigma(px, dist));
  out.ok = true;
  return out;
}

std::vector<std::pair<std::string, cv::Point>> RegisteredDepthPixels(int width, int height) {
  std::vector<std::pair<std::string, cv::Point>> out;
  for (const auto& [label, p] : Probes(width, height)) out.emplace_back(label, cv::Point(static_cast<int>(p.x()), static_cast<int>(p.y())));
  return out;
}

std::vector<int> RegisteredDepthNodes(const JointBlocks& b) {
  std::vector<int> nodes;
  if (!b.has_depth || !b.depth_model->HasPattern()) return nodes;
  DepthMapBlocks& m = const_cast<DepthMapBlocks&>(b.dmap);
  for (const auto& [label, p] : RegisteredDepthPixels(m.width, m.height)) {
    double* blocks[5];
    double w[5];
    const int n = m.Blocks(p.x, p.y, blocks, w) - (m.detail ? 1 : 0);
    for (int k = 0; k < n; ++k) nodes.push_back(static_cast<int>(blocks[k] - m.nodes.data()));
  }
  return nodes;
}

RegisteredDepthUncertainty RegisteredDepthSigma(const RigCalibration& calib, const JointBlocks& b, const Rectification& rect,
                                                const MarginalCovariance& cov) {
  RegisteredDepthUncertainty out;
  out.z_mm = {1000.0, 2000.0, 3000.0};
  if (!b.has_depth || !calib.Has("ir")) {
    out.problem = "no depth sensor";
    return out;
  }
  const Camera& left = calib.cameras.at("left");
  const Camera& ir = calib.cameras.at("ir");
  const DepthModel& model = *b.depth_model;
  const DepthMapBlocks& m = b.dmap;
  const Eigen::Matrix4d T0 = calib.CameraFromLeft("ir");  // T_ir_left
  Eigen::Matrix3d R1, K1;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R1(i, j) = rect.R1.at<double>(i, j), K1(i, j) = rect.P1.at<double>(i, j);
  auto rectified = [&](const Eigen::Vector3d& X_left) {
    const Eigen::Vector3d p = K1 * (R1 * X_left);
    return Eigen::Vector2d(p.x() / p.z(), p.y() / p.z());
  };
  const int nl = static_cast<int>(left.params.size()), ni = static_cast<int>(ir.params.size());
  const int nm = static_cast<int>(b.depth_params.size());
  const bool pattern = model.HasPattern();
  for (const auto& [label, pixel] : RegisteredDepthPixels(m.width, m.height)) {
    const auto px = pixel;  // C++17 lambdas cannot capture a structured binding (clang refuses)
    std::vector<std::string> names;
    for (const auto& n : IntrinsicNames(left.model)) names.push_back("left." + n);
    for (const auto& n : IntrinsicNames(ir.model)) names.push_back("ir." + n);
    names.push_back("depth.shift_u"), names.push_back("depth.shift_v");
    for (const auto& n : TransformParameterNames("T_ir_left")) names.push_back(n);
    for (const auto& n : model.SolveParamNames(b.gauge.encoding)) names.push_back("depth_model." + n);
    double* blocks[5];
    double w[5] = {0, 0, 0, 0, 0};
    int nodes[4] = {0, 0, 0, 0};
    int nn = 0;  // grid nodes this pixel uses
    if (pattern) {
      nn = const_cast<DepthMapBlocks&>(m).Blocks(px.x, px.y, blocks, w) - (m.detail ? 1 : 0);
      for (int k = 0; k < nn; ++k) nodes[k] = static_cast<int>(blocks[k] - m.nodes.data()), names.push_back("D." + std::to_string(nodes[k]));
    }
    // Held parameters (shift_v, ...) and undetermined ones: the sigma needs all, say which lacks.
    Eigen::MatrixXd S;
    std::string missing;
    std::vector<int> keep;
    std::vector<std::string> present;
    for (size_t i = 0; i < names.size(); ++i) {
      const int c = cov.Find(names[i]);
      if (c >= 0 && !cov.determined[c]) {
        out.problem = names[i] + " is not determined";
        return out;
      }
      if (c >= 0) keep.push_back(static_cast<int>(i)), present.push_back(names[i]);  // absent = held
    }
    Gather(cov, present, &S, &missing);
    const double fine = m.detail ? m.fine[static_cast<size_t>(px.y) * m.width + px.x] : 0.0;
    std::vector<double> theta0;
    theta0.insert(theta0.end(), left.params.begin(), left.params.end());
    theta0.insert(theta0.end(), ir.params.begin(), ir.params.end());
    theta0.push_back(b.shift[0]), theta0.push_back(b.shift[1]);
    for (int i = 0; i < 6; ++i) theta0.push_back(0.0);
    theta0.insert(theta0.end(), b.depth_params.begin(), b.depth_params.end());
    for (int k = 0; k < nn; ++k) theta0.push_back(m.nodes[nodes[k]]);
    for (double z_true : out.z_mm) {
      // The measurement the nominal model reports for z_true at this pixel, and its nominal point.
      double d0 = fine;
      for (int k = 0; k < nn; ++k) d0 += w[k] * m.nodes[nodes[k]];
      double m0;
      Eigen::Vector3d ray0;
      const double shift0[2] = {b.shift[0], b.shift[1]};
      bool ok = model.Measured(b.gauge, b.depth_params.data(), d0, z_true, &m0, nullptr, nullptr, nullptr);
      ok = ok && DispatchModel(ir.model, [&](auto mm) {
             return DepthPixelRay<decltype(mm)>(ir.params.data(), shift0, double(px.x), double(px.y), ray0.data());
           });
      if (!ok) {
        out.at[label].push_back(NAN);
        continue;
      }
      const Eigen::Vector3d X_left0 = ApplyTransform(InverseTransform(T0), z_true * ray0);
      Eigen::Vector2d q_left0;
      if (!left.Project(X_left0, &q_left0)) {
        out.at[label].push_back(NAN);
        continue;
      }
      auto f = [&](const std::vector<double>& th, Eigen::Vector2d* diff) {
        const double* lp = &th[0];
        const double* ip = &th[nl];
        const double shift[2] = {th[nl + ni], th[nl + ni + 1]};
        const double* dt = &th[nl + ni + 2];
        const double* dr = &th[nl + ni + 5];
        const double* mp = &th[nl + ni + 8];
        double d = fine;
        for (int k = 0; k < nn; ++k) d += w[k] * th[nl + ni + 8 + nm + k];
        double z;
        Eigen::Vector3d ray;
        if (!model.Corrected(b.gauge, mp, d, m0, &z)) return false;
        const bool has_ray = DispatchModel(ir.model, [&](auto mm) {
          return DepthPixelRay<decltype(mm)>(ip, shift, double(px.x), double(px.y), ray.data());
        });
        if (!has_ray) return false;
        const Eigen::Vector3d w_rad = Eigen::Vector3d(dr[0], dr[1], dr[2]) * M_PI / 180;
        const Eigen::Matrix3d R = RotationFromAxisAngle(w_rad) * T0.topLeftCorner<3, 3>();
        const Eigen::Vector3d t = T0.topRightCorner<3, 1>() + Eigen::Vector3d(dt[0], dt[1], dt[2]);
        const Eigen::Vector3d X_left = R.transpose() * (z * ray - t);
        // Where the left image shows the nominal point, read through these left intrinsics.
        Camera l = left;
        l.params.assign(lp, lp + nl);
        Eigen::Vector3d rl;
        if (!l.Unproject(q_left0, &rl)) return false;
        *diff = rectified(X_left) - rectified(rl);
        return true;
      };
      Eigen::MatrixXd Jm(2, keep.size());
      bool good = true;
      for (size_t c = 0; c < keep.size() && good; ++c) {
        const int i = keep[c];
        const double h = 1e-6 * std::max(1.0, std::abs(theta0[i]));
        std::vector<double> a = theta0, bb = theta0;
        a[i] += h, bb[i] -= h;
        Eigen::Vector2d fa, fb;
        good = f(a, &fa) && f(bb, &fb);
        Jm.col(c) = (fa - fb) / (2 * h);
      }
      out.at[label].push_back(good ? WorstSigma(Jm, S) : NAN);
    }
  }
  out.ok = true;
  return out;
}

}  // namespace rigcal
