#include "io/distortion_refit.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "io/error.h"

namespace rigcal {

namespace {

constexpr int kStep = 4;  // every 4th pixel in both directions

// Coefficients (k1 k2 p1 p2 k3, the first `n`, the rest 0) with which `camera`'s K projects each ray
// onto its pixel: distort(ray; d) = K^-1 pixel is linear in d (in px); and what remains.
DistortionRefit FitOverTheImage(const Camera& camera, const std::vector<Eigen::Vector2d>& pixels, const std::vector<Eigen::Vector2d>& rays,
                                int n) {
  if (pixels.size() < 10) throw Error("distortion refit: the other model gives no ray for most of the image");
  const double fx = camera.fx(), fy = camera.fy(), cx = camera.cx(), cy = camera.cy();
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
  const Eigen::VectorXd head = A.leftCols(n).colPivHouseholderQr().solve(b);
  std::vector<double> d(5, 0.0);
  for (int i = 0; i < n; ++i) d[i] = head(i);
  DistortionRefit out;
  out.camera = Camera::Make(CameraModelType::kPinhole, camera.width, camera.height, fx, fy, cx, cy, d);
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

}  // namespace

DistortionRefit RefitInverseDistortion(const Camera& camera, const std::vector<double>& inverse) {
  if (camera.model != CameraModelType::kPinhole || inverse.size() != 5) throw Error("distortion refit: a pinhole camera and 5 coefficients are needed");
  const double fx = camera.fx(), fy = camera.fy(), cx = camera.cx(), cy = camera.cy();
  // distort() of the other program through rigcal's own projection: a pinhole with f = 1, c = 0.
  const Camera other = Camera::Make(CameraModelType::kPinhole, camera.width, camera.height, 1.0, 1.0, 0.0, 0.0, inverse);
  std::vector<Eigen::Vector2d> pixels, rays;
  for (int v = 0; v < camera.height; v += kStep)
    for (int u = 0; u < camera.width; u += kStep) {
      const Eigen::Vector2d xn((u - cx) / fx, (v - cy) / fy);
      Eigen::Vector2d ray;
      if (!other.Project(Eigen::Vector3d(xn.x(), xn.y(), 1.0), &ray)) continue;
      pixels.emplace_back(u, v), rays.push_back(ray);
    }
  return FitOverTheImage(camera, pixels, rays, 5);
}

DistortionRefit RefitWithoutK3(const Camera& camera) {
  if (camera.model != CameraModelType::kPinhole || camera.Distortion().size() != 5) throw Error("distortion refit: a pinhole camera is needed");
  std::vector<Eigen::Vector2d> pixels, rays;
  for (int v = 0; v < camera.height; v += kStep)
    for (int u = 0; u < camera.width; u += kStep) {
      Eigen::Vector3d ray;
      if (!camera.Unproject(Eigen::Vector2d(u, v), &ray) || !(ray.z() > 0)) continue;
      pixels.emplace_back(u, v), rays.emplace_back(ray.x() / ray.z(), ray.y() / ray.z());
    }
  // fx fy cx cy are Kalibr's to carry too: alternately the coefficients for the current K and K for
  // the current coefficients (u = fx x_d + cx is linear in fx, cx), so that the projection, not the
  // focal length, is what is kept (the default rig's IR: 0.023 px RMS with K fixed, 0.016 after, max 0.20 px).
  DistortionRefit best = FitOverTheImage(camera, pixels, rays, 4);
  for (int round = 0; round < 20; ++round) {
    const std::vector<double> d = best.camera.Distortion();
    const Camera unit = Camera::Make(CameraModelType::kPinhole, camera.width, camera.height, 1.0, 1.0, 0.0, 0.0, d);
    Eigen::Matrix2d Au = Eigen::Matrix2d::Zero(), Av = Eigen::Matrix2d::Zero();
    Eigen::Vector2d bu = Eigen::Vector2d::Zero(), bv = Eigen::Vector2d::Zero();
    for (size_t i = 0; i < rays.size(); ++i) {
      Eigen::Vector2d xd;
      if (!unit.Project(Eigen::Vector3d(rays[i].x(), rays[i].y(), 1.0), &xd)) continue;
      const Eigen::Vector2d a(xd.x(), 1.0), c(xd.y(), 1.0);
      Au += a * a.transpose(), bu += a * pixels[i].x();
      Av += c * c.transpose(), bv += c * pixels[i].y();
    }
    const Eigen::Vector2d ku = Au.ldlt().solve(bu), kv = Av.ldlt().solve(bv);
    const Camera k = Camera::Make(CameraModelType::kPinhole, camera.width, camera.height, ku(0), kv(0), ku(1), kv(1), d);
    const DistortionRefit next = FitOverTheImage(k, pixels, rays, 4);
    if (!(next.rms_px < best.rms_px)) break;
    const bool settled = best.rms_px - next.rms_px < 1e-6;
    best = next;
    if (settled) break;
  }
  return best;
}

}  // namespace rigcal
