#include "solver/joint/joint_residuals.h"

#include <algorithm>
#include <cmath>

namespace rigcal {

ResidualValues EvaluateResiduals(JointProblem* p) {
  ResidualValues v;
  v.normalised = p->Residuals();
  v.physical.resize(v.normalised.size());
  size_t k = 0;
  for (const auto& info : p->infos()) {
    v.first.push_back(static_cast<int>(k));
    const int dim = IsDepthKind(info.kind) ? 1 : 2;
    const double unit = info.sigma * p->NoiseScale(info.kind);
    for (int j = 0; j < dim; ++j, ++k) v.physical[k] = v.normalised[k] * unit;
  }
  return v;
}

ResidualSummary Summarize(const JointProblem& p, const ResidualValues& values) {
  ResidualSummary out;
  std::map<ResidualKind, std::vector<double>> by_kind;
  std::map<ResidualKind, std::map<int, std::pair<double, int>>> by_frame;
  std::map<ResidualKind, std::map<int, double>> sum_frame;
  const JointBlocks& b = p.blocks();
  for (size_t i = 0; i < p.infos().size(); ++i) {
    const ResidualInfo& info = p.infos()[i];
    const int k = values.first[i];
    const bool depth = IsDepthKind(info.kind);
    double sq = 0;
    for (int j = 0; j < (depth ? 1 : 2); ++j) sq += values.physical[k + j] * values.physical[k + j];
    if (!std::isfinite(sq)) continue;  // no value here (JointProblem::Residuals), said in the log
    by_kind[info.kind].push_back(std::sqrt(sq));
    auto& f = by_frame[info.kind][info.frame];
    f.first += sq, f.second += 1;
    if (depth) sum_frame[info.kind][info.frame] += values.physical[k];
    else {
      const char* cam = info.kind == ResidualKind::kLeft ? "left" : info.kind == ResidualKind::kRight ? "right" : "ir";
      out.corner_residuals[cam].emplace_back(info.where, Eigen::Vector2d(values.physical[k], values.physical[k + 1]));
    }
  }
  const std::string depth_unit = p.measurement().Unit();
  for (auto& [kind, v] : by_kind) {
    ResidualStats s;
    s.name = ResidualKindName(kind);
    s.unit = IsDepthKind(kind) ? depth_unit : "px";
    s.count = static_cast<int>(v.size());
    double sq = 0;
    for (double x : v) sq += x * x;
    s.rms = std::sqrt(sq / v.size());
    s.max_abs = *std::max_element(v.begin(), v.end());
    std::vector<double> m = v;
    std::nth_element(m.begin(), m.begin() + m.size() / 2, m.end());
    s.median_abs = m[m.size() / 2];
    out.stats.push_back(s);
    for (const auto& [frame, acc] : by_frame[kind]) {
      const std::string name = kind == ResidualKind::kWallDepth ? b.wall_stems[frame] : b.stems[frame];
      out.frame_rms[s.name][name] = std::sqrt(acc.first / acc.second);
      if (IsDepthKind(kind)) out.frame_mean[s.name][name] = sum_frame[kind][frame] / acc.second;
    }
  }
  return out;
}

}  // namespace rigcal
