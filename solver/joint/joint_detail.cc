#include "solver/joint/joint_detail.h"

#include <algorithm>
#include <cmath>

namespace rigcal {
namespace {

// The pattern's variance is at least this share of the estimates' (a detail that is all noise is
// shrunk 1000-fold, not divided by zero).
constexpr double kMinPatternShare = 1e-3;
// The detail is kept only where the pattern is at least as large as its estimates' noise.
constexpr double kMaxShrink = 0.5;
// Rows are weighted as a Cauchy loss at 3 of their sigmas would weight them (flying pixels, edges).
constexpr double kRobustSigmas = 3.0;
// Step of the numeric derivative of each row in its pixel's detail (solve units, mm of f(Z_ref) D;
// the rows are close to linear in it).
constexpr double kStep = 1e-3;

}  // namespace

DetailUpdate UpdateDetail(JointProblem* p) {
  JointBlocks& b = p->mutable_blocks();
  DepthMapBlocks& m = b.dmap;
  DetailUpdate out;
  if (!m.detail || !b.has_depth || !b.depth_model->HasPattern() || p->holds().blocks.count("D")) return out;
  // Each depth row depends on its own pixel's detail only: one evaluation with every detail moved by
  // kStep gives every row's derivative.
  const std::vector<double> r0 = p->Residuals();
  const std::vector<double> saved = m.fine;
  for (double& d : m.fine) d += kStep;
  const std::vector<double> r1 = p->Residuals();
  std::copy(saved.begin(), saved.end(), m.fine.begin());  // in place: the depth rows point into m.fine
  size_t expected = 0;
  for (const ResidualInfo& info : p->infos()) expected += IsDepthKind(info.kind) ? 1 : 2;
  if (r0.size() != expected || r1.size() != expected) return out;  // not expected: one row per residual
  std::vector<double> gr(m.fine.size(), 0.0), gg(m.fine.size(), 0.0), rr(m.fine.size(), 0.0);
  std::vector<int> rows(m.fine.size(), 0);
  size_t k = 0;
  for (const ResidualInfo& info : p->infos()) {
    if (!IsDepthKind(info.kind)) {
      k += 2;
      continue;
    }
    const double r = r0[k], g = (r1[k] - r0[k]) / kStep;
    ++k;
    if (!std::isfinite(r) || !std::isfinite(g)) continue;  // a row without a value (JointProblem::Residuals)
    // Wall rows only, as the paper estimates D: a wall fills the view, so the residual a geometric
    // error leaves on it is smooth and goes with the grid part; a board's patch is not.
    if (info.kind != ResidualKind::kWallDepth) continue;
    const size_t px = static_cast<size_t>(info.where.y()) * m.width + static_cast<size_t>(info.where.x());
    const double t = r / kRobustSigmas, w = 1.0 / (1.0 + t * t);
    gr[px] += w * g * r;
    gg[px] += w * g * g;
    rr[px] += w * r * r;
    ++rows[px];
  }
  // The rows' noise from their scatter about their own pixel's best detail (pooled over the pixels
  // with two rows or more, as in a one-way analysis of variance): the pattern, common to a pixel's
  // rows, is not in it, whatever the residual types' noise scales are yet.
  double scatter = 0, dof = 0;
  for (size_t i = 0; i < gg.size(); ++i)
    if (gg[i] > 0 && rows[i] >= 2) scatter += std::max(0.0, rr[i] - gr[i] * gr[i] / gg[i]), dof += rows[i] - 1;
  const double sigma2 = dof > 0 ? scatter / dof : 1.0;
  // Each pixel's own estimate of its detail (noise variance sigma2 / gg), less what the grid can carry.
  std::vector<double> target(m.fine.size(), 0.0);
  int with_data = 0;
  double noise_var = 0;
  for (size_t i = 0; i < gg.size(); ++i)
    if (gg[i] > 0) target[i] = m.fine[i] - gr[i] / gg[i], noise_var += sigma2 / gg[i], ++with_data;
  if (with_data == 0) return out;
  RemoveGridPart(m, gg, &target);
  // Shrunk by the pattern's own size against the noise (empirical Bayes, as a Wiener filter): the
  // detail's variance over the pixels is the pattern's plus the estimates' noise. A fixed small prior
  // let 3 walls' noise into the detail and, through the boards' rows, the geometry (ir cx 24 px off);
  // a prior of 1% of a pixel's data biased the detail on nearly noise-free data (ir fx 1.3 px off).
  double sq_target = 0;
  for (size_t i = 0; i < gg.size(); ++i)
    if (gg[i] > 0) sq_target += target[i] * target[i];
  const double pattern_var = std::max(sq_target / with_data - noise_var / with_data, kMinPatternShare * sq_target / with_data);
  const double lambda = pattern_var > 0 ? sigma2 / pattern_var : 0.0;
  std::vector<double> next(m.fine.size(), 0.0), weight(m.fine.size(), 0.0);
  for (size_t i = 0; i < gg.size(); ++i)
    if (gg[i] > 0) next[i] = target[i] * gg[i] / (gg[i] + lambda), weight[i] = gg[i] + lambda;
  // The shrunk map less its grid part again, in the metric of the shrunk estimate's information.
  RemoveGridPart(m, weight, &next);
  out.shrink = lambda > 0 ? noise_var / with_data / (pattern_var + noise_var / with_data) : 0.0;
  // A pattern below its pixels' own noise is not estimated: the detail stays 0 and the grid is D.
  // Kept at that size it still moved the geometry (3 walls, 0.3 px: shrink 0.84, ir fx 13 px off).
  if (out.shrink > kMaxShrink) {
    std::fill(next.begin(), next.end(), 0.0);
    out.kept = false;
  }
  double change = 0, sq = 0;
  for (size_t i = 0; i < next.size(); ++i) {
    if (!(weight[i] > 0)) continue;
    change += (next[i] - m.fine[i]) * (next[i] - m.fine[i]);
    sq += next[i] * next[i];
    ++out.pixels;
  }
  // In place: the depth rows point into m.fine.
  std::copy(next.begin(), next.end(), m.fine.begin());
  out.rms = std::sqrt(sq / out.pixels);
  out.rms_change = std::sqrt(change / out.pixels);
  return out;
}

}  // namespace rigcal
