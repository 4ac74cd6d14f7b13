// The joint's parameters as covariance requests (docs/conventions.md, "Uncertainty"): their names,
// their coordinates in the blocks' tangent spaces (held coordinates have none), and the low-order
// modes of D as functionals of its nodes. Shared by RunJoint's uncertainty, what the data determine
// and the camera guard.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "solver/joint/joint_problem.h"
#include "solver/joint/model_check.h"
#include "solver/uncertainty/marginal_covariance.h"

namespace rigcal {

// The tangent index of an ambient coordinate of a block, -1 when it is held.
int TangentIndex(JointProblem& p, const double* block, int ambient);

// Requests for every parameter the calibration reports, in natural units: intrinsics as they are
// ("<camera>.fx" ...), transforms as translation (mm) and left-perturbation rotation vector (deg) in
// the solved directions ("T_right_left.tx" ... ".rz", "T_ir_left..."), the shift (px), the depth
// model's solve parameters, and the D nodes the registered-depth sigma needs.
std::vector<MarginalRequest> CalibrationRequests(JointProblem& p);

// Block names for null directions, the threads to use; with `check`, each data block's information
// divided by its residual kind's dispersion squared (ModelCheck::dispersion: residuals whose structure
// the noise does not explain count as fewer independent ones).
MarginalOptions CovarianceOptions(const JointProblem& p, int threads, const ModelCheck* check = nullptr);

// d(u, v) / d(k1, k2, p1, p2, k3) of a pinhole camera (intrinsics k: fx fy cx cy, then those five) at
// points 5% inside the four corners of a width x height image: 8 rows (u then v per corner).
Eigen::Matrix<double, 8, 5> PinholeDistortionAtCorners(const std::vector<double>& k, int width, int height);

// The low-order modes of D (mean, x, y, x y) as functionals of the data nodes.
std::vector<MarginalRequest> DModeRequests(JointProblem& p);

}  // namespace rigcal
