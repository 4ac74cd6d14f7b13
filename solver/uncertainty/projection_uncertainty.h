// How far off a projection may be, from the joint covariance (docs/joint.md, "Projection
// uncertainty"; after mrcal's projection uncertainty):
// - per camera, the 1-sigma of where a point at distance r along a pixel's ray (fixed in the rig's
//   frame, the left camera's) lands in that camera, worst direction, for r = 1 m, 3 m and infinity,
//   as a map over the image and at the centre and near the corners (5% inset): the left camera's
//   depends on its intrinsics only, right's and ir's also on their transform;
// - the 1-sigma, in rectified-left pixels, of a depth pixel's point registered into the rectified
//   left view (depth model, shift, IR intrinsics, T_left_ir) against where the left image shows the
//   same point (left intrinsics), at true depths 1, 2 and 3 m, the rectification held fixed.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "io/calibration.h"
#include "io/rectification.h"
#include "solver/joint/joint_blocks.h"
#include "solver/uncertainty/marginal_covariance.h"

namespace rigcal {

// Names of the joint covariance's parameters (docs/conventions.md, "Uncertainty"): "<camera>.<param>",
// "T_right_left.tx" ... ".rz" and "T_ir_left..." (the solved directions: translation mm, left-
// perturbation rotation vector deg), "depth.shift_u" / "depth.shift_v", "depth_model.<solve param>",
// and "D.<node index>" for nodes of D (the solve's units).
std::vector<std::string> TransformParameterNames(const std::string& solved);  // "T_ir_left" -> 6 names

struct CameraProjectionUncertainty {
  std::string camera;
  std::vector<double> distances_mm;                  // 1000, 3000, +inf
  // Per distance, sigma in px (NaN where no ray), sampled every map_step_px: maps[k](j, i) is the
  // pixel (i, j) * map_step_px.
  std::vector<cv::Mat1f> maps;
  int map_step_px = 0;
  std::map<std::string, std::vector<double>> at;     // "centre", "top-left", ... -> sigma per distance
  bool ok = false;
  std::string problem;                               // when !ok (e.g. an undetermined parameter)
};

struct RegisteredDepthUncertainty {
  std::vector<double> z_mm;                          // 1000, 2000, 3000
  std::map<std::string, std::vector<double>> at;     // depth pixel label -> sigma (rectified px) per depth
  bool ok = false;
  std::string problem;
};

// The depth pixels the registered-depth sigma is computed at (centre, corners inset by 5%), and the D
// nodes their D uses (their names must be in the covariance as "D.<index>").
std::vector<std::pair<std::string, cv::Point>> RegisteredDepthPixels(int width, int height);
std::vector<int> RegisteredDepthNodes(const JointBlocks& blocks);

// map_step_px 0: about 80 samples across the image (16 px at 1280 px; the sigma varies over hundreds of
// pixels).
CameraProjectionUncertainty ProjectionUncertainty(const RigCalibration& calib, const std::string& camera,
                                                  const MarginalCovariance& covariance, int map_step_px = 0);
RegisteredDepthUncertainty RegisteredDepthSigma(const RigCalibration& calib, const JointBlocks& blocks,
                                                const Rectification& rect, const MarginalCovariance& covariance);

}  // namespace rigcal
