#include "solver/joint/depth_geometry_cache.h"

#include <algorithm>

#include "io/parallel.h"

namespace rigcal {

DepthGeometryCache::DepthGeometryCache(CameraModelType ir_model, const double* ir_params, const double* shift_uv,
                                       std::vector<Eigen::Vector2i> pixels, std::vector<BoardPlaneBlocks> boards,
                                       int threads)
    : ir_(ir_params), shift_(shift_uv), boards_(std::move(boards)), threads_(threads) {
  rays_.ir_model = ir_model;
  rays_.n_theta = NumIntrinsics(ir_model) + 2;
  rays_.pixels = std::move(pixels);
  const int n = rays_.Size();
  rays_.theta0.assign(rays_.n_theta, 0.0);
  rays_.ray.assign(2 * n, 0.0);
  rays_.jac.assign(static_cast<size_t>(2 * rays_.n_theta) * n, 0.0);
  rays_.valid.assign(n, 0);
  planes_.plane.resize(boards_.size());
  planes_.jac.resize(boards_.size());
  int h = 0;
  for (const auto& p : rays_.pixels) width_ = std::max(width_, p.x() + 1), h = std::max(h, p.y() + 1);
  index_.assign(static_cast<size_t>(width_) * h, -1);
  for (int i = 0; i < n; ++i) index_[static_cast<size_t>(rays_.pixels[i].y()) * width_ + rays_.pixels[i].x()] = i;
  Update();
}

int DepthGeometryCache::Find(int u, int v) const {
  if (u < 0 || v < 0 || u >= width_) return -1;
  const size_t k = static_cast<size_t>(v) * width_ + u;
  return k < index_.size() ? index_[k] : -1;
}

void DepthGeometryCache::PrepareForEvaluation(bool, bool new_evaluation_point) {
  if (new_evaluation_point) Update();
}

void DepthGeometryCache::Update() {
  const int n_ir = rays_.n_theta - 2;
  for (int k = 0; k < n_ir; ++k) rays_.theta0[k] = ir_[k];
  rays_.theta0[n_ir] = shift_[0];
  rays_.theta0[n_ir + 1] = shift_[1];
  const int n = rays_.Size();
  const int chunk = 4096;
  const size_t stride = 2 * rays_.n_theta;
  ParallelFor((n + chunk - 1) / chunk, [&](int c) {
    for (int i = c * chunk; i < std::min(n, (c + 1) * chunk); ++i) {
      const auto& p = rays_.pixels[i];
      rays_.valid[i] = DepthRayWithJacobian(rays_.ir_model, ir_, shift_, p.x(), p.y(), &rays_.ray[2 * i], &rays_.jac[stride * i]);
    }
  }, threads_);
  // A few marginal pixels may lack a ray (their rows sit the evaluation out); more than 1 in 1000
  // means the step folded the IR model, and the evaluation is refused (residuals/depth_residual.h).
  const long invalid = std::count(rays_.valid.begin(), rays_.valid.end(), 0);
  rays_.too_many_invalid = invalid > std::max(1, n / 1000);
  for (size_t f = 0; f < boards_.size(); ++f) {
    const BoardPlaneBlocks& b = boards_[f];
    BoardPlaneWithJacobian(b.q_ir_left, b.t_ir_left, b.q_left_board, b.t_left_board, planes_.plane[f].data(), planes_.jac[f].data());
  }
}

}  // namespace rigcal
