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

// A sphere of the known radius through points with outliers: RANSAC over 4-point spheres whose radius
// is within 25% of the known one (inliers within max(5 mm, 1% of z) of the surface), then two fits
// with the radius held on the inliers. False when fewer than 10 inliers remain.
bool FitSphereRansac(const std::vector<Eigen::Vector3d>& points, double radius_mm, uint64_t seed, SphereFit* fit,
                     std::vector<int>* inliers);

// The ball of radius `radius_mm` in a depth map (depth in mm; a Kinect disparity map is refused):
// the valid pixels split at depth edges (neighbours more than 30 mm or 3% apart), each region of a
// plausible size back-projected through `depth_camera` and fitted by RANSAC (4-point spheres whose
// radius is within 25% of the known one; inliers within max(5 mm, 1% of Z)), then refitted with the
// radius held. The region with the most inliers wins.
BallInDepth FindBallInDepth(const cv::Mat1w& raw, const DepthMeasurement& m, const Camera& depth_camera, double radius_mm,
                            uint64_t seed = 1);

}  // namespace rigcal
