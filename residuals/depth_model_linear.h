// Zhang & Zhang's depth model (the second seed's first method): Z' = mu Z + eta, one scale and one
// offset for the whole map, no spatial pattern. On Kinect-style disparity d, Z = 1 / (c1 d + c0)
// is itself the linear model (linear in inverse depth): mu would scale c0 and c1 together and eta
// trades with them over any range of distances (on the kinect-v1 scenario a free eta went to 139 mm
// with c0, c1 following), so both are held at (1, 0) there (docs/conventions.md, "Depth").
#pragma once

#include <string>
#include <vector>

#include "residuals/depth_model.h"

namespace rigcal {

struct LinearDepthModel {
  static constexpr const char* kName = "linear";
  static constexpr int kMaxSolve = 4;  // mu, eta (+ c0, c1 for disparity)
  static constexpr bool kNegativeScale = true;  // no pattern: the scale is never used

  static bool HasPattern() { return false; }
  static bool Supports(DepthEncoding) { return true; }
  static bool Disparity(DepthEncoding e) { return e == DepthEncoding::kKinectDisparity; }
  static std::vector<DepthParamKey> FileKeys(DepthEncoding e) {
    std::vector<DepthParamKey> k = {{"mu", {"mu"}}, {"eta_mm", {"eta_mm"}}};
    if (Disparity(e)) k.push_back({"c0", {"c0"}}), k.push_back({"c1", {"c1"}});
    return k;
  }
  static std::vector<double> Identity(DepthEncoding e) {
    std::vector<double> p = {1.0, 0.0};
    if (Disparity(e)) p.push_back(3.1), p.push_back(-0.0029);
    return p;
  }
  static std::vector<std::string> SolveParamNames(DepthEncoding e) {
    std::vector<std::string> n = {"mu", "eta_mm"};
    if (Disparity(e)) n.push_back("c0"), n.push_back("c1");
    return n;
  }
  static std::vector<int> AlwaysHeld(DepthEncoding e) { return Disparity(e) ? std::vector<int>{0, 1} : std::vector<int>{}; }
  static std::vector<int> ShapeParams(DepthEncoding) { return {}; }
  static DepthGauge MakeGauge(const std::vector<double>&, DepthEncoding e) {
    DepthGauge g;
    g.encoding = e;
    return g;
  }
  static void ToSolve(const DepthGauge& g, const std::vector<double>& file, double* s, double* k) {
    *k = 1.0;
    const int n = Disparity(g.encoding) ? 4 : 2;
    for (int i = 0; i < n; ++i) s[i] = file[i];
  }
  static std::vector<double> FromSolve(const DepthGauge& g, const double* s, double) {
    return std::vector<double>(s, s + (Disparity(g.encoding) ? 4 : 2));
  }

  template <typename T>
  static bool Corrected(const DepthGauge& g, const T* s, const T&, const T& m, T* z) {
    const T raw_mm = Disparity(g.encoding) ? DisparityToMm(m, s[2], s[3]) : m;
    if (!(raw_mm > T(0))) return false;
    *z = s[0] * raw_mm + s[1];
    return *z > T(0);
  }
  template <typename T>
  static bool Measured(const DepthGauge& g, const T* s, const T&, const T& z_true, T* m) {
    if (!(z_true > T(0)) || !(s[0] > T(0))) return false;
    const T raw_mm = (z_true - s[1]) / s[0];
    if (!(raw_mm > T(0))) return false;
    *m = Disparity(g.encoding) ? MmToDisparity(raw_mm, s[2], s[3]) : raw_mm;
    return true;
  }
};

}  // namespace rigcal
