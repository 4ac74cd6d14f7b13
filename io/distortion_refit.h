// Distortion coefficients of rigcal's pinhole model (OpenCV's k1 k2 p1 p2 k3) refitted so that a
// camera reproduces another program's projection over its image, when that program's model differs:
// the least-squares fit over a grid of pixels, and the projection difference that remains.
#pragma once

#include <vector>

#include "residuals/camera.h"

namespace rigcal {

struct DistortionRefit {
  Camera camera;      // the given camera with the fitted coefficients
  double rms_px = 0;  // |projection of each grid pixel's ray - the pixel|, over the grid
  double max_px = 0;
};

// `camera`: a pinhole camera (its coefficients are replaced); `inverse`: Bouguet / OpenCV
// coefficients used the other way round, the ray of pixel p being distort(K^-1 p) (Herrera's toolbox's
// depth camera). Every 4th pixel in both directions; the fit is linear in the coefficients.
DistortionRefit RefitInverseDistortion(const Camera& camera, const std::vector<double>& inverse);

// The same camera's projection with k3 = 0 (a format whose model has k1 k2 p1 p2 only, Kalibr's
// radtan): k1 k2 p1 p2, and fx fy cx cy with them, refitted to the 5-coefficient camera's own rays
// over its image.
DistortionRefit RefitWithoutK3(const Camera& camera);

}  // namespace rigcal
