// Held is not known (docs/joint.md, "Held is not known"). What the joint held because the data could
// not determine it (the depth shift, f(Z)'s shape, D's modes, D flat without walls, a depth-only
// camera's distortion) is, for the covariance only, given back the spread that sensors of the kind
// show (JointOptions::consider_*), as a consider covariance does: the estimate held them, so the
// covariance keeps them held (a prior as tight as the hold: its information) and counts the hold's
// residuals as having the variance of that spread (the sandwich's score variance G, not H). For the
// free parameters x that is H_xx^-1 + H_xx^-1 H_xh Sigma_h H_hx H_xx^-1: the doubt of what was held,
// through the estimate's sensitivity to it, reaches the sigmas of everything it trades with, where
// holding it exactly had made the IR camera of a rig without walls 12 sigmas wrong (issue 31).
// Until 2026-12-18 the held coordinates were freed under a prior of their spread instead, the
// covariance of an estimate that would have been made under that prior: on default-no-walls the
// shift's sigmas were 0.12-0.32 px for errors up to 15.2 px (docs/studies.md). The estimate is unchanged.
#pragma once

#include <functional>
#include <string>
#include <unordered_map>
#include <vector>

#include <ceres/ceres.h>

#include "solver/joint/joint_options.h"
#include "solver/joint/joint_problem.h"

namespace rigcal {

class ConsiderHeld {
 public:
  // Frees the held coordinates that have a spread (p's holds change until destruction). For a
  // depth-only sensor the shift is no physical unknown but the depth camera's principal point
  // (docs/joint.md, "Depth-only sensors"): `shift_is_gauge` leaves it held exactly.
  // `d_structure` (>= 1): how many times the structure of the paper's D the board depth shows (the
  // caller's measure: its model-check pools' scatter, or the structure's size over the paper's D's).
  // With D held flat (no walls) that is D's shape the hold left unexplained, so D's spreads are
  // carried that many times larger.
  ConsiderHeld(JointProblem* p, const JointOptions& o, bool shift_is_gauge, double d_structure = 1.0);
  ~ConsiderHeld();  // removes the priors and restores the holds
  ConsiderHeld(const ConsiderHeld&) = delete;
  ConsiderHeld& operator=(const ConsiderHeld&) = delete;

  // Residual blocks to add to the covariance's: the new priors and D's mode priors.
  std::vector<ceres::ResidualBlockId> Priors() const;
  // The score scale of the holds' priors (MarginalOptions::score_scale): (spread / hold's sigma)^2.
  std::function<double(ceres::ResidualBlockId)> ScoreScale() const;
  // One line per parameter given a spread ("shift_u: held, its spread 3 px carried into the sigmas").
  const std::vector<std::string>& lines() const { return lines_; }

 private:
  // A prior as tight as a hold on block[index] (kHoldFraction of `spread`), its score variance that of
  // `spread`.
  void AddHold(double* block, int size, const std::vector<int>& index, const std::vector<double>& spread);

  JointProblem* p_;
  Holds original_;
  std::vector<ceres::ResidualBlockId> added_, modes_;
  std::unordered_map<ceres::ResidualBlockId, double> scaled_;  // the holds' priors and their score variance factor
  std::vector<std::string> lines_;
};

}  // namespace rigcal
