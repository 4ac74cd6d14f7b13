// The ray of every depth pixel as an image: depth pixel (u, v) sees IR pixel (u + shift_u,
// v + shift_v) through the IR camera's own model (residuals/depth_model.h). Used by the simulator,
// the staged depth steps, the joint problem's start and registration.
#pragma once

#include <opencv2/core.hpp>

#include "residuals/camera.h"

namespace rigcal {

// Rays with z = 1 (x, y, 1) per depth pixel of `size`; NaN where the IR model has no ray.
cv::Mat3d DepthRayMap(const Camera& ir, cv::Size size, double shift_u_px, double shift_v_px, int threads = 0);

// Rays with z = 1 of every pixel centre of any camera (its own size); NaN where the model has none.
cv::Mat3d CameraRayMap(const Camera& cam, int threads = 0);

}  // namespace rigcal
