// Herrera et al.'s disparity-domain model (the second seed's second method): the raw Kinect
// disparity d is corrected to d_k = d + D(u, v) exp(a0 - a1 d), then Z = 1 / (c1 d_k + c0) (Z in m,
// here in mm). Only for disparity input (docs/conventions.md, "Depth").
//
// Solve parametrisation (docs/joint.md, "Gauge"): only D exp(a0) is determined, so the spatial term is
// D_solve exp(-a1 (d - d_ref)) with D_solve = exp(a0 - a1 d_ref) D_file in disparity units at d_ref,
// the disparity of 2 m at the start; k = exp(a0 - a1 d_ref) > 0, so D cannot change sign.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "residuals/depth_model.h"

namespace rigcal {

struct HerreraDepthModel {
  static constexpr const char* kName = "herrera";
  static constexpr int kMaxSolve = 3;  // a1, c0, c1
  static constexpr bool kNegativeScale = false;

  static bool HasPattern() { return true; }
  static bool Supports(DepthEncoding e) { return e == DepthEncoding::kKinectDisparity; }
  static std::vector<DepthParamKey> FileKeys(DepthEncoding) { return {{"c0", {"c0"}}, {"c1", {"c1"}}, {"alpha", {"a0", "a1"}}}; }
  static std::vector<double> Identity(DepthEncoding) { return {3.1, -0.0029, 0.0, 0.0}; }
  static std::vector<std::string> SolveParamNames(DepthEncoding) { return {"a1", "c0", "c1"}; }
  static std::vector<int> AlwaysHeld(DepthEncoding) { return {}; }
  static std::vector<int> ShapeParams(DepthEncoding) { return {0}; }
  static DepthGauge MakeGauge(const std::vector<double>& file, DepthEncoding e) {
    DepthGauge g;
    g.encoding = e;
    g.d_ref = MmToDisparity(2000.0, file[0], file[1]);
    if (!std::isfinite(g.d_ref)) g.d_ref = 0.0;
    return g;
  }
  static void ToSolve(const DepthGauge& g, const std::vector<double>& file, double* s, double* k) {
    *k = std::exp(file[2] - file[3] * g.d_ref);
    s[0] = file[3], s[1] = file[0], s[2] = file[1];
  }
  static std::vector<double> FromSolve(const DepthGauge& g, const double* s, double k) {
    // D_file = D_solve / k, so a0 - a1 d_ref = log k.
    return {s[1], s[2], std::log(k) + s[0] * g.d_ref, s[0]};
  }

  template <typename T>
  static T Spatial(const DepthGauge& g, const T* s, const T& d_solve, const T& disparity) {
    using std::exp;
    return d_solve * exp(-s[0] * (disparity - T(g.d_ref)));
  }
  template <typename T>
  static bool Corrected(const DepthGauge& g, const T* s, const T& d, const T& m, T* z) {
    const T dk = m + Spatial(g, s, d, m);
    *z = DisparityToMm(dk, s[1], s[2]);
    return *z > T(0);
  }
  // The raw disparity whose correction gives z_true: Newton on m + D e^(-a1 (m - d_ref)) = d_k from
  // m = d_k, a fixed number of steps so that Jet derivatives converge with the value.
  template <typename T>
  static bool Measured(const DepthGauge& g, const T* s, const T& d, const T& z_true, T* m) {
    using std::abs;
    if (!(z_true > T(0))) return false;
    const T dk = MmToDisparity(z_true, s[1], s[2]);
    T x = dk;
    for (int i = 0; i < 8; ++i) {
      const T e = Spatial(g, s, d, x);
      const T slope = T(1.0) - s[0] * e;
      if (!(slope > T(0.1))) return false;  // the correction folds over: no unique raw disparity
      x -= (x + e - dk) / slope;
    }
    if (!(abs(x + Spatial(g, s, d, x) - dk) < T(1e-6) * (abs(dk) + T(1.0)))) return false;
    *m = x;
    return true;
  }
};

}  // namespace rigcal
