// The depth residual of the joint problem, with analytic Jacobians: a depth pixel's measurement
// against what the sensor reports where the pixel's ray (shift, then the IR model) meets a plane,
// a board's (from its pose and T_ir_left) or a wall's (m . p = 1, ir frame). In the measurement space
// (docs/joint.md, "Depth residuals live in measurement space"):
//
//   r = (m_measured - M(Z_plane(ray), D(u, v), model)) / sigma
//
// with M the depth model's prediction (residuals/depth_model.h). Two caches, refreshed once per
// evaluation point (solver/joint/depth_geometry_cache.h), carry what many residuals share: every used
// pixel's ray with its Jacobian in the IR intrinsics and the shift, and every board frame's plane
// with its Jacobian in the four pose blocks. Each residual then costs a few dozen multiply-adds.
#pragma once

#include <array>
#include <vector>

#include <ceres/cost_function.h>
#include <Eigen/Core>

#include "residuals/camera_models.h"
#include "residuals/depth_model.h"
#include "residuals/row_losses.h"

namespace rigcal {

// Rays (x, y of the z = 1 ray) of depth pixels, linearised at theta0 = [IR intrinsics, shift u, v]:
// ray(theta) = ray0 + J0 (theta - theta0), exact in value and derivative at theta0.
struct DepthRays {
  CameraModelType ir_model = CameraModelType::kPinhole;
  int n_theta = 0;  // NumIntrinsics(ir_model) + 2
  std::vector<Eigen::Vector2i> pixels;
  std::vector<double> theta0;
  std::vector<double> ray;  // 2 per pixel
  std::vector<double> jac;  // 2 x n_theta per pixel, row major (x row, then y row)
  std::vector<char> valid;
  // More pixels without a ray than a few marginal ones (DepthGeometryCache sets it): rows then reject
  // the evaluation instead of sitting it out, so that no step can drop rows by folding the IR model.
  bool too_many_invalid = false;

  int Size() const { return static_cast<int>(pixels.size()); }
  const double* Ray(int i) const { return &ray[2 * i]; }
  const double* Jacobian(int i) const { return &jac[static_cast<size_t>(2 * n_theta) * i]; }
};

// Ray of depth pixel (u, v) and its 2 x (n_ir + 2) Jacobian in [IR intrinsics, shift], through the
// IR camera's own model. False where the model has no ray.
bool DepthRayWithJacobian(CameraModelType ir_model, const double* ir, const double* shift, int u, int v, double* ray,
                          double* jac);

// Board planes in the ir frame, one per board frame: [n, n . o] with n = R_ir_left R_left_board e_z and
// o = T_ir_left t_left_board, and its 4 x 14 Jacobian (row major) in q_ir_left (4), t_ir_left (3),
// q_left_board (4), t_left_board (3), the ambient parameters of those blocks.
struct BoardPlanes {
  std::vector<std::array<double, 4>> plane;
  std::vector<std::array<double, 56>> jac;
};
void BoardPlane(const double* q_ir_left, const double* t_ir_left, const double* q_left_board, const double* t_left_board,
                double plane[4]);
void BoardPlaneWithJacobian(const double* q_ir_left, const double* t_ir_left, const double* q_left_board,
                            const double* t_left_board, double plane[4], double jac[56]);

// One depth sample, a row of a DepthResidualBlock. Stored in float where float's 7 digits are far
// below the noise (a raw value: an integer count of the depth unit; a sigma; bilinear weights): a
// per-pixel-D calibration holds 3.25 M rows, and 48 bytes instead of 80 are 0.1 GB less of its peak.
struct DepthRow {
  int pixel = 0;                 // index into the rays
  float measured = 0;            // measurement: mm (depth_mm) or disparity units
  float inv_sigma = 1;           // 1 / sigma in the measurement's unit
  float d_weight[5] = {0, 0, 0, 0, 0};  // on the block's D blocks: D = sum w_k d_k (+ *d_fixed)
  // A term of D that the solve holds and updates between solves (the per-pixel detail, read at each
  // evaluation; no derivative), or nullptr.
  const double* d_fixed = nullptr;
  const ceres::LossFunction* loss = nullptr;  // the row's robust loss, applied inside the block
};
static_assert(sizeof(DepthRow) <= 48, "DepthRow is per depth pixel and frame: keep it small");

// What the rows of a block share.
struct DepthBlockSetup {
  const DepthRays* rays = nullptr;
  const BoardPlanes* planes = nullptr;  // board frames: the plane cache; nullptr for a wall
  int frame = 0;                        // index into planes
  const DepthModel* model = nullptr;
  const DepthGauge* gauge = nullptr;
  const double* inv_scale = nullptr;    // 1 / the residual type's estimated noise scale
  const bool* apply_loss = nullptr;     // the rows' losses on (solving) or off (statistics, covariance)
  int num_d = 0;                        // D blocks (size 1 each)
};

// Rows of one frame that share their D blocks (the nodes of one grid cell), in one Ceres block: one
// plane evaluation, one dense Jacobian and one Schur update for them all; each row keeps its own robust
// loss (residuals/row_losses.h). Parameter blocks, in order: IR intrinsics (n_ir), shift (2), depth
// model (solve parameters), the num_d D blocks, then for a board T_ir_left (7: [q, t]) and
// T_left_board (7), or for a wall m (3).
class DepthResidualBlock : public ceres::CostFunction, public RowLosses {
 public:
  DepthResidualBlock(const DepthBlockSetup& s, std::vector<DepthRow> rows, int n_model);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  // A row's plane depth along its ray and the predicted measurement, without Jacobians or loss: false
  // where the ray misses the plane or the model has no prediction.
  bool Predict(double const* const* parameters, int row, double* z_plane, double* m_predicted) const;

  int NumRows() const override { return static_cast<int>(rows_.size()); }
  const ceres::LossFunction* RowLoss(int row) const override { return rows_[row].loss; }
  const DepthRow& row(int i) const { return rows_[i]; }
  const DepthBlockSetup& setup() const { return s_; }

 private:
  DepthBlockSetup s_;
  std::vector<DepthRow> rows_;
  int n_ir_, n_model_;
};

}  // namespace rigcal
