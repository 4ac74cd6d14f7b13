#include "io/depth_rays.h"

#include <cmath>

#include "io/parallel.h"
#include "residuals/depth_model.h"

namespace rigcal {

cv::Mat3d DepthRayMap(const Camera& ir, cv::Size size, double shift_u_px, double shift_v_px, int threads) {
  cv::Mat3d rays(size);
  const double shift[2] = {shift_u_px, shift_v_px};
  ParallelFor(size.height, [&](int v) {
    for (int u = 0; u < size.width; ++u) {
      double r[3];
      const double uu = u, vv = v;
      const bool ok = DispatchModel(ir.model, [&](auto m) { return DepthPixelRay<decltype(m)>(ir.params.data(), shift, uu, vv, r); });
      if (ok) rays(v, u) = cv::Vec3d(r[0], r[1], r[2]);
      else rays(v, u) = cv::Vec3d(NAN, NAN, NAN);
    }
  }, threads);
  return rays;
}

cv::Mat3d CameraRayMap(const Camera& cam, int threads) {
  cv::Mat3d rays(cam.height, cam.width);
  ParallelFor(cam.height, [&](int v) {
    for (int u = 0; u < cam.width; ++u) {
      Eigen::Vector3d r;
      if (cam.Unproject(Eigen::Vector2d(u, v), &r) && r.z() > 0) rays(v, u) = cv::Vec3d(r.x() / r.z(), r.y() / r.z(), 1.0);
      else rays(v, u) = cv::Vec3d(NAN, NAN, NAN);
    }
  }, threads);
  return rays;
}

}  // namespace rigcal
