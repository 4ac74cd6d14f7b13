// DCCT (Staranowicz, Morbidi & Mariottini, BMVC 2012; the second seed's third method, issue 28,
// docs/spheres.md): a colour camera and a depth camera calibrated from a ball seen in both, as the
// method describes it. Three steps:
//   ExtractFrames   the outline ellipse in the colour image, the ball's points in the depth map;
//   ClosedForm      a DLT from the projected ball centres (colour) and the centres fitted to the
//                   depth points (depth camera frame): the colour intrinsics and T_left_ir;
//   Refine          Ceres over the colour and depth intrinsics and T_left_ir: the fitted ellipse
//                   against the ball's projected quadric (Frobenius norm of the difference of the
//                   conics, each in coordinates centred on the fitted ellipse and scaled by its size,
//                   then of norm 1: in one frame for all balls the ellipses' sizes hardly showed)
//                   and the centre's reprojection, both weighted inversely with distance; the
//                   depth centres are refitted from their points through the depth intrinsics.
// Both cameras are undistorted pinholes, depth in mm is taken as measured (raw Kinect disparity
// through the conversion started from the balls: solver/sphere/disparity_start.h) and the depth shift
// is zero, as in DCCT: what it does not model it does not estimate.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "io/calibration.h"
#include "io/calibration_input.h"

namespace rigcal {

struct DcctOptions {
  std::string colour = "left";  // the colour camera (outlines) ...
  std::string depth = "ir";     // ... and the depth camera (its depth maps)
  int max_iterations = 100;
  int depth_points = 300;          // depth points per ball in the refinement's centre fits (evenly taken)
  bool weight_by_distance = true;  // DCCT's weights, falling with the ball's distance
  int threads = 1;
};

struct DcctFrame {
  std::string stem;
  Eigen::Vector2d ellipse_centre;           // colour pixels
  Eigen::Matrix3d conic;                    // fitted ellipse, pixels, |E|_F = 1, positive inside
  double outline_rms_px = 0.0;
  double ellipse_radius_px = 0.0;           // sqrt of the semi-axes' product
  std::vector<Eigen::Vector3d> depth_pixels;  // (u, v, Z mm) of the ball, at most DcctOptions::depth_points
  std::vector<Eigen::Vector3d> ball_pixels;   // every inlier (what rigcal's own refinement uses)
  Eigen::Vector3d centre_depth;             // the ball's centre in the depth frame (start intrinsics)
};

struct DcctResult {
  RigCalibration calib;              // colour and depth camera, T_left_ir, the depth sensor as given
  RigCalibration closed_form;        // after the DLT (depth camera at its start)
  std::vector<DcctFrame> frames;     // the frames used
  std::vector<std::string> problems; // frames left out, each naming the stem and why
  int iterations = 0;
  double centre_rms_px = 0.0;        // centre reprojection after the refinement
  double conic_rms = 0.0;            // normalised conic difference after the refinement
  std::string log;                   // what each step did
};

// Throws rigcal::Error when the input cannot be calibrated so (no sphere target, fewer than 6 usable
// frames, a rig without the two cameras; raw disparity whose conversion cannot be started from the balls).
DcctResult RunDcct(const CalibrationInput& in, const DcctOptions& options = {});

}  // namespace rigcal
