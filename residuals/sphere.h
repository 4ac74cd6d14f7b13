// A sphere target (issue 28, docs/spheres.md): its outline as any camera model sees it, its image
// conic under an undistorted pinhole camera, the projected centre from the outline ellipse's centre,
// and least-squares sphere fits to 3D points. Templated where a Ceres functor needs the derivatives.
//
// Geometry (camera frame, centre c, radius r, L = |c|): the rays tangent to the sphere form a cone
// around c / L with half-angle asin(r / L): (d . c)^2 = |d|^2 (L^2 - r^2). A pinhole camera without
// distortion images it as the conic E = K^-T (c c^T - (L^2 - r^2) I) K^-1, positive inside. A
// fisheye lens does not image it as an ellipse, so outline points are kept as points for any model.
#pragma once

#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Dense>
#include <ceres/jet.h>

#include "residuals/camera.h"

namespace rigcal {

// Points of the outline a camera sees of a sphere with centre `c` (camera frame, mm): `n` tangent
// rays evenly around the cone, projected; rays the model cannot project are left out. Empty when the
// camera is inside the sphere or the sphere is behind it.
std::vector<Eigen::Vector2d> SphereOutline(const Camera& cam, const Eigen::Vector3d& c, double radius_mm, int n);

// The angle (radians) between the ray and the cone tangent to the sphere: angle(ray, c) - asin(r / |c|).
// Zero for a ray through the outline, negative inside. Any camera model: the ray is the outline
// pixel's, unprojected (residuals/camera_models.h Unproject).
template <typename T>
T OutlineAngle(const T* ray, const T* c, const T& radius) {
  using std::asin;
  using std::atan2;
  using std::sqrt;
  const T cross[3] = {ray[1] * c[2] - ray[2] * c[1], ray[2] * c[0] - ray[0] * c[2], ray[0] * c[1] - ray[1] * c[0]};
  const T sin_part = sqrt(cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2] + T(1e-300));
  const T cos_part = ray[0] * c[0] + ray[1] * c[1] + ray[2] * c[2];
  const T L = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
  return atan2(sin_part, cos_part) - asin(radius / L);
}

// Rays that meet a ball's surface more than 72.5 deg from its normal (sin > 0.954) graze it: there the
// depth changes without bound with the ball's lateral position (docs/spheres.md). Judged from the ray
// and the centre alone (sin(incidence) = |c| sin(angle(ray, c)) / r), never from a measurement.
constexpr double kMaxBallSinIncidence = 0.9539;
inline bool RayAwayFromRim(const Eigen::Vector3d& ray, const Eigen::Vector3d& c, double radius) {
  return c.norm() * ray.normalized().cross(c.normalized()).norm() / radius < kMaxBallSinIncidence;
}

// The depth (the z of t d for d = (x, y, 1)) where the ray d first meets the sphere (c, r), true;
// where it misses, the depth of the ray's closest approach to c, false (continuous at the rim).
template <typename T>
bool BallDepthAlongRay(const T* d, const T* c, const T& radius, T* depth) {
  using std::sqrt;
  const T a = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  const T b = d[0] * c[0] + d[1] * c[1] + d[2] * c[2];
  const T disc = b * b - a * (c[0] * c[0] + c[1] * c[1] + c[2] * c[2] - radius * radius);
  if (disc > T(0)) {
    *depth = d[2] * (b - sqrt(disc)) / a;
    return true;
  }
  *depth = d[2] * b / a;
  return false;
}

// The image conic of the sphere under an undistorted pinhole camera k = (fx, fy, cx, cy), in pixels:
// x^T E x = 0 on the outline (x = (u, v, 1)), positive inside. Row-major 3x3 into `E`.
template <typename T>
void SphereImageConic(const T* k, const T* c, const T& radius, T* E) {
  // Q = c c^T - (L^2 - r^2) I in normalised coordinates; E = Kinv^T Q Kinv with
  // Kinv = [[1/fx, 0, -cx/fx], [0, 1/fy, -cy/fy], [0, 0, 1]].
  const T s = c[0] * c[0] + c[1] * c[1] + c[2] * c[2] - radius * radius;
  T Q[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Q[3 * i + j] = c[i] * c[j] - (i == j ? s : T(0));
  const T Ki[9] = {T(1) / k[0], T(0), -k[2] / k[0], T(0), T(1) / k[1], -k[3] / k[1], T(0), T(0), T(1)};
  T QK[9];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) QK[3 * i + j] = Q[3 * i] * Ki[j] + Q[3 * i + 1] * Ki[3 + j] + Q[3 * i + 2] * Ki[6 + j];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) E[3 * i + j] = Ki[i] * QK[j] + Ki[3 + i] * QK[3 + j] + Ki[6 + i] * QK[6 + j];
}

// The projected sphere centre from the outline ellipse's centre (undistorted pinhole, principal point
// p, centre depth z_c): x_e - p = (x_c - p) / (1 - r^2 / z_c^2) (the tangent cone's section by the
// image plane is centred beyond the centre's projection; the second seed's DCCT, issue 28).
template <typename T>
void ProjectedCentre(const T* ellipse_centre, const T* principal_point, const T& z_c, const T& radius, T* x_c) {
  const T shrink = T(1) - radius * radius / (z_c * z_c);
  x_c[0] = principal_point[0] + (ellipse_centre[0] - principal_point[0]) * shrink;
  x_c[1] = principal_point[1] + (ellipse_centre[1] - principal_point[1]) * shrink;
}

struct SphereFit {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius_mm = 0.0;
  double rms_mm = 0.0;  // of |p - c| - r over the points
  int points = 0;
};

// Least squares sphere through the points: the algebraic fit (|p|^2 = 2 c.p + k, linear), then with
// `known_radius_mm` > 0 Gauss-Newton on the geometric distance |p - c| - r with r held. False for
// fewer than 4 points, points on a plane or a line, or a fit that does not converge.
bool FitSphere(const std::vector<Eigen::Vector3d>& points, double known_radius_mm, SphereFit* fit);

inline double ScalarPart(double x) { return x; }
template <typename S, int N>
double ScalarPart(const ceres::Jet<S, N>& x) {
  return x.a;
}

// The centre of the known-radius sphere through the points, as a function the solver can
// differentiate: the algebraic fit then `steps` Gauss-Newton steps, in the scalar T (e.g. a Jet whose
// derivatives come from the depth camera's intrinsics through `points`). False where a step is
// singular.
template <typename T>
bool SphereCentre(const std::vector<Eigen::Matrix<T, 3, 1>>& points, double radius_mm, int steps, Eigen::Matrix<T, 3, 1>* c) {
  using std::sqrt;
  if (points.size() < 4) return false;
  Eigen::Matrix<T, 4, 4> A = Eigen::Matrix<T, 4, 4>::Zero();
  Eigen::Matrix<T, 4, 1> b = Eigen::Matrix<T, 4, 1>::Zero();
  Eigen::Matrix<T, 3, 1> mean = Eigen::Matrix<T, 3, 1>::Zero();
  for (const auto& p : points) mean += p;
  mean /= T(static_cast<double>(points.size()));
  // Centred on the points' mean: the normal equations of the algebraic fit stay well conditioned at
  // metres from the camera.
  for (const auto& p0 : points) {
    const Eigen::Matrix<T, 3, 1> p = p0 - mean;
    const Eigen::Matrix<T, 4, 1> row(T(2) * p[0], T(2) * p[1], T(2) * p[2], T(1));
    A += row * row.transpose();
    b += row * p.squaredNorm();
  }
  // Points on a plane or a line leave A singular: its smallest pivot against its size says so.
  if (!(std::abs(ScalarPart(A.determinant())) > 1e-9 * std::pow(ScalarPart(A.trace()) / 4.0, 4))) return false;
  const Eigen::Matrix<T, 4, 1> x = A.inverse() * b;
  Eigen::Matrix<T, 3, 1> cc = x.template head<3>();
  for (int it = 0; it < steps; ++it) {
    Eigen::Matrix<T, 3, 3> JtJ = Eigen::Matrix<T, 3, 3>::Zero();
    Eigen::Matrix<T, 3, 1> Jtr = Eigen::Matrix<T, 3, 1>::Zero();
    for (const auto& p0 : points) {
      const Eigen::Matrix<T, 3, 1> d = p0 - mean - cc;
      const T n = sqrt(d.squaredNorm() + T(1e-300));
      const Eigen::Matrix<T, 3, 1> J = -d / n;
      JtJ += J * J.transpose();
      Jtr += J * (n - T(radius_mm));
    }
    if (!(std::abs(ScalarPart(JtJ.determinant())) > 1e-9 * std::pow(ScalarPart(JtJ.trace()) / 3.0, 3))) return false;
    cc -= JtJ.inverse() * Jtr;
  }
  *c = cc + mean;
  return true;
}

}  // namespace rigcal
