// What the data determine, and how well (docs/joint.md, "Uncertainty"): the marginal covariance of
// chosen parameters at the solution, from the Jacobian of chosen residual blocks, every other
// parameter block marginalised. Robust losses enter as an M-estimator's sandwich H^-1 G H^-1 with
// each loss's expected weights for residuals that are the (estimated) noise. Never all or
// nothing: when the information is rank-deficient, the null space is found (eigen decomposition of
// the Jacobi-scaled reduced information), parameters that it touches are reported as undetermined
// with the blocks their null directions involve, and the rest get their covariance from the
// information on the determined subspace (pseudo-inverse).
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <ceres/ceres.h>
#include <Eigen/Core>

namespace rigcal {

// One quantity of interest: a coordinate of a block's tangent space, or a linear functional of
// several blocks' coordinates (coefficients per (block, tangent index)).
struct MarginalRequest {
  std::string name;
  std::vector<std::pair<std::pair<const double*, int>, double>> terms;  // ((block, tangent index), coefficient)

  static MarginalRequest Coordinate(const std::string& name, const double* block, int tangent_index) {
    return {name, {{{block, tangent_index}, 1.0}}};
  }
};

struct MarginalCovariance {
  std::vector<std::string> names;
  Eigen::MatrixXd covariance;   // among the requests; rows and columns of undetermined ones are NaN
  std::vector<char> determined;
  // Each direction the data leave free, as the blocks it involves ("ir, depth shift").
  std::vector<std::string> null_directions;
  int rank = 0, size = 0;       // of the reduced information
  std::string method;           // how it was computed

  double Sigma(int i) const;    // NaN when undetermined
  int Find(const std::string& name) const;  // -1 when absent
};

struct MarginalOptions {
  int threads = 0;
  // Blocks whose tangent space is 1-dimensional and which no residual couples to another such block
  // (per-pixel D detail): marginalised exactly before the dense reduction.
  std::vector<const double*> diagonal_blocks;
  // A name for every block (for null directions); may return "" for blocks not worth naming.
  std::function<std::string(const double*)> block_name;
  // Eigenvalues below this fraction of the largest (Jacobi-scaled information) are null directions.
  double null_threshold = 1e-11;
  // Each residual block's information counted this many times (e.g. 1 / dispersion^2 for residuals
  // that are not independent); empty: 1.
  std::function<double(ceres::ResidualBlockId)> information_scale;
  // Each residual block's score variance (G of the sandwich H^-1 G H^-1) counted this many times
  // more, its information left as it is: residuals whose true variance is not the one the estimate
  // weighed them with (a hold's prior, docs/joint.md "Held is not known"); empty: 1.
  std::function<double(ceres::ResidualBlockId)> score_scale;
};

// At the problem's current parameter values (Problem::Evaluate runs the evaluation callback). The
// Jacobian is evaluated without losses: blocks whose rows carry their own (residuals/row_losses.h)
// must have them switched off by the caller, and give them through RowLosses.
MarginalCovariance ComputeMarginalCovariance(ceres::Problem& problem, const std::vector<ceres::ResidualBlockId>& residuals,
                                             const std::vector<MarginalRequest>& requests, const MarginalOptions& options);

}  // namespace rigcal
