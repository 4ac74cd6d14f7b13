#include "residuals/depth_residual.h"

#include <algorithm>
#include <cmath>

#include <ceres/jet.h>
#include <ceres/rotation.h>
#include <Eigen/Dense>

#include "residuals/rigid.h"

namespace rigcal {

namespace {

// The ray in doubles (the model's own unprojection), then its derivatives by the implicit function
// theorem: at the ray r, Project(theta, r) = pixel(theta), so dr/dtheta = -(dProject/dr)^-1
// (dProject/dtheta - dpixel/dtheta). One projection with Jets of theta and one with Jets of r, instead of
// Jets through every Newton step of the unprojection (3x cheaper for the default rig's 300k rays).
template <class Model>
bool RayWithJacobian(const double* ir, const double* shift, int u, int v, double* ray, double* jac) {
  constexpr int kN = Model::kNumParams + 2;
  const double px[2] = {u + shift[0], v + shift[1]};
  double r[3];
  if (!Model::Unproject(ir, px, r)) return false;
  // dProject/dr at r (z = 1 fixed).
  using J2 = ceres::Jet<double, 2>;
  J2 k2[Model::kNumParams], p2[3] = {J2(r[0], 0), J2(r[1], 1), J2(1.0)}, q2[2];
  for (int k = 0; k < Model::kNumParams; ++k) k2[k] = J2(ir[k]);
  if (!Model::Project(k2, p2, q2)) return false;
  Eigen::Matrix2d A;
  A << q2[0].v[0], q2[0].v[1], q2[1].v[0], q2[1].v[1];
  const double det = A.determinant();
  if (!(std::abs(det) > 1e-12) || !std::isfinite(det)) return false;
  const Eigen::Matrix2d Ainv = A.inverse();
  // dProject/dtheta at r; the pixel's own derivative is 1 in the shift.
  using JN = ceres::Jet<double, kN>;
  JN kn[Model::kNumParams], pn[3] = {JN(r[0]), JN(r[1]), JN(1.0)}, qn[2];
  for (int k = 0; k < Model::kNumParams; ++k) kn[k] = JN(ir[k], k);
  if (!Model::Project(kn, pn, qn)) return false;
  ray[0] = r[0];
  ray[1] = r[1];
  for (int k = 0; k < kN; ++k) {
    Eigen::Vector2d b(qn[0].v[k], qn[1].v[k]);
    if (k == Model::kNumParams) b.x() -= 1.0;
    if (k == Model::kNumParams + 1) b.y() -= 1.0;
    const Eigen::Vector2d d = -Ainv * b;
    jac[k] = d.x();
    jac[kN + k] = d.y();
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

DepthResidualBlock::DepthResidualBlock(const DepthBlockSetup& s, std::vector<DepthRow> rows, int n_model)
    : s_(s), rows_(std::move(rows)), n_model_(n_model) {
  n_ir_ = s.rays->n_theta - 2;
  set_num_residuals(static_cast<int>(rows_.size()));
  std::vector<int32_t>* sizes = mutable_parameter_block_sizes();
  sizes->push_back(n_ir_);
  sizes->push_back(2);
  sizes->push_back(n_model);
  for (int k = 0; k < s.num_d; ++k) sizes->push_back(1);
  if (s.planes) {
    sizes->push_back(7);
    sizes->push_back(7);
  } else {
    sizes->push_back(3);
  }
}

namespace {

// The live ray of the cached pixel: ray0 + J0 (theta - theta0).
void LiveRay(const DepthRays& rays, int i, const double* delta, double* x, double* y) {
  const double* r0 = rays.Ray(i);
  const double* J = rays.Jacobian(i);
  const int n = rays.n_theta;
  *x = r0[0];
  *y = r0[1];
  for (int k = 0; k < n; ++k) {
    if (delta[k] == 0.0) continue;
    *x += J[k] * delta[k];
    *y += J[n + k] * delta[k];
  }
}

// theta - theta0 of the ray cache, [IR intrinsics, shift].
void ThetaDelta(const DepthRays& rays, const double* ir, const double* shift, int n_ir, double* delta) {
  for (int k = 0; k < n_ir; ++k) delta[k] = ir[k] - rays.theta0[k];
  delta[n_ir] = shift[0] - rays.theta0[n_ir];
  delta[n_ir + 1] = shift[1] - rays.theta0[n_ir + 1];
}

}  // namespace

bool DepthResidualBlock::Predict(double const* const* p, int row, double* z_plane, double* m_predicted) const {
  const DepthRow& r = rows_[row];
  if (!s_.rays->valid[r.pixel]) return false;
  double delta[16];
  ThetaDelta(*s_.rays, p[0], p[1], n_ir_, delta);
  double x, y;
  LiveRay(*s_.rays, r.pixel, delta, &x, &y);
  double d = r.d_fixed ? *r.d_fixed : 0.0;
  for (int k = 0; k < s_.num_d; ++k) d += r.d_weight[k] * p[3 + k][0];
  const int g = 3 + s_.num_d;
  double z;
  if (s_.planes) {
    double plane[4];
    BoardPlane(p[g], p[g] + 4, p[g + 1], p[g + 1] + 4, plane);
    z = plane[3] / (plane[0] * x + plane[1] * y + plane[2]);
  } else {
    const double* m = p[g];
    z = 1.0 / (m[0] * x + m[1] * y + m[2]);
  }
  if (!(z > 0) || !std::isfinite(z)) return false;
  *z_plane = z;
  return s_.model->Measured(*s_.gauge, p[2], d, z, m_predicted, nullptr, nullptr, nullptr);
}

bool DepthResidualBlock::Evaluate(double const* const* p, double* residuals, double** jacobians) const {
  const int g = 3 + s_.num_d;
  const int n = s_.rays->n_theta;
  double delta[16];
  ThetaDelta(*s_.rays, p[0], p[1], n_ir_, delta);
  double plane[4];
  const double* m = p[g];
  if (s_.planes) BoardPlane(p[g], p[g] + 4, p[g + 1], p[g + 1] + 4, plane);
  const bool robust = s_.apply_loss && *s_.apply_loss;
  const double w_type = *s_.inv_scale;
  const double* PJ = s_.planes ? s_.planes->jac[s_.frame].data() : nullptr;
  for (size_t i = 0; i < rows_.size(); ++i) {
    const DepthRow& row = rows_[i];
    if (!s_.rays->valid[row.pixel]) {
      // The IR model cannot unproject this pixel here (a distortion that folds near the image's
      // corner): the row sits out this evaluation instead of rejecting the step. Rejected, one such
      // pixel of 19064 stopped a 1 px realization's first solve at its start (docs/joint.md,
      // "Analytic Jacobians and two caches"). Unless many have no ray: rows sitting out lower the
      // cost, and a step that folds the model over most walls was taken (cost 44791 -> 609).
      if (s_.rays->too_many_invalid) return false;
      residuals[i] = 0.0;
      if (jacobians)
        for (size_t b = 0; b < parameter_block_sizes().size(); ++b)
          if (jacobians[b]) std::fill_n(jacobians[b] + i * parameter_block_sizes()[b], parameter_block_sizes()[b], 0.0);
      continue;
    }
    double x, y;
    LiveRay(*s_.rays, row.pixel, delta, &x, &y);
    double d = row.d_fixed ? *row.d_fixed : 0.0;
    for (int k = 0; k < s_.num_d; ++k) d += row.d_weight[k] * p[3 + k][0];
    // Plane depth along the ray and its derivatives in (x, y) and in the plane's own parameters.
    double z, dz_dx, dz_dy, dz_dplane[4] = {0, 0, 0, 0};  // board: d/d(n0, n1, n2, nd); wall: d/d(m0, m1, m2)
    if (s_.planes) {
      const double denom = plane[0] * x + plane[1] * y + plane[2];
      z = plane[3] / denom;
      const double a = -z / denom;
      dz_dx = a * plane[0], dz_dy = a * plane[1];
      dz_dplane[0] = a * x, dz_dplane[1] = a * y, dz_dplane[2] = a, dz_dplane[3] = 1.0 / denom;
    } else {
      const double denom = m[0] * x + m[1] * y + m[2];
      z = 1.0 / denom;
      const double a = -z * z;
      dz_dx = a * m[0], dz_dy = a * m[1];
      dz_dplane[0] = a * x, dz_dplane[1] = a * y, dz_dplane[2] = a;
    }
    if (!(z > 0) || !std::isfinite(z)) return false;
    double m_pred, dm_dz = 0, dm_dd = 0, dm_ds[8];
    const bool want = jacobians != nullptr;
    if (!s_.model->Measured(*s_.gauge, p[2], d, z, &m_pred, want ? &dm_dz : nullptr, want ? &dm_dd : nullptr,
                            want ? dm_ds : nullptr))
      return false;
    const double w = row.inv_sigma * w_type;
    double r = (row.measured - m_pred) * w;
    const double scale = robust ? ApplyRowLoss(row.loss, &r) : 1.0;
    residuals[i] = r;
    if (!jacobians) continue;
    const double gz = -w * dm_dz * scale;  // dr/dZ
    const double gx = gz * dz_dx, gy = gz * dz_dy;
    const double* J = s_.rays->Jacobian(row.pixel);
    if (jacobians[0]) {
      double* out = jacobians[0] + i * n_ir_;
      for (int k = 0; k < n_ir_; ++k) out[k] = gx * J[k] + gy * J[n + k];
    }
    if (jacobians[1]) {
      double* out = jacobians[1] + i * 2;
      for (int k = 0; k < 2; ++k) out[k] = gx * J[n_ir_ + k] + gy * J[n + n_ir_ + k];
    }
    if (jacobians[2]) {
      double* out = jacobians[2] + i * n_model_;
      for (int k = 0; k < n_model_; ++k) out[k] = -w * scale * dm_ds[k];
    }
    for (int k = 0; k < s_.num_d; ++k)
      if (jacobians[3 + k]) jacobians[3 + k][i] = -w * scale * dm_dd * row.d_weight[k];
    if (s_.planes) {
      // d(n, nd)/d(T_ir_left, T_left_board) from the plane cache, valid at the evaluation point.
      for (int b = 0; b < 2; ++b) {
        double* out = jacobians[g + b];
        if (!out) continue;
        out += i * 7;
        for (int c = 0; c < 7; ++c) {
          double sum = 0;
          for (int r4 = 0; r4 < 4; ++r4) sum += dz_dplane[r4] * PJ[14 * r4 + 7 * b + c];
          out[c] = gz * sum;
        }
      }
    } else if (jacobians[g]) {
      for (int c = 0; c < 3; ++c) jacobians[g][i * 3 + c] = gz * dz_dplane[c];
    }
  }
  return true;
}

}  // namespace rigcal
