// Is the ball as large as the dataset says? (issue 28, docs/spheres.md, "The declared radius".) The
// radius is what gives a sphere calibration its scale: every solver here holds it at the declared
// value: declared 126 mm for a 120 mm ball (dcct-spheres seed 1), the refinement's colour fx came out
// 16.5 px (3.2%) off, with nothing in its residuals to show it. Depth in mm measures the radius
// independently: one fit of the depth points alone along their rays, every ball's centre, the radius,
// and the depth camera's focal lengths and radial lens free.
// Raw disparity cannot: its conversion's scale is itself set by the declared radius.
#pragma once

#include <string>
#include <vector>

#include "io/calibration.h"
#include "io/calibration_input.h"
#include "solver/sphere/dcct.h"

namespace rigcal {

struct RadiusCheck {
  bool measured = false;     // false for raw disparity or too few balls (`note` says why)
  int balls = 0;
  double declared_mm = 0.0;
  double radius_mm = 0.0;    // the radius the depth alone gives
  double se_mm = 0.0;        // its standard error (Ceres' covariance at the residuals' RMS)
  bool consistent = true;    // within max(3 standard errors, 0.5% of the radius) of the declared
  std::string note;          // one line for the log and the report
};

RadiusCheck CheckBallRadius(const CalibrationInput& in, const RigCalibration& calib, const std::vector<DcctFrame>& frames);

}  // namespace rigcal
