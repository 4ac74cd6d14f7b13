// Small geometric estimates shared by the staged procedure, the joint problem's start and the
// reports: least-squares planes.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace rigcal {

struct Plane {
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();  // unit normal, oriented away from the origin (d >= 0)
  double d = 0.0;                                // n . p = d (mm)
  double rms_mm = 0.0;                           // orthogonal residual RMS of the fitted points
  int points = 0;

  // Depth (z) at which the ray (z = 1) meets the plane; NaN when parallel.
  double DepthAlongRay(const Eigen::Vector3d& ray) const;
};

// Total least squares plane through the points (centroid and smallest principal axis). With
// `outlier_sigmas` > 0, points beyond that many RMS are dropped and the plane refitted (twice).
// Returns false for fewer than 3 points or collinear points.
bool FitPlane(const std::vector<Eigen::Vector3d>& points, Plane* plane, double outlier_sigmas = 0.0);

}  // namespace rigcal
