// How a depth model written as a struct of static, scalar-templated functions becomes a DepthModel:
// the adapter evaluates the model with ceres::Jet for its derivatives, so each model states its
// equations once (residuals/depth_model_*.h) for values, Jacobians and every caller.
#pragma once

#include <type_traits>

#include <ceres/jet.h>

#include "residuals/depth_model.h"

namespace rigcal {

// M provides: kName, kMaxSolve (most solve parameters over encodings), kNegativeScale, HasPattern(), Supports(e),
// FileKeys(e), Identity(e), SolveParamNames(e), MakeGauge(file, e), ToSolve(g, file, solve, k),
// FromSolve(g, solve, k), AlwaysHeld(e), ShapeParams(e), and the templated Corrected(g, s, d, m, z) and
// Measured(g, s, d, z, m).
// A model may give its derivatives in closed form (kAnalyticDerivatives, MeasuredDerivatives).
template <class M, class = void>
struct HasAnalytic : std::false_type {};
template <class M>
struct HasAnalytic<M, std::void_t<decltype(M::kAnalyticDerivatives)>> : std::true_type {};

template <class M>
class DepthModelAdapter : public DepthModel {
 public:
  const char* Name() const override { return M::kName; }
  bool HasPattern() const override { return M::HasPattern(); }
  bool Supports(DepthEncoding e) const override { return M::Supports(e); }
  std::vector<DepthParamKey> FileKeys(DepthEncoding e) const override { return M::FileKeys(e); }
  std::vector<double> Identity(DepthEncoding e) const override { return M::Identity(e); }
  std::vector<std::string> SolveParamNames(DepthEncoding e) const override { return M::SolveParamNames(e); }
  DepthGauge MakeGauge(const std::vector<double>& file, DepthEncoding e) const override { return M::MakeGauge(file, e); }
  void ToSolve(const DepthGauge& g, const std::vector<double>& file, double* solve, double* k) const override {
    M::ToSolve(g, file, solve, k);
  }
  std::vector<double> FromSolve(const DepthGauge& g, const double* solve, double k) const override {
    return M::FromSolve(g, solve, k);
  }
  bool AllowsNegativeScale() const override { return M::kNegativeScale; }
  std::vector<int> AlwaysHeld(DepthEncoding e) const override { return M::AlwaysHeld(e); }
  std::vector<int> ShapeParams(DepthEncoding e) const override { return M::ShapeParams(e); }

  bool Corrected(const DepthGauge& g, const double* solve, double d, double m, double* z_mm) const override {
    return M::Corrected(g, solve, d, m, z_mm) && std::isfinite(*z_mm);
  }

  bool Measured(const DepthGauge& g, const double* solve, double d, double z_mm, double* m, double* dm_dz,
                double* dm_dd, double* dm_dsolve) const override {
    if (!dm_dz && !dm_dd && !dm_dsolve) return M::Measured(g, solve, d, z_mm, m) && std::isfinite(*m);
    if constexpr (HasAnalytic<M>::value) {
      if (M::kAnalyticDerivatives) return M::MeasuredDerivatives(g, solve, d, z_mm, m, dm_dz, dm_dd, dm_dsolve) && std::isfinite(*m);
    }
    using J = ceres::Jet<double, 2 + M::kMaxSolve>;
    const int n = NumSolveParams(g.encoding);
    J s[M::kMaxSolve];
    for (int i = 0; i < n; ++i) s[i] = J(solve[i], 2 + i);
    J out;
    if (!M::Measured(g, s, J(d, 1), J(z_mm, 0), &out) || !std::isfinite(out.a)) return false;
    *m = out.a;
    if (dm_dz) *dm_dz = out.v[0];
    if (dm_dd) *dm_dd = out.v[1];
    if (dm_dsolve)
      for (int i = 0; i < n; ++i) dm_dsolve[i] = out.v[2 + i];
    return true;
  }
};

}  // namespace rigcal
