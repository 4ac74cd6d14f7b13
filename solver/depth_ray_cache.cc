#include "solver/depth_ray_cache.h"

#include <algorithm>

#include "io/parallel.h"

namespace rigcal {

DepthRayCache::DepthRayCache(const double* ir_params, const double* shift_uv, std::vector<Eigen::Vector2i> pixels, int threads)
    : ir_(ir_params), shift_(shift_uv), threads_(threads) {
  rays_.pixels = std::move(pixels);
  const int n = rays_.Size();
  rays_.ray.assign(2 * n, 0.0);
  rays_.jac.assign(2 * DepthRays::kTheta * n, 0.0);
  rays_.valid.assign(n, 0);
  int h = 0;
  for (const auto& p : rays_.pixels) width_ = std::max(width_, p.x() + 1), h = std::max(h, p.y() + 1);
  index_.assign(static_cast<size_t>(width_) * h, -1);
  for (int i = 0; i < n; ++i) index_[rays_.pixels[i].y() * width_ + rays_.pixels[i].x()] = i;
  Update();
}

int DepthRayCache::Find(int u, int v) const {
  if (u < 0 || v < 0 || u >= width_) return -1;
  const size_t k = static_cast<size_t>(v) * width_ + u;
  return k < index_.size() ? index_[k] : -1;
}

void DepthRayCache::PrepareForEvaluation(bool, bool new_evaluation_point) {
  if (new_evaluation_point) Update();
}

void DepthRayCache::Update() {
  for (int k = 0; k < PinholeModel::kNumParams; ++k) rays_.theta0[k] = ir_[k];
  rays_.theta0[PinholeModel::kNumParams] = shift_[0];
  rays_.theta0[PinholeModel::kNumParams + 1] = shift_[1];
  const int n = rays_.Size();
  const int chunk = 4096;
  ParallelFor((n + chunk - 1) / chunk, [&](int c) {
    for (int i = c * chunk; i < std::min(n, (c + 1) * chunk); ++i) {
      const auto& p = rays_.pixels[i];
      rays_.valid[i] = DepthRayWithJacobian(ir_, shift_, p.x(), p.y(), &rays_.ray[2 * i], &rays_.jac[2 * DepthRays::kTheta * i]);
    }
  }, threads_);
}

}  // namespace rigcal
