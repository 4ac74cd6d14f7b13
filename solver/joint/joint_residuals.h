// The joint problem's residuals in the units people read (px for corners, the depth measurement's
// unit for depth; weighted residuals times sigma times the noise scale, without the robust loss):
// statistics per type, per frame, and each corner's residual vector for the report's pictures.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "solver/joint/joint_problem.h"

namespace rigcal {

struct ResidualStats {
  std::string name;  // "left corners", "board depth", ...
  std::string unit;  // px, mm or disparity
  int count = 0;
  double rms = NAN, median_abs = NAN, max_abs = NAN;
};

struct ResidualSummary {
  std::vector<ResidualStats> stats;
  std::map<std::string, std::map<std::string, double>> frame_rms;   // residual type -> stem -> RMS
  std::map<std::string, std::map<std::string, double>> frame_mean;  // depth types: stem -> mean residual
  // Per camera: each corner's observed pixel and its residual (projection - observed, px).
  std::map<std::string, std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>> corner_residuals;
};

// One residual value per info: corners give two (u, v), depth one. In sigma units (`normalised`,
// the solve's weighting) or in px / the measurement's unit.
struct ResidualValues {
  std::vector<double> normalised;
  std::vector<double> physical;
  std::vector<int> first;  // index of each info's first value
};
ResidualValues EvaluateResiduals(JointProblem* problem);

ResidualSummary Summarize(const JointProblem& problem, const ResidualValues& values);

}  // namespace rigcal
