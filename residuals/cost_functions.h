// Ceres cost functors of the joint problem's corners and priors. Each is a small struct holding its
// observation, a templated operator() that calls the shared camera models, and a static Create().
// The depth residuals, with analytic Jacobians, are in residuals/depth_residual.h.
//
// Transforms are parameter blocks named by direction: `cam_left` maps left points into a camera,
// `left_board` maps board points into left (7 values [q, t], quaternions [w, x, y, z]).
#pragma once

#include <algorithm>
#include <array>
#include <vector>

#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>
#include <ceres/jet.h>
#include <ceres/rotation.h>
#include <Eigen/Core>

#include "residuals/camera_models.h"
#include "residuals/rigid.h"

namespace rigcal {

// Corner reprojection in the left camera: board point -> left -> pixel, divided by sigma (px).
// Poses are 7-value blocks [q, t] (residuals/rigid.h, PoseBlocks).
template <typename Model>
struct LeftCornerResidual {
  LeftCornerResidual(const Eigen::Vector3d& X_board, const Eigen::Vector2d& px, double sigma_px, const double* inv_scale)
      : X(X_board), obs(px), inv_sigma(1.0 / sigma_px), inv_scale(inv_scale) {}

  template <typename T>
  bool operator()(const T* intr, const T* left_board, T* r) const {
    const T Xb[3] = {T(X.x()), T(X.y()), T(X.z())};
    T p[3], px[2];
    TransformPointByPose(left_board, Xb, p);
    if (!Model::Project(intr, p, px)) return false;
    r[0] = (px[0] - T(obs.x())) * T(inv_sigma * *inv_scale);
    r[1] = (px[1] - T(obs.y())) * T(inv_sigma * *inv_scale);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& X_board, const Eigen::Vector2d& px, double sigma_px,
                                     const double* inv_scale) {
    return new ceres::AutoDiffCostFunction<LeftCornerResidual, 2, Model::kNumParams, 7>(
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
  bool operator()(const T* intr, const T* cam_left, const T* left_board, T* r) const {
    const T Xb[3] = {T(X.x()), T(X.y()), T(X.z())};
    T pl[3], pc[3], px[2];
    TransformPointByPose(left_board, Xb, pl);
    TransformPointByPose(cam_left, pl, pc);
    if (!Model::Project(intr, pc, px)) return false;
    r[0] = (px[0] - T(obs.x())) * T(inv_sigma * *inv_scale);
    r[1] = (px[1] - T(obs.y())) * T(inv_sigma * *inv_scale);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& X_board, const Eigen::Vector2d& px, double sigma_px,
                                     const double* inv_scale) {
    return new ceres::AutoDiffCostFunction<RigCornerResidual, 2, Model::kNumParams, 7, 7>(
        new RigCornerResidual(X_board, px, sigma_px, inv_scale));
  }

  Eigen::Vector3d X;
  Eigen::Vector2d obs;
  double inv_sigma;
  const double* inv_scale;  // 1 / the noise scale of this residual type, estimated by the solver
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

// Chosen coordinates of a block (size n) near x0, each with its own sigma, the other coordinates
// free: a held parameter's plausible spread carried into the covariance (solver/uncertainty/consider.h).
class CoordinatePrior : public ceres::CostFunction {
 public:
  CoordinatePrior(int n, std::vector<int> index, std::vector<double> x0, std::vector<double> sigma)
      : index_(std::move(index)), x0_(std::move(x0)), sigma_(std::move(sigma)) {
    set_num_residuals(static_cast<int>(index_.size()));
    mutable_parameter_block_sizes()->push_back(n);
  }
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    const int n = parameter_block_sizes()[0], m = num_residuals();
    for (int k = 0; k < m; ++k) r[k] = (p[0][index_[k]] - x0_[k]) / sigma_[k];
    if (J && J[0]) {
      std::fill(J[0], J[0] + m * n, 0.0);
      for (int k = 0; k < m; ++k) J[0][k * n + index_[k]] = 1.0 / sigma_[k];
    }
    return true;
  }

 private:
  std::vector<int> index_;
  std::vector<double> x0_, sigma_;
};

}  // namespace rigcal
