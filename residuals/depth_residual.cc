#include "residuals/depth_residual.h"

#include <cmath>

#include <ceres/jet.h>
#include <ceres/rotation.h>

#include "residuals/rigid.h"

namespace rigcal {

namespace {

template <class Model>
bool RayWithJacobian(const double* ir, const double* shift, int u, int v, double* ray, double* jac) {
  constexpr int kN = Model::kNumParams + 2;
  using J = ceres::Jet<double, kN>;
  J irj[Model::kNumParams], sj[2], r[3];
  for (int k = 0; k < Model::kNumParams; ++k) irj[k] = J(ir[k], k);
  for (int k = 0; k < 2; ++k) sj[k] = J(shift[k], Model::kNumParams + k);
  if (!DepthPixelRay<Model>(irj, sj, J(u), J(v), r)) return false;
  ray[0] = r[0].a;
  ray[1] = r[1].a;
  for (int k = 0; k < kN; ++k) {
    jac[k] = r[0].v[k];
    jac[kN + k] = r[1].v[k];
  }
  return std::isfinite(ray[0]) && std::isfinite(ray[1]);
}

template <typename T>
void PlaneOf(const T* q_il, const T* t_il, const T* q_lb, const T* t_lb, T* plane) {
  const T ez[3] = {T(0), T(0), T(1)};
  T n_left[3], o_left[3];
  ceres::UnitQuaternionRotatePoint(q_lb, ez, n_left);
  ceres::UnitQuaternionRotatePoint(q_il, n_left, plane);
  TransformPoint(q_il, t_il, t_lb, o_left);  // the board origin, t_left_board, in the ir frame
  plane[3] = plane[0] * o_left[0] + plane[1] * o_left[1] + plane[2] * o_left[2];
}

}  // namespace

bool DepthRayWithJacobian(CameraModelType ir_model, const double* ir, const double* shift, int u, int v, double* ray,
                          double* jac) {
  return DispatchModel(ir_model, [&](auto m) { return RayWithJacobian<decltype(m)>(ir, shift, u, v, ray, jac); });
}

void BoardPlane(const double* q_ir_left, const double* t_ir_left, const double* q_left_board, const double* t_left_board,
                double plane[4]) {
  PlaneOf(q_ir_left, t_ir_left, q_left_board, t_left_board, plane);
}

void BoardPlaneWithJacobian(const double* q_ir_left, const double* t_ir_left, const double* q_left_board,
                            const double* t_left_board, double plane[4], double jac[56]) {
  using J = ceres::Jet<double, 14>;
  J q1[4], t1[3], q2[4], t2[3], out[4];
  for (int i = 0; i < 4; ++i) q1[i] = J(q_ir_left[i], i), q2[i] = J(q_left_board[i], 7 + i);
  for (int i = 0; i < 3; ++i) t1[i] = J(t_ir_left[i], 4 + i), t2[i] = J(t_left_board[i], 11 + i);
  PlaneOf(q1, t1, q2, t2, out);
  for (int r = 0; r < 4; ++r) {
    plane[r] = out[r].a;
    for (int c = 0; c < 14; ++c) jac[14 * r + c] = out[r].v[c];
  }
}

DepthResidual::DepthResidual(const DepthSampleSetup& s, int n_model) : s_(s), n_model_(n_model) {
  n_ir_ = s.rays->n_theta - 2;
  set_num_residuals(1);
  std::vector<int32_t>* sizes = mutable_parameter_block_sizes();
  sizes->push_back(n_ir_);
  sizes->push_back(2);
  sizes->push_back(n_model);
  for (int k = 0; k < s.num_d; ++k) sizes->push_back(1);
  if (s.planes) {
    for (int n : {4, 3, 4, 3}) sizes->push_back(n);
  } else {
    sizes->push_back(3);
  }
}

namespace {

// The live ray of the cached pixel: ray0 + J0 (theta - theta0).
void LiveRay(const DepthRays& rays, int i, const double* ir, const double* shift, int n_ir, double* x, double* y) {
  const double* r0 = rays.Ray(i);
  const double* J = rays.Jacobian(i);
  const int n = rays.n_theta;
  *x = r0[0];
  *y = r0[1];
  for (int k = 0; k < n; ++k) {
    const double d = (k < n_ir ? ir[k] : shift[k - n_ir]) - rays.theta0[k];
    if (d == 0.0) continue;
    *x += J[k] * d;
    *y += J[n + k] * d;
  }
}

}  // namespace

bool DepthResidual::Predict(double const* const* p, double* z_plane, double* m_predicted) const {
  if (!s_.rays->valid[s_.pixel]) return false;
  double x, y;
  LiveRay(*s_.rays, s_.pixel, p[0], p[1], n_ir_, &x, &y);
  double d = 0;
  for (int k = 0; k < s_.num_d; ++k) d += s_.d_weight[k] * p[3 + k][0];
  const int g = 3 + s_.num_d;
  double denom, z;
  if (s_.planes) {
    double plane[4];
    BoardPlane(p[g], p[g + 1], p[g + 2], p[g + 3], plane);
    denom = plane[0] * x + plane[1] * y + plane[2];
    z = plane[3] / denom;
  } else {
    const double* m = p[g];
    denom = m[0] * x + m[1] * y + m[2];
    z = 1.0 / denom;
  }
  if (!(z > 0) || !std::isfinite(z)) return false;
  *z_plane = z;
  return s_.model->Measured(*s_.gauge, p[2], d, z, m_predicted, nullptr, nullptr, nullptr);
}

bool DepthResidual::Evaluate(double const* const* p, double* residuals, double** jacobians) const {
  if (!s_.rays->valid[s_.pixel]) return false;
  double x, y;
  LiveRay(*s_.rays, s_.pixel, p[0], p[1], n_ir_, &x, &y);
  double d = 0;
  for (int k = 0; k < s_.num_d; ++k) d += s_.d_weight[k] * p[3 + k][0];
  const int g = 3 + s_.num_d;
  // Plane depth along the ray and its derivatives in (x, y) and in the plane's own parameters.
  double z, dz_dx, dz_dy, dz_dplane[4];  // board: d/d(n0, n1, n2, nd); wall: d/d(m0, m1, m2)
  if (s_.planes) {
    double plane[4];
    BoardPlane(p[g], p[g + 1], p[g + 2], p[g + 3], plane);
    const double denom = plane[0] * x + plane[1] * y + plane[2];
    z = plane[3] / denom;
    const double a = -z / denom;  // dZ/d(denom)
    dz_dx = a * plane[0], dz_dy = a * plane[1];
    dz_dplane[0] = a * x, dz_dplane[1] = a * y, dz_dplane[2] = a, dz_dplane[3] = 1.0 / denom;
  } else {
    const double* m = p[g];
    const double denom = m[0] * x + m[1] * y + m[2];
    z = 1.0 / denom;
    const double a = -z * z;
    dz_dx = a * m[0], dz_dy = a * m[1];
    dz_dplane[0] = a * x, dz_dplane[1] = a * y, dz_dplane[2] = a;
  }
  if (!(z > 0) || !std::isfinite(z)) return false;
  double m_pred, dm_dz, dm_dd, dm_ds[8];
  const bool want = jacobians != nullptr;
  if (!s_.model->Measured(*s_.gauge, p[2], d, z, &m_pred, want ? &dm_dz : nullptr, want ? &dm_dd : nullptr,
                          want ? dm_ds : nullptr))
    return false;
  const double w = s_.inv_sigma * *s_.inv_scale;
  residuals[0] = (s_.measured - m_pred) * w;
  if (!jacobians) return true;
  const double gz = -w * dm_dz;  // dr/dZ
  // IR intrinsics and shift through the cached ray Jacobian.
  const double* J = s_.rays->Jacobian(s_.pixel);
  const int n = s_.rays->n_theta;
  const double gx = gz * dz_dx, gy = gz * dz_dy;
  if (jacobians[0])
    for (int k = 0; k < n_ir_; ++k) jacobians[0][k] = gx * J[k] + gy * J[n + k];
  if (jacobians[1])
    for (int k = 0; k < 2; ++k) jacobians[1][k] = gx * J[n_ir_ + k] + gy * J[n + n_ir_ + k];
  if (jacobians[2])
    for (int k = 0; k < n_model_; ++k) jacobians[2][k] = -w * dm_ds[k];
  for (int k = 0; k < s_.num_d; ++k)
    if (jacobians[3 + k]) jacobians[3 + k][0] = -w * dm_dd * s_.d_weight[k];
  if (s_.planes) {
    // d(n, nd)/d(pose blocks) from the plane cache, valid at the evaluation point.
    const double* PJ = s_.planes->jac[s_.frame].data();
    const int offset[4] = {0, 4, 7, 11}, size[4] = {4, 3, 4, 3};
    for (int b = 0; b < 4; ++b) {
      double* out = jacobians[g + b];
      if (!out) continue;
      for (int c = 0; c < size[b]; ++c) {
        double sum = 0;
        for (int r = 0; r < 4; ++r) sum += dz_dplane[r] * PJ[14 * r + offset[b] + c];
        out[c] = gz * sum;
      }
    }
  } else if (jacobians[g]) {
    for (int c = 0; c < 3; ++c) jacobians[g][c] = gz * dz_dplane[c];
  }
  return true;
}

}  // namespace rigcal
