// Keeps residuals/depth_residual.h's caches current: Ceres calls PrepareForEvaluation before every
// evaluation, with the parameter blocks already holding the point to evaluate, and the rays of every
// used depth pixel and the plane of every board frame are recomputed there (on all threads) once,
// instead of once per residual.
#pragma once

#include <vector>

#include <ceres/evaluation_callback.h>

#include "residuals/depth_residual.h"

namespace rigcal {

// The parameter blocks a board frame's plane depends on (T_ir_left, T_left_board).
struct BoardPlaneBlocks {
  const double* q_ir_left;
  const double* t_ir_left;
  const double* q_left_board;
  const double* t_left_board;
};

class DepthGeometryCache : public ceres::EvaluationCallback {
 public:
  DepthGeometryCache(CameraModelType ir_model, const double* ir_params, const double* shift_uv,
                     std::vector<Eigen::Vector2i> pixels, std::vector<BoardPlaneBlocks> boards, int threads);
  void PrepareForEvaluation(bool evaluate_jacobians, bool new_evaluation_point) override;
  void Update();  // recompute at the current parameter values
  const DepthRays& rays() const { return rays_; }
  const BoardPlanes& planes() const { return planes_; }
  int Find(int u, int v) const;  // index of a pixel, -1 if not cached

 private:
  const double* ir_;
  const double* shift_;
  std::vector<BoardPlaneBlocks> boards_;
  int threads_;
  int width_ = 0;
  std::vector<int> index_;  // v * width + u -> cache index
  DepthRays rays_;
  BoardPlanes planes_;
};

}  // namespace rigcal
