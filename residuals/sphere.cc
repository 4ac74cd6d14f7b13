#include "residuals/sphere.h"

#include <cmath>

namespace rigcal {

std::vector<Eigen::Vector2d> SphereOutline(const Camera& cam, const Eigen::Vector3d& c, double radius_mm, int n) {
  std::vector<Eigen::Vector2d> out;
  const double L = c.norm();
  if (!(L > radius_mm) || n <= 0) return out;
  const Eigen::Vector3d a = c / L;
  // Two unit vectors perpendicular to the axis.
  const Eigen::Vector3d helper = std::abs(a.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = a.cross(helper).normalized();
  const Eigen::Vector3d e2 = a.cross(e1);
  const double alpha = std::asin(radius_mm / L);
  for (int i = 0; i < n; ++i) {
    const double phi = 2.0 * M_PI * i / n;
    const Eigen::Vector3d d = std::cos(alpha) * a + std::sin(alpha) * (std::cos(phi) * e1 + std::sin(phi) * e2);
    Eigen::Vector2d px;
    if (cam.Project(d * L, &px)) out.push_back(px);
  }
  return out;
}

bool FitSphere(const std::vector<Eigen::Vector3d>& points, double known_radius_mm, SphereFit* fit) {
  if (points.size() < 4) return false;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  // Points on a plane or a line: the scatter's smallest axis is (nearly) zero against its largest.
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (const auto& p : points) S += (p - mean) * (p - mean).transpose();
  const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(S).eigenvalues();
  if (!(ev(0) > 1e-10 * ev(2))) return false;
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  Eigen::Vector4d b = Eigen::Vector4d::Zero();
  for (const auto& p0 : points) {
    const Eigen::Vector3d p = p0 - mean;
    const Eigen::Vector4d row(2 * p.x(), 2 * p.y(), 2 * p.z(), 1.0);
    A += row * row.transpose();
    b += row * p.squaredNorm();
  }
  const Eigen::Vector4d x = A.ldlt().solve(b);
  Eigen::Vector3d c = x.head<3>();
  double r = std::sqrt(std::max(0.0, x(3) + c.squaredNorm()));
  if (!c.allFinite() || !(r > 0)) return false;
  if (known_radius_mm > 0) {
    r = known_radius_mm;
    bool converged = false;
    for (int it = 0; it < 50 && !converged; ++it) {
      Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
      Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();
      for (const auto& p0 : points) {
        const Eigen::Vector3d d = p0 - mean - c;
        const double n = d.norm();
        if (!(n > 0)) continue;
        const Eigen::Vector3d J = -d / n;
        JtJ += J * J.transpose();
        Jtr += J * (n - r);
      }
      const Eigen::Vector3d step = JtJ.ldlt().solve(Jtr);
      if (!step.allFinite()) return false;
      c -= step;
      converged = step.norm() < 1e-9 * r;
    }
    if (!converged) return false;
  }
  double ss = 0;
  for (const auto& p : points) {
    const double e = (p - mean - c).norm() - r;
    ss += e * e;
  }
  fit->centre = c + mean;
  fit->radius_mm = r;
  fit->rms_mm = std::sqrt(ss / points.size());
  fit->points = static_cast<int>(points.size());
  return true;
}

}  // namespace rigcal
