// The noise of each residual type, estimated from the residuals (docs/joint.md, "Noise"): a guessed
// sigma makes the covariance wrong by the same factor, so after a first solve each type's normalised
// residuals give it a scale, 1.4826 x median |r| (robust to outliers), and the problem is solved again.
#pragma once

#include <string>
#include <vector>

#include "solver/joint/joint_problem.h"

namespace rigcal {

// Rescales every residual type with at least 20 values; returns one line per type ("noise of left
// corners: 0.036 px (estimated)").
std::vector<std::string> EstimateNoise(JointProblem* problem, double corner_sigma_px);

}  // namespace rigcal
