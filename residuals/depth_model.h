// The depth sensor's model (CONTRACT.md): depth pixel (u, v) sees the ray of IR pixel
// (u + shift_u, v + shift_v); a measured Z (mm) is corrected as Z' = Z + (W0 + W1 Z + W2 Z^2) D(u, v).
#pragma once

#include <cmath>

#include "residuals/camera_models.h"

namespace rigcal {

// f(Z) = W0 + W1 Z + W2 Z^2, Z in millimetres.
template <typename T>
T DepthMagnitude(const T* W, const T& z_mm) {
  return W[0] + z_mm * (W[1] + z_mm * W[2]);
}

// Z' = Z + f(Z) D.
template <typename T>
T CorrectDepth(const T* W, const T& z_mm, const T& d) {
  return z_mm + DepthMagnitude(W, z_mm) * d;
}

// The measured Z whose correction gives back z_true_mm: solves Z + f(Z) D = z_true (the simulator's
// inverse of CorrectDepth). Newton from z_true; false if it does not converge to a positive root.
inline bool UncorrectDepth(const double* W, double z_true_mm, double d, double* z_measured_mm) {
  double z = z_true_mm;
  for (int it = 0; it < 50; ++it) {
    const double g = CorrectDepth(W, z, d) - z_true_mm;
    const double dg = 1.0 + (W[1] + 2.0 * W[2] * z) * d;
    if (!(std::abs(dg) > 1e-12)) return false;
    const double step = g / dg;
    z -= step;
    if (std::abs(step) < 1e-12 * std::max(1.0, std::abs(z))) {
      *z_measured_mm = z;
      return z > 0;
    }
  }
  return false;
}

// Ray (z = 1) in the ir frame seen by depth pixel (u, v): the IR model's ray of pixel
// (u + shift_u, v + shift_v). `ir_params` is in the layout of IrModel.
template <typename IrModel, typename T>
bool DepthPixelRay(const T* ir_params, const T* shift_uv, const T& u, const T& v, T* ray) {
  const T pixel[2] = {u + shift_uv[0], v + shift_uv[1]};
  return IrModel::Unproject(ir_params, pixel, ray);
}

}  // namespace rigcal
