// rigcal's own refinement on a sphere target (issue 28, docs/spheres.md): one Ceres problem over the
// cameras' intrinsics (any camera model), T_left_ir and every ball's centre, from the outline points
// themselves (the angle between each outline pixel's ray and the cone tangent to the ball:
// residuals/sphere.h OutlineAngle, no ellipse, so a fisheye lens is fine) and the ball's depth points
// (their depth against the ball's surface along their rays), with robust losses, each residual type's noise
// estimated, and the covariance of what was solved. Started from DCCT (solver/sphere/dcct.h).
//   BuildProblem      centres from the start, the residual blocks;
//   Solve             twice, the second with the noise the first one's residuals show;
//   Uncertainty       Ceres' covariance of the intrinsics and T_ir_left, in the file's blocks.
// Depth in mm is taken as exact, as DCCT takes it; raw Kinect disparity goes through the depth model
// (its conversion c0, c1 estimated with the rest, residuals in disparity units:
// residuals/sphere_depth_residual.h); both lenses' radial distortion is estimated. Not modelled yet:
// the depth pattern D and the depth shift (one ball per frame does not determine them), board frames
// in the same problem (the board joint ignores sphere frames).
#pragma once

#include <string>
#include <vector>

#include "io/calibration.h"
#include "io/calibration_input.h"
#include "solver/sphere/dcct.h"
#include "solver/sphere/radius_check.h"

namespace rigcal {

struct SphereRefineOptions {
  int max_iterations = 100;
  int depth_points = 1500;         // per ball, evenly taken from its inliers
  // Estimate the colour camera's radial distortion (a lens DCCT's pinhole lacks; a pinhole's p1, p2
  // stay at zero). On basketball (a Kinect colour lens, k1 0.19; seed 1), held at zero the depth
  // camera's fx came out 20.9 px off, freed 1.6 px.
  bool colour_distortion = true;
  // The same for the depth camera (its rays through the pinhole model, distortion included). On
  // basketball (the depth lens k1 -0.05, k2 0.12, k3 -0.08) held at zero, T_left_ir came out 2.69,
  // 0.85, 2.96 mm off on seeds 1-3, freed 0.50, 0.94, 1.77 mm.
  bool depth_distortion = true;
  bool covariance = true;
  int threads = 1;
};

struct SphereRefineResult {
  RigCalibration calib;  // with uncertainty (1 sigma) of the intrinsics and T_left_ir
  double outline_sigma_px = 0.0;  // estimated noise of the outline points (angle x focal length)
  double depth_sigma = 0.0;       // estimated noise of the depth points against the ball's surface (mm, or disparity units)
  int iterations = 0;
  RadiusCheck radius;  // the declared radius against the one the depth measures (depth in mm)
  std::string log;
};

// Throws rigcal::Error when the solve fails.
SphereRefineResult RefineOnSpheres(const CalibrationInput& in, const DcctResult& start, const SphereRefineOptions& options = {});

// DCCT's start, then the refinement: what `rigcal calibrate` (joint) and the study's joint do on a
// dataset of sphere frames alone.
SphereRefineResult CalibrateOnSpheres(const CalibrationInput& in, const SphereRefineOptions& options = {});

}  // namespace rigcal
