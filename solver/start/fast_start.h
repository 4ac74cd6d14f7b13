// A start for the joint refinement without OpenCV's calibration routines (rigcal calibrate --start
// fast, the default): per camera a closed-form guess (pinhole: cv::initCameraMatrix2D from the views'
// homographies; fisheye: f = max(width, height) / pi at the image centre, the start of OpenCV's own
// fisheye calibration), the views' board poses by PnP through it, then the camera alone refined by
// Ceres with a robust loss (views whose RMS is an outlier dropped); the other cameras' transforms from
// the views they share with left (rotations averaged as quaternions, translations by their mean). The
// depth model is left for the joint to estimate on its refined cameras (StagedDepth::provisional).
// Where a camera's refinement does not converge to a plausible fit, the caller falls back to the
// staged procedure.
#pragma once

#include <string>
#include <vector>

#include "io/calibration_input.h"
#include "solver/staged/staged.h"

namespace rigcal {

// Throws rigcal::Error when a camera has too few usable views or its fit stays implausible (RMS above
// `max_rms_px`); the message says which camera and why.
StagedResult FastStart(const CalibrationInput& in, int threads = 0, double max_rms_px = 3.0);

}  // namespace rigcal
