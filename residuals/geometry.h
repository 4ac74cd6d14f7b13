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

// The plane through depth points X = Z (x, y, 1) seen from the origin, fitted where their error lies:
// along the rays, as 1 / Z = a x + b y + c by ordinary least squares (n = (a, b, c) / |(a, b, c)|,
// d = 1 / |(a, b, c)|). A total least squares fit treats depth noise as if it were isotropic and
// tilts a small, tilted, far plane towards the rays: on kinect-v1-handheld seed 23 without its depth
// pattern and moved frames (a print of 8x5 squares of 30 mm) a board at 1.9 m came out 4.8 deg and
// 139 mm off at the true calibration, along the rays 0.26 deg and 1.2 mm (docs/joint.md, "Frames
// left out").
// Returns false for fewer than 3 points, points behind the origin, or rays on one line.
bool FitPlaneAlongRays(const std::vector<Eigen::Vector3d>& points, Plane* plane);

}  // namespace rigcal
