#include "io/distortion_refit.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "io/error.h"

namespace rigcal {

DistortionRefit RefitInverseDistortion(const Camera& camera, const std::vector<double>& inverse) {
  if (camera.model != CameraModelType::kPinhole || inverse.size() != 5) throw Error("distortion refit: a pinhole camera and 5 coefficients are needed");
  const double fx = camera.fx(), fy = camera.fy(), cx = camera.cx(), cy = camera.cy();
  // distort() of the other program through rigcal's own projection: a pinhole with f = 1, c = 0.
  const Camera other = Camera::Make(CameraModelType::kPinhole, camera.width, camera.height, 1.0, 1.0, 0.0, 0.0, inverse);
  std::vector<Eigen::Vector2d> pixels, rays;
  constexpr int kStep = 4;
  for (int v = 0; v < camera.height; v += kStep)
    for (int u = 0; u < camera.width; u += kStep) {
      const Eigen::Vector2d xn((u - cx) / fx, (v - cy) / fy);
      Eigen::Vector2d ray;
      if (!other.Project(Eigen::Vector3d(xn.x(), xn.y(), 1.0), &ray)) continue;
      pixels.emplace_back(u, v), rays.push_back(ray);
    }
  if (pixels.size() < 10) throw Error("distortion refit: the other model gives no ray for most of the image");
  // Project(ray) = pixel  <=>  distort(ray; d) = K^-1 pixel, linear in d = (k1 k2 p1 p2 k3), in px.
  Eigen::MatrixXd A(2 * rays.size(), 5);
  Eigen::VectorXd b(2 * rays.size());
  for (size_t i = 0; i < rays.size(); ++i) {
    const double x = rays[i].x(), y = rays[i].y(), r2 = x * x + y * y;
    const double xn = (pixels[i].x() - cx) / fx, yn = (pixels[i].y() - cy) / fy;
    A.row(2 * i) << fx * x * r2, fx * x * r2 * r2, fx * 2 * x * y, fx * (r2 + 2 * x * x), fx * x * r2 * r2 * r2;
    A.row(2 * i + 1) << fy * y * r2, fy * y * r2 * r2, fy * (r2 + 2 * y * y), fy * 2 * x * y, fy * y * r2 * r2 * r2;
    b(2 * i) = fx * (xn - x);
    b(2 * i + 1) = fy * (yn - y);
  }
  const Eigen::VectorXd d = A.colPivHouseholderQr().solve(b);
  DistortionRefit out;
  out.camera = Camera::Make(CameraModelType::kPinhole, camera.width, camera.height, fx, fy, cx, cy, {d(0), d(1), d(2), d(3), d(4)});
  double sq = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    Eigen::Vector2d p;
    const double e = out.camera.Project(Eigen::Vector3d(rays[i].x(), rays[i].y(), 1.0), &p) ? (p - pixels[i]).norm() : INFINITY;
    sq += e * e;
    out.max_px = std::max(out.max_px, e);
  }
  out.rms_px = std::sqrt(sq / rays.size());
  return out;
}

}  // namespace rigcal
