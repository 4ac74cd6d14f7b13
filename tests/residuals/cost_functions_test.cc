#include "residuals/cost_functions.h"

#include <gtest/gtest.h>

namespace rigcal {
namespace {

// Coordinates 0 and 2 of a 3-vector near (0.5, 4) with sigmas 0.5 and 2, coordinate 1 free: by hand,
// r = ((1 - 0.5) / 0.5, (3 - 4) / 2) = (1, -0.5) and dr/dx = [[2, 0, 0], [0, 0, 0.5]].
TEST(CoordinatePrior, ResidualsAndJacobianByHand) {
  const CoordinatePrior prior(3, {0, 2}, {0.5, 4.0}, {0.5, 2.0});
  ASSERT_EQ(prior.num_residuals(), 2);
  ASSERT_EQ(prior.parameter_block_sizes().size(), 1u);
  EXPECT_EQ(prior.parameter_block_sizes()[0], 3);
  const double x[3] = {1.0, 2.0, 3.0};
  const double* params[1] = {x};
  double r[2], J[6];
  double* jac[1] = {J};
  ASSERT_TRUE(prior.Evaluate(params, r, jac));
  EXPECT_DOUBLE_EQ(r[0], 1.0);
  EXPECT_DOUBLE_EQ(r[1], -0.5);
  const double expected[6] = {2.0, 0.0, 0.0, 0.0, 0.0, 0.5};
  for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(J[i], expected[i]) << i;
  ASSERT_TRUE(prior.Evaluate(params, r, nullptr));  // residuals alone
  EXPECT_DOUBLE_EQ(r[1], -0.5);
}

}  // namespace
}  // namespace rigcal
