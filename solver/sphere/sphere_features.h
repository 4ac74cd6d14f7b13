// What a sphere frame gives the solvers (issue 28, docs/spheres.md): the ellipse through the ball's
// outline in a pinhole image (OpenCV's direct least-squares fit), and the ball in a depth map
// (segmented at depth edges, then a RANSAC fit of a sphere of the known radius).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "residuals/camera.h"
#include "residuals/depth_model.h"
#include "residuals/sphere.h"

namespace rigcal {

struct OutlineEllipse {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  Eigen::Matrix3d conic = Eigen::Matrix3d::Zero();  // pixels, x^T E x = 0 on it, positive inside, |E|_F = 1
  double rms_px = 0.0;  // outline points' distance from the ellipse (first order)
  double radius_px = 0.0;  // sqrt of the semi-axes' product
};

// Empty when the fit worked, else why not (fewer than 5 points, a degenerate or non-finite ellipse).
std::string FitOutlineEllipse(const std::vector<Eigen::Vector2d>& points, OutlineEllipse* e);

struct BallInDepth {
  std::string problem;                 // empty when found
  std::vector<Eigen::Vector3d> pixels;  // inliers as (u, v, Z mm)
  SphereFit fit;                       // in the depth camera's frame (the camera given)
};

// How the ball is looked for: its radius, how far a 4-point sphere's radius may be from it, and
// whether the final fits hold it. The disparity start (solver/sphere/disparity_start.h) frees the
// radius: under a wrong disparity-to-depth conversion a ball comes out scaled, and its fitted radius
// measures the scale.
struct BallSearch {
  double radius_mm = 0.0;
  double radius_tolerance = 0.25;  // 4-point spheres within this share of radius_mm
  bool hold_radius = true;         // false: the final fits estimate the radius
  double max_area_factor = 3.0;    // regions up to this many times a ball's expected pixel count
};

// A sphere through points with outliers: RANSAC over 4-point spheres whose radius is within
// s.radius_tolerance of the known one (inliers within max(5 mm, 1% of z) of the surface), then two
// fits on the inliers (radius held unless s.hold_radius is false). False when fewer than 10 inliers remain.
bool FitSphereRansac(const std::vector<Eigen::Vector3d>& points, const BallSearch& s, uint64_t seed, SphereFit* fit,
                     std::vector<int>* inliers);
inline bool FitSphereRansac(const std::vector<Eigen::Vector3d>& points, double radius_mm, uint64_t seed, SphereFit* fit,
                            std::vector<int>* inliers) {
  BallSearch s;
  s.radius_mm = radius_mm;
  return FitSphereRansac(points, s, seed, fit, inliers);
}

// The ball in a depth map of Z in mm (0: no measurement): the valid pixels split at depth edges
// (neighbours more than 30 mm or 3% apart), each region of a plausible size back-projected through
// `depth_camera` and fitted by FitSphereRansac. The region with the most inliers wins.
BallInDepth FindBallInDepthMm(const cv::Mat1d& z_mm, const Camera& depth_camera, const BallSearch& s, uint64_t seed = 1);

// The raw map's depth in mm: the measurement itself for depth in mm; Kinect disparity through
// `to_mm` (a disparity map without one is refused, naming why). Empty when refused (*why says it).
cv::Mat1d DepthMapMm(const cv::Mat1w& raw, const DepthMeasurement& m, const DepthCorrector* to_mm, std::string* why);

// The ball of radius `radius_mm` in a raw depth map: DepthMapMm, then FindBallInDepthMm.
BallInDepth FindBallInDepth(const cv::Mat1w& raw, const DepthMeasurement& m, const Camera& depth_camera, double radius_mm,
                            uint64_t seed = 1, const DepthCorrector* to_mm = nullptr);

}  // namespace rigcal
