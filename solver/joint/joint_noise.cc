#include "solver/joint/joint_noise.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace rigcal {

std::vector<std::string> EstimateNoise(JointProblem* p, double corner_sigma_px) {
  const std::vector<double> r = p->Residuals();
  std::vector<std::vector<double>> by_kind(kNumResidualKinds);
  size_t k = 0;
  for (const auto& info : p->infos()) {
    const int dim = IsDepthKind(info.kind) ? 1 : 2;
    for (int j = 0; j < dim; ++j)
      if (std::isfinite(r[k + j])) by_kind[static_cast<int>(info.kind)].push_back(std::abs(r[k + j]));  // NaN: no value
    k += dim;
  }
  std::vector<std::string> lines;
  for (int kind = 0; kind < kNumResidualKinds; ++kind) {
    std::vector<double>& v = by_kind[kind];
    if (v.size() < 20) continue;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    const double factor = 1.4826 * v[v.size() / 2];
    if (!(factor > 0) || !std::isfinite(factor)) continue;
    const ResidualKind rk = static_cast<ResidualKind>(kind);
    p->SetNoiseScale(rk, p->NoiseScale(rk) * factor);
    std::ostringstream msg;
    msg << "noise of " << ResidualKindName(rk) << ": " << std::setprecision(3);
    if (IsDepthKind(rk)) msg << p->NoiseScale(rk) << " x the depth noise model (estimated)";
    else msg << corner_sigma_px * p->NoiseScale(rk) << " px (estimated)";
    lines.push_back(msg.str());
  }
  return lines;
}

}  // namespace rigcal
