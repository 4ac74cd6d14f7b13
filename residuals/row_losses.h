// A cost function whose residual rows carry their own robust losses, applied inside its Evaluate:
// many residuals in one Ceres block (one Jacobian, one Schur update) while each keeps its loss.
// Ceres sees no loss for such a block; code that needs the losses (statistics, the covariance's
// sandwich) asks the cost function for them and switches them off through the shared flag.
#pragma once

#include <ceres/loss_function.h>

namespace rigcal {

class RowLosses {
 public:
  virtual ~RowLosses() = default;
  virtual int NumRows() const = 0;
  virtual const ceres::LossFunction* RowLoss(int row) const = 0;  // nullptr: none
};

// The robust loss of one row the way Ceres' cost sees it, rho(s) / 2 with s = r^2: the row becomes
// r' = sign(r) sqrt(rho(s)) with the Jacobian scaled by rho'(s) |r| / sqrt(rho(s)), so that r'^2 / 2
// is the row's cost and J'^T r' its gradient exactly (the Gauss-Newton matrix rho'^2 s / rho J^T J).
// Returns the Jacobian's scale; r is replaced by r'.
inline double ApplyRowLoss(const ceres::LossFunction* loss, double* r) {
  if (!loss) return 1.0;
  const double s = *r * *r;
  if (s < 1e-300) return 1.0;
  double rho[3];
  loss->Evaluate(s, rho);
  if (!(rho[0] > 0)) return 1.0;
  const double root = std::sqrt(rho[0]);
  const double scale = rho[1] * std::abs(*r) / root;
  *r = *r < 0 ? -root : root;
  return scale;
}

}  // namespace rigcal
