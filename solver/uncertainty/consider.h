// Held is not known (docs/joint.md, "Held is not known"). What the joint held because the data could
// not determine it (the depth shift, f(Z)'s shape, D's modes, D flat without walls, a depth-only
// camera's distortion) is, for the covariance only, given back the spread that sensors of the kind
// show (JointOptions::consider_*): freed under a prior of that width, or for D's holding priors their
// weight lowered to it. The covariance is then the posterior's with that prior: its sigmas carry the
// held parameters' doubt into everything that trades with them, where holding them exactly had
// made the IR camera of a rig without walls 12 sigmas wrong (issue 31). The estimate is unchanged.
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
  ConsiderHeld(JointProblem* p, const JointOptions& o, bool shift_is_gauge);
  ~ConsiderHeld();  // removes the priors and restores the holds
  ConsiderHeld(const ConsiderHeld&) = delete;
  ConsiderHeld& operator=(const ConsiderHeld&) = delete;

  // Residual blocks to add to the covariance's: the new priors and D's mode priors.
  std::vector<ceres::ResidualBlockId> Priors() const;
  // `inner` (may be empty) with D's holding priors weighted down to their spread.
  std::function<double(ceres::ResidualBlockId)> InformationScale(std::function<double(ceres::ResidualBlockId)> inner) const;
  // One line per parameter given a spread ("shift_u: held, its spread 3 px carried into the sigmas").
  const std::vector<std::string>& lines() const { return lines_; }

 private:
  void AddPrior(double* block, int size, const std::vector<int>& index, const std::vector<double>& sigma);

  JointProblem* p_;
  Holds original_;
  std::vector<ceres::ResidualBlockId> added_, modes_;
  std::unordered_map<ceres::ResidualBlockId, double> scaled_;  // D's holding priors and their information factor
  std::vector<std::string> lines_;
};

}  // namespace rigcal
