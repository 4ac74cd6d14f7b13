// Keeps residuals/cost_functions.h's DepthRays current: Ceres calls PrepareForEvaluation before
// every evaluation, with the parameter blocks already holding the point to evaluate.
#pragma once

#include <ceres/evaluation_callback.h>

#include "residuals/cost_functions.h"

namespace rigcal {

class DepthRayCache : public ceres::EvaluationCallback {
 public:
  DepthRayCache(const double* ir_params, const double* shift_uv, std::vector<Eigen::Vector2i> pixels, int threads);
  void PrepareForEvaluation(bool evaluate_jacobians, bool new_evaluation_point) override;
  void Update();  // recompute at the current parameter values
  const DepthRays& rays() const { return rays_; }
  int Find(int u, int v) const;  // index of a pixel, -1 if not cached

 private:
  const double* ir_;
  const double* shift_;
  int threads_;
  int width_ = 0;
  std::vector<int> index_;  // v * width + u -> cache index
  DepthRays rays_;
};

}  // namespace rigcal
