// rigcal's own refinement on a sphere target (issue 28, docs/spheres.md): one Ceres problem over the
// cameras' intrinsics (any camera model), T_left_ir and every ball's centre, from the outline points
// themselves (the angle between each outline pixel's ray and the cone tangent to the ball:
// residuals/sphere.h OutlineAngle, no ellipse, so a fisheye lens is fine) and the ball's depth points
// (their depth against the ball's surface along their rays), with robust losses, each residual type's noise
// estimated, and the covariance of what was solved. Started from DCCT (solver/sphere/dcct.h).
//   BuildProblem      centres from the start, the residual blocks;
//   Solve             twice, the second with the noise the first one's residuals show;
//   Uncertainty       Ceres' covariance of the intrinsics and T_ir_left, in the file's blocks.
// Not modelled yet: the depth model and the depth shift (the depth is taken as exact, as DCCT does),
// board frames in the same problem (the board joint ignores sphere frames).
#pragma once

#include <string>
#include <vector>

#include "io/calibration.h"
#include "io/calibration_input.h"
#include "solver/sphere/dcct.h"

namespace rigcal {

struct SphereRefineOptions {
  int max_iterations = 100;
  int depth_points = 1500;         // per ball, evenly taken from its inliers
  bool colour_distortion = false;  // estimate the colour camera's distortion (a lens DCCT's pinhole lacks)
  bool covariance = true;
  int threads = 1;
};

struct SphereRefineResult {
  RigCalibration calib;  // with uncertainty (1 sigma) of the intrinsics and T_left_ir
  double outline_sigma_px = 0.0;  // estimated noise of the outline points (angle x focal length)
  double depth_sigma_mm = 0.0;    // estimated noise of the depth points against the ball's surface
  int iterations = 0;
  std::string log;
};

// Throws rigcal::Error when the solve fails.
SphereRefineResult RefineOnSpheres(const CalibrationInput& in, const DcctResult& start, const SphereRefineOptions& options = {});

// DCCT's start, then the refinement: what `rigcal calibrate` (joint) and the study's joint do on a
// dataset of sphere frames alone.
SphereRefineResult CalibrateOnSpheres(const CalibrationInput& in, const SphereRefineOptions& options = {});

}  // namespace rigcal
