#include "residuals/sphere_depth_residual.h"

#include <cmath>

#include <ceres/jet.h>
#include <ceres/rotation.h>

#include "residuals/camera_models.h"
#include "residuals/sphere.h"

namespace rigcal {

BallMeasurementCost::BallMeasurementCost(const BallPixel& p, double radius_mm, double sigma, const Eigen::Matrix3d& R0,
                                         const DepthModel& model, const DepthGauge& gauge)
    : p_(p), radius_(radius_mm), sigma_(sigma), R0_(R0), model_(&model), gauge_(gauge), n_model_(model.NumSolveParams(gauge.encoding)) {
  set_num_residuals(1);
  for (int n : {PinholeModel::kNumParams, 3, 3, 3, n_model_}) mutable_parameter_block_sizes()->push_back(n);
}

bool BallMeasurementCost::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  // The ball's depth along the ray with Jets of the 9 pinhole intrinsics, dr, t and the centre (18).
  using J = ceres::Jet<double, 18>;
  J k[9], dr[3], t[3], centre[3];
  for (int i = 0; i < 9; ++i) k[i] = J(x[0][i], i);
  for (int i = 0; i < 3; ++i) dr[i] = J(x[1][i], 9 + i), t[i] = J(x[2][i], 12 + i), centre[i] = J(x[3][i], 15 + i);
  const J px[2] = {J(p_.u), J(p_.v)};
  J d[3];
  if (!PinholeModel::Unproject(k, px, d)) return false;
  J c0[3], c[3];
  for (int i = 0; i < 3; ++i) c0[i] = R0_(i, 0) * centre[0] + R0_(i, 1) * centre[1] + R0_(i, 2) * centre[2];
  ceres::AngleAxisRotatePoint(dr, c0, c);
  for (int i = 0; i < 3; ++i) c[i] += t[i];
  J z;
  BallDepthAlongRay(d, c, J(radius_), &z);
  double m = 0, dm_dz = 0;
  std::vector<double> dm_ds(n_model_, 0.0);
  if (!(z.a > 0) || !model_->Measured(gauge_, x[4], 0.0, z.a, &m, &dm_dz, nullptr, dm_ds.data())) return false;
  residuals[0] = (p_.measured - m) / sigma_;
  if (!std::isfinite(residuals[0])) return false;
  if (!jacobians) return true;
  const double g = -dm_dz / sigma_;
  const int offset[4] = {0, 9, 12, 15}, size[4] = {9, 3, 3, 3};
  for (int b = 0; b < 4; ++b) {
    if (!jacobians[b]) continue;
    for (int i = 0; i < size[b]; ++i) jacobians[b][i] = g * z.v[offset[b] + i];
  }
  if (jacobians[4])
    for (int i = 0; i < n_model_; ++i) jacobians[4][i] = -dm_ds[i] / sigma_;
  return true;
}

}  // namespace rigcal
