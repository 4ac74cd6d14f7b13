#include "residuals/geometry.h"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

namespace rigcal {

double Plane::DepthAlongRay(const Eigen::Vector3d& ray) const {
  const double c = n.dot(ray);
  return std::abs(c) < 1e-12 ? NAN : d / c * ray.z();
}

namespace {

bool FitOnce(const std::vector<Eigen::Vector3d>& pts, const std::vector<char>& use, Plane* plane) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  int n = 0;
  for (size_t i = 0; i < pts.size(); ++i)
    if (use[i]) c += pts[i], ++n;
  if (n < 3) return false;
  c /= n;
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < pts.size(); ++i)
    if (use[i]) S += (pts[i] - c) * (pts[i] - c).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
  const Eigen::Vector3d ev = es.eigenvalues();
  if (!(ev(1) > 1e-9 * std::max(1.0, ev(2)))) return false;  // collinear or a single point
  Eigen::Vector3d normal = es.eigenvectors().col(0);
  double d = normal.dot(c);
  if (d < 0) normal = -normal, d = -d;
  plane->n = normal;
  plane->d = d;
  plane->points = n;
  plane->rms_mm = std::sqrt(std::max(0.0, ev(0)) / n);
  return true;
}

}  // namespace

bool FitPlane(const std::vector<Eigen::Vector3d>& points, Plane* plane, double outlier_sigmas) {
  std::vector<char> use(points.size(), 1);
  if (!FitOnce(points, use, plane)) return false;
  if (outlier_sigmas <= 0) return true;
  for (int round = 0; round < 2; ++round) {
    const double limit = outlier_sigmas * plane->rms_mm;
    for (size_t i = 0; i < points.size(); ++i) use[i] = std::abs(plane->n.dot(points[i]) - plane->d) <= limit;
    if (!FitOnce(points, use, plane)) return false;
  }
  return true;
}

bool FitPlaneAlongRays(const std::vector<Eigen::Vector3d>& points, Plane* plane) {
  const int n = static_cast<int>(points.size());
  if (n < 3) return false;
  Eigen::MatrixXd A(n, 3);
  Eigen::VectorXd w(n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& p = points[i];
    if (!(p.z() > 0)) return false;
    A.row(i) << p.x() / p.z(), p.y() / p.z(), 1.0;
    w(i) = 1.0 / p.z();
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  if (qr.rank() < 3) return false;
  const Eigen::Vector3d m = qr.solve(w);
  const double norm = m.norm();
  if (!(norm > 0) || !std::isfinite(norm)) return false;
  plane->n = m / norm;
  plane->d = 1.0 / norm;
  plane->points = n;
  double sq = 0;
  for (const auto& p : points) sq += std::pow(plane->n.dot(p) - plane->d, 2);
  plane->rms_mm = std::sqrt(sq / n);
  return true;
}

}  // namespace rigcal
