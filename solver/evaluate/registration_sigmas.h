// What moves the depth sensor's registration into the left view, and by how much the calibration
// says it may be off: the calibration moved along its sigma directions, so that a check can carry the
// calibration's own uncertainty into what it predicts by recomputing along each (the scene check in
// `rigcal fuse`, docs/apply.md; the board depth of `rigcal check`, docs/check.md).
#pragma once

#include <string>
#include <vector>

#include "io/calibration.h"

namespace rigcal {

// The calibration moved along each direction of the 1-sigma ellipsoid of what moves the sensor's
// registration: T_left_ir (T_ir_left's tx ty tz mm, rx ry rz deg of the left perturbation), the depth
// shift, the IR camera's intrinsics and the depth model's solve parameters (docs/conventions.md
// "Uncertainty"; D_solve kept, so D_file's scale moves with them), the eigenvectors of their
// covariance, so that the change of any quantity summed in squares over them is its variance from
// them. From `covariance` where it has a parameter, else from the uncertainty blocks' sigmas
// (uncorrelated); a parameter held on request (sigma 0) is known; one without a sigma (NaN) is not
// carried and `note` names it. Empty when the calibration has no such sigmas.
std::vector<RigCalibration> RegistrationSigmaDirections(const RigCalibration& calib, std::string* note = nullptr);

}  // namespace rigcal
