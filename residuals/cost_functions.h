// Ceres cost functors of the joint problem. Each is a small struct holding its observation, a
// templated operator() that calls the shared camera and depth models, and a static Create().
//
// Transforms are parameter blocks named by direction: `q_cam_left, t_cam_left` maps left points
// into a camera, `q_left_board, t_left_board` maps board points into left (quaternions [w,x,y,z]).
#pragma once

#include <algorithm>
#include <array>
#include <vector>

#include <ceres/autodiff_cost_function.h>
#include <ceres/jet.h>
#include <ceres/rotation.h>
#include <Eigen/Core>

#include "residuals/camera_models.h"
#include "residuals/depth_model.h"
#include "residuals/rigid.h"

namespace rigcal {

// Corner reprojection in the left camera: board point -> left -> pixel, divided by sigma (px).
template <typename Model>
struct LeftCornerResidual {
  LeftCornerResidual(const Eigen::Vector3d& X_board, const Eigen::Vector2d& px, double sigma_px, const double* inv_scale)
      : X(X_board), obs(px), inv_sigma(1.0 / sigma_px), inv_scale(inv_scale) {}

  template <typename T>
  bool operator()(const T* intr, const T* q_left_board, const T* t_left_board, T* r) const {
    const T Xb[3] = {T(X.x()), T(X.y()), T(X.z())};
    T p[3], px[2];
    TransformPoint(q_left_board, t_left_board, Xb, p);
    if (!Model::Project(intr, p, px)) return false;
    r[0] = (px[0] - T(obs.x())) * T(inv_sigma * *inv_scale);
    r[1] = (px[1] - T(obs.y())) * T(inv_sigma * *inv_scale);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& X_board, const Eigen::Vector2d& px, double sigma_px,
                                     const double* inv_scale) {
    return new ceres::AutoDiffCostFunction<LeftCornerResidual, 2, Model::kNumParams, 4, 3>(
        new LeftCornerResidual(X_board, px, sigma_px, inv_scale));
  }

  Eigen::Vector3d X;
  Eigen::Vector2d obs;
  double inv_sigma;
  const double* inv_scale;  // 1 / the noise scale of this residual type, estimated by the solver
};

// Corner reprojection in another camera of the rig: board -> left -> camera -> pixel.
template <typename Model>
struct RigCornerResidual {
  RigCornerResidual(const Eigen::Vector3d& X_board, const Eigen::Vector2d& px, double sigma_px, const double* inv_scale)
      : X(X_board), obs(px), inv_sigma(1.0 / sigma_px), inv_scale(inv_scale) {}

  template <typename T>
  bool operator()(const T* intr, const T* q_cam_left, const T* t_cam_left, const T* q_left_board,
                  const T* t_left_board, T* r) const {
    const T Xb[3] = {T(X.x()), T(X.y()), T(X.z())};
    T pl[3], pc[3], px[2];
    TransformPoint(q_left_board, t_left_board, Xb, pl);
    TransformPoint(q_cam_left, t_cam_left, pl, pc);
    if (!Model::Project(intr, pc, px)) return false;
    r[0] = (px[0] - T(obs.x())) * T(inv_sigma * *inv_scale);
    r[1] = (px[1] - T(obs.y())) * T(inv_sigma * *inv_scale);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& X_board, const Eigen::Vector2d& px, double sigma_px,
                                     const double* inv_scale) {
    return new ceres::AutoDiffCostFunction<RigCornerResidual, 2, Model::kNumParams, 4, 3, 4, 3>(
        new RigCornerResidual(X_board, px, sigma_px, inv_scale));
  }

  Eigen::Vector3d X;
  Eigen::Vector2d obs;
  double inv_sigma;
  const double* inv_scale;  // 1 / the noise scale of this residual type, estimated by the solver
};

// Rays of depth pixels, shared by all depth residuals: the ray of a depth pixel depends only on the
// IR intrinsics and the shift, so it is computed once per evaluation point (through the shared
// pinhole model, with its 2 x 11 Jacobian; solver/depth_ray_cache.h refreshes it) instead of once
// per residual. Residuals then use ray0 + J0 (theta - theta0), exact in value and derivative at the
// point being evaluated.
struct DepthRays {
  static constexpr int kTheta = PinholeModel::kNumParams + 2;  // IR intrinsics, then shift (u, v)
  std::vector<Eigen::Vector2i> pixels;
  std::array<double, kTheta> theta0{};
  std::vector<double> ray;   // 2 per pixel: x, y of the z = 1 ray
  std::vector<double> jac;   // 2 x kTheta per pixel, row major
  std::vector<char> valid;

  int Size() const { return static_cast<int>(pixels.size()); }
  const double* Ray(int i) const { return &ray[2 * i]; }
  const double* Jacobian(int i) const { return &jac[2 * kTheta * i]; }
};

// Ray (x, y of z = 1) of depth pixel (u, v) and its Jacobian with respect to [IR intrinsics, shift].
inline bool DepthRayWithJacobian(const double* ir, const double* shift, int u, int v, double* ray, double* jac) {
  using J = ceres::Jet<double, DepthRays::kTheta>;
  J irj[PinholeModel::kNumParams], sj[2], r[3];
  for (int k = 0; k < PinholeModel::kNumParams; ++k) irj[k] = J(ir[k], k);
  for (int k = 0; k < 2; ++k) sj[k] = J(shift[k], PinholeModel::kNumParams + k);
  if (!DepthPixelRay<PinholeModel>(irj, sj, J(u), J(v), r)) return false;
  ray[0] = r[0].a;
  ray[1] = r[1].a;
  for (int k = 0; k < DepthRays::kTheta; ++k) {
    jac[k] = r[0].v[k];
    jac[DepthRays::kTheta + k] = r[1].v[k];
  }
  return true;
}

// The ray of cached pixel `i` as a function of the live IR intrinsics and shift.
template <typename T>
void CachedRay(const DepthRays& cache, int i, const T* ir, const T* shift, T* x, T* y) {
  const double* r0 = cache.Ray(i);
  const double* J = cache.Jacobian(i);
  const double* th0 = cache.theta0.data();
  *x = T(r0[0]);
  *y = T(r0[1]);
  for (int k = 0; k < DepthRays::kTheta; ++k) {
    const T d = (k < PinholeModel::kNumParams ? ir[k] : shift[k - PinholeModel::kNumParams]) - T(th0[k]);
    *x += T(J[k]) * d;
    *y += T(J[DepthRays::kTheta + k]) * d;
  }
}

// f(Z) during the solve: f(Z) = f_ref + w0 (Z - Z_ref) / 1 m + w1 (Z^2 - Z_ref^2) / 1 m^2, i.e.
// f(Z_ref) is held at f_ref. This fixes the scale gauge between f and D (only f D is determined by
// data). w is in metres so that its Jacobian columns are of the size of the others (covariance
// rank detection is relative to the largest column).
struct DepthGauge {
  double z_ref_mm = 2000.0;
  double f_ref = 1.0;
  template <typename T>
  T Magnitude(const T* w, const T& z) const {
    const T zm = z * T(1e-3), zr = T(z_ref_mm * 1e-3);
    return T(f_ref) + w[0] * (zm - zr) + w[1] * (zm * zm - zr * zr);
  }
  // The raw depth the sensor reports for a true depth z_true: the solution of z + f(z) d = z_true,
  // by fixed-point iteration (|f'(z) d| is a few percent, so each step gains about 1.5 digits).
  template <typename T>
  T Measured(const T* w, const T& d, const T& z_true) const {
    T z = z_true;
    for (int i = 0; i < 6; ++i) z = z_true - Magnitude(w, z) * d;
    return z;
  }
};

// Depth residuals are formed in the sensor's measurement space: the measured depth against the
// depth the sensor would report for the plane, (z_meas - g^-1(Z_plane)) / sigma, with
// g(z) = z + f(z) D. Correcting the measurement instead, z_meas + f(z_meas) D - Z_plane, carries the
// noise as n (1 + f'(z) D), which the solver can shrink by bending f: a biased estimator that drags
// every shared parameter (docs/joint.md has the measurement).
template <typename T>
T DepthResidual(const DepthGauge& gauge, const T* w, const T& d, double z_meas, const T& z_plane, double inv_sigma) {
  return (T(z_meas) - gauge.Measured(w, d, z_plane)) * T(inv_sigma);
}

// What the depth functors share: the observation, its sigma and the type's noise scale.
struct DepthObservation {
  const DepthRays* cache;
  int index;
  double z, inv_sigma;
  DepthGauge gauge;
  const double* inv_scale;
  double InvSigma() const { return inv_sigma * *inv_scale; }
};

// The planes' depth along a ray (z = 1): a board plane from its pose, a wall plane m . p = 1.
template <typename T>
T BoardPlaneDepth(const T& x, const T& y, const T* q_ir_left, const T* t_ir_left, const T* q_left_board,
                  const T* t_left_board) {
  // Board plane in the ir frame: normal R e_z, through the board origin.
  const T ez[3] = {T(0), T(0), T(1)}, zero[3] = {T(0), T(0), T(0)};
  T n_left[3], n[3], o_left[3], o[3];
  ceres::UnitQuaternionRotatePoint(q_left_board, ez, n_left);
  ceres::UnitQuaternionRotatePoint(q_ir_left, n_left, n);
  TransformPoint(q_left_board, t_left_board, zero, o_left);
  TransformPoint(q_ir_left, t_ir_left, o_left, o);
  return (n[0] * o[0] + n[1] * o[1] + n[2] * o[2]) / (n[0] * x + n[1] * y + n[2]);
}

template <typename T>
T WallPlaneDepth(const T& x, const T& y, const T* m) {
  return T(1) / (m[0] * x + m[1] * y + m[2]);
}

// Depth of a board frame pixel: the measured depth against what the sensor reports where the pixel's
// ray meets the board plane given by the board pose and T_ir_left, divided by sigma(Z) (mm).
struct BoardDepthResidual {
  explicit BoardDepthResidual(DepthObservation o) : obs(o) {}
  template <typename T>
  bool operator()(const T* ir, const T* shift, const T* w, const T* d, const T* q_ir_left, const T* t_ir_left,
                  const T* q_left_board, const T* t_left_board, T* r) const {
    T x, y;
    CachedRay(*obs.cache, obs.index, ir, shift, &x, &y);
    r[0] = DepthResidual(obs.gauge, w, d[0], obs.z, BoardPlaneDepth(x, y, q_ir_left, t_ir_left, q_left_board, t_left_board),
                         obs.InvSigma());
    return true;
  }
  static ceres::CostFunction* Create(DepthObservation o) {
    return new ceres::AutoDiffCostFunction<BoardDepthResidual, 1, PinholeModel::kNumParams, 2, 2, 1, 4, 3, 4, 3>(
        new BoardDepthResidual(o));
  }
  DepthObservation obs;
};

// Depth of a wall frame pixel against the wall's own plane m . p = 1 (m = n / d, ir frame).
struct WallDepthResidual {
  explicit WallDepthResidual(DepthObservation o) : obs(o) {}
  template <typename T>
  bool operator()(const T* ir, const T* shift, const T* w, const T* d, const T* m, T* r) const {
    T x, y;
    CachedRay(*obs.cache, obs.index, ir, shift, &x, &y);
    r[0] = DepthResidual(obs.gauge, w, d[0], obs.z, WallPlaneDepth(x, y, m), obs.InvSigma());
    return true;
  }
  static ceres::CostFunction* Create(DepthObservation o) {
    return new ceres::AutoDiffCostFunction<WallDepthResidual, 1, PinholeModel::kNumParams, 2, 2, 1, 3>(new WallDepthResidual(o));
  }
  DepthObservation obs;
};

// D on a grid: the pixel's D is bilinear in the four surrounding nodes (weights given).
struct GridWeights {
  double w[4];  // nodes (i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)
  template <typename T>
  T Interpolate(const T* d0, const T* d1, const T* d2, const T* d3) const {
    return T(w[0]) * d0[0] + T(w[1]) * d1[0] + T(w[2]) * d2[0] + T(w[3]) * d3[0];
  }
};

struct BoardDepthGridResidual {
  BoardDepthGridResidual(DepthObservation o, GridWeights g) : obs(o), grid(g) {}
  template <typename T>
  bool operator()(const T* ir, const T* shift, const T* w, const T* d0, const T* d1, const T* d2, const T* d3,
                  const T* q_ir_left, const T* t_ir_left, const T* q_left_board, const T* t_left_board, T* r) const {
    T x, y;
    CachedRay(*obs.cache, obs.index, ir, shift, &x, &y);
    r[0] = DepthResidual(obs.gauge, w, grid.Interpolate(d0, d1, d2, d3), obs.z,
                         BoardPlaneDepth(x, y, q_ir_left, t_ir_left, q_left_board, t_left_board), obs.InvSigma());
    return true;
  }
  static ceres::CostFunction* Create(DepthObservation o, GridWeights g) {
    return new ceres::AutoDiffCostFunction<BoardDepthGridResidual, 1, PinholeModel::kNumParams, 2, 2, 1, 1, 1, 1, 4, 3, 4, 3>(
        new BoardDepthGridResidual(o, g));
  }
  DepthObservation obs;
  GridWeights grid;
};

struct WallDepthGridResidual {
  WallDepthGridResidual(DepthObservation o, GridWeights g) : obs(o), grid(g) {}
  template <typename T>
  bool operator()(const T* ir, const T* shift, const T* w, const T* d0, const T* d1, const T* d2, const T* d3, const T* m,
                  T* r) const {
    T x, y;
    CachedRay(*obs.cache, obs.index, ir, shift, &x, &y);
    r[0] = DepthResidual(obs.gauge, w, grid.Interpolate(d0, d1, d2, d3), obs.z, WallPlaneDepth(x, y, m), obs.InvSigma());
    return true;
  }
  static ceres::CostFunction* Create(DepthObservation o, GridWeights g) {
    return new ceres::AutoDiffCostFunction<WallDepthGridResidual, 1, PinholeModel::kNumParams, 2, 2, 1, 1, 1, 1, 3>(
        new WallDepthGridResidual(o, g));
  }
  DepthObservation obs;
  GridWeights grid;
};

// A weak Gaussian prior on a block, (x - x0) / sigma: it decides only along directions the data
// leave free (D's mean against board distances and focal lengths when boards face the camera
// squarely; the shape of f(Z) when all depth lies at one distance).
template <int N>
struct PriorResidual {
  PriorResidual(const double* x0, double sigma) : inv_sigma(1.0 / sigma) { std::copy(x0, x0 + N, prior); }
  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (int i = 0; i < N; ++i) r[i] = (x[i] - T(prior[i])) * T(inv_sigma);
    return true;
  }
  static ceres::CostFunction* Create(const double* x0, double sigma) {
    return new ceres::AutoDiffCostFunction<PriorResidual, N, N>(new PriorResidual(x0, sigma));
  }
  double prior[N];
  double inv_sigma;
};

}  // namespace rigcal
