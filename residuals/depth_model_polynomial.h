// The paper's depth model (Rzeszotarski & Strumillo, Eq. 9-10): Z' = Z + f(Z) D(u, v) with
// f(Z) = W0 + W1 Z + W2 Z^2 (Z in mm), on depth in mm or, for Kinect-style disparity d, on
// Z = 1 / (c1 d + c0) (docs/conventions.md, "Depth").
//
// Solve parametrisation (docs/joint.md, "Gauge"): only f(Z) D is determined, so f(Z_ref) is held at 1,
// f(Z) = 1 + w0 (Z - Z_ref) / 1 m + w1 (Z^2 - Z_ref^2) / 1 m^2, and D_solve = f_file(Z_ref) D_file carries
// millimetres at Z_ref. w is per metre so that its Jacobian columns are of the others' size.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "residuals/depth_model.h"

namespace rigcal {

struct PolynomialDepthModel {
  static constexpr const char* kName = "polynomial";
  static constexpr int kMaxSolve = 4;  // w0, w1 (+ c0, c1 for disparity)
  static constexpr bool kNegativeScale = true;  // D -> -D, W -> -W changes nothing

  static bool HasPattern() { return true; }
  static bool Supports(DepthEncoding) { return true; }
  static bool Disparity(DepthEncoding e) { return e == DepthEncoding::kKinectDisparity; }
  static std::vector<DepthParamKey> FileKeys(DepthEncoding e) {
    std::vector<DepthParamKey> k = {{"W", {"W0", "W1", "W2"}}};
    if (Disparity(e)) k.push_back({"c0", {"c0"}}), k.push_back({"c1", {"c1"}});
    return k;
  }
  static std::vector<double> Identity(DepthEncoding e) {
    std::vector<double> p = {0.0, 0.0, 0.0};
    if (Disparity(e)) p.push_back(3.1), p.push_back(-0.0029);
    return p;
  }
  static std::vector<std::string> SolveParamNames(DepthEncoding e) {
    std::vector<std::string> n = {"w0", "w1"};
    if (Disparity(e)) n.push_back("c0"), n.push_back("c1");
    return n;
  }
  static std::vector<int> AlwaysHeld(DepthEncoding) { return {}; }
  static std::vector<int> ShapeParams(DepthEncoding) { return {0, 1}; }
  static DepthGauge MakeGauge(const std::vector<double>&, DepthEncoding e) {
    DepthGauge g;
    g.encoding = e;
    g.z_ref_mm = 2000.0;
    return g;
  }
  static void ToSolve(const DepthGauge& g, const std::vector<double>& file, double* s, double* k) {
    const double zr = g.z_ref_mm;
    *k = file[0] + zr * (file[1] + zr * file[2]);  // f_file(Z_ref)
    if (std::abs(*k) < 1e-12) {
      *k = 0.0;  // no correction: D_solve = 0, f flat
      s[0] = s[1] = 0.0;
    } else {
      s[0] = file[1] * 1e3 / *k;
      s[1] = file[2] * 1e6 / *k;
    }
    if (Disparity(g.encoding)) s[2] = file[3], s[3] = file[4];
  }
  static std::vector<double> FromSolve(const DepthGauge& g, const double* s, double k) {
    const double zr = g.z_ref_mm * 1e-3;
    std::vector<double> f = {k * (1.0 - s[0] * zr - s[1] * zr * zr), k * s[0] * 1e-3, k * s[1] * 1e-6};
    if (Disparity(g.encoding)) f.push_back(s[2]), f.push_back(s[3]);
    return f;
  }

  // f_solve(Z), Z in mm.
  template <typename T>
  static T Magnitude(const DepthGauge& g, const T* s, const T& z_mm) {
    const T zm = z_mm * T(1e-3), zr = T(g.z_ref_mm * 1e-3);
    return T(1.0) + s[0] * (zm - zr) + s[1] * (zm * zm - zr * zr);
  }
  template <typename T>
  static bool Corrected(const DepthGauge& g, const T* s, const T& d, const T& m, T* z) {
    const T raw_mm = Disparity(g.encoding) ? DisparityToMm(m, s[2], s[3]) : m;
    if (!(raw_mm > T(0))) return false;
    *z = raw_mm + Magnitude(g, s, raw_mm) * d;
    return *z > T(0);
  }
  // The same with derivatives in closed form (the implicit function theorem on g = Z + f(Z) d - z = 0):
  // the solve's hot path, cheaper than Jets through the root below. Checked against central
  // differences in tests/residuals/depth_model_test.cc.
  static constexpr bool kAnalyticDerivatives = true;
  static bool MeasuredDerivatives(const DepthGauge& g, const double* s, double d, double z_true, double* m, double* dm_dz,
                                  double* dm_dd, double* dm_ds) {
    double z;
    if (!RawDepth(g, s, d, z_true, &z)) return false;
    const double zm = z * 1e-3, zr = g.z_ref_mm * 1e-3;
    const double a = 1.0 + (s[0] + 2.0 * s[1] * zm) * 1e-3 * d;
    // dZ/d(z_true, d, w0, w1)
    const double dZ_dz = 1.0 / a, dZ_dd = -Magnitude(g, s, z) / a;
    const double dZ_dw0 = -d * (zm - zr) / a, dZ_dw1 = -d * (zm * zm - zr * zr) / a;
    if (!Disparity(g.encoding)) {
      *m = z;
      if (dm_dz) *dm_dz = dZ_dz;
      if (dm_dd) *dm_dd = dZ_dd;
      if (dm_ds) dm_ds[0] = dZ_dw0, dm_ds[1] = dZ_dw1;
      return true;
    }
    const double c0 = s[2], c1 = s[3];
    *m = (1000.0 / z - c0) / c1;
    const double dm_dZ = -1000.0 / (z * z * c1);
    if (dm_dz) *dm_dz = dm_dZ * dZ_dz;
    if (dm_dd) *dm_dd = dm_dZ * dZ_dd;
    if (dm_ds) dm_ds[0] = dm_dZ * dZ_dw0, dm_ds[1] = dm_dZ * dZ_dw1, dm_ds[2] = -1.0 / c1, dm_ds[3] = -*m / c1;
    return true;
  }

  // The raw depth Z (mm) whose correction is z_true: Z + f(Z) d = z_true is a quadratic in Z,
  // A x^2 + B x + C = 0 with x = Z / 1 m, A = d w1, B = 1000 + d w0, C = d (1 - w0 x_ref - w1 x_ref^2) - z_true.
  // Its root on the rising branch (dg/dZ = (B + 2 A x) / 1000 = sqrt(B^2 - 4 A C) / 1000 > 0) in the
  // form without cancellation, x = -2 C / (B + sqrt(B^2 - 4 A C)); false where the correction folds
  // over (dg/dZ <= 0.1: no unique raw depth) or Z is not positive. One square root instead of the
  // Newton steps before (19% of a per-pixel-D calibration's time, `perf record`, 2026-12-17).
  template <typename T>
  static bool RawDepth(const DepthGauge& g, const T* s, const T& d, const T& z_true, T* z) {
    using std::sqrt;
    if (!(z_true > T(0))) return false;
    const T xr = T(g.z_ref_mm * 1e-3);
    const T A = d * s[1], B = T(1000.0) + d * s[0], C = d * (T(1.0) - s[0] * xr - s[1] * xr * xr) - z_true;
    const T disc = B * B - T(4.0) * A * C;
    if (!(disc > T(1e4))) return false;  // sqrt(disc) / 1000 = dg/dZ > 0.1
    const T root = sqrt(disc);
    *z = T(-2000.0) * C / (B + root);
    return *z > T(0);
  }

  template <typename T>
  static bool Measured(const DepthGauge& g, const T* s, const T& d, const T& z_true, T* m) {
    T z;
    if (!RawDepth(g, s, d, z_true, &z)) return false;
    *m = Disparity(g.encoding) ? MmToDisparity(z, s[2], s[3]) : z;
    return true;
  }
};

}  // namespace rigcal
