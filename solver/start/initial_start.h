// A start for the joint refinement from a calibration made elsewhere (rigcal calibrate --initial
// CALIB, e.g. one brought in by rigcal import, or an earlier rigcal calibration of the same rig):
// its cameras, transforms and depth model as they are, the board poses by PnP through its left
// camera. What it lacks for this dataset comes from the fast start (solver/start/fast_start.h) and the log
// says so: a camera of the dataset it has not (ROS camera_info carries no ir transform), and a depth
// model (then estimated on the refined cameras, as from the fast start).
#pragma once

#include "io/calibration.h"
#include "io/calibration_input.h"
#include "solver/staged/staged.h"

namespace rigcal {

// Throws rigcal::Error (naming `source`, the calibration's file) when the calibration cannot describe
// this dataset: a camera of another image size or model family than the dataset states, depth of
// another encoding, or no left camera.
StagedResult StartFromCalibration(const CalibrationInput& in, const RigCalibration& initial, const std::string& source,
                                  int threads = 0);

}  // namespace rigcal
