// The marginal covariance against straight-line regression, whose covariance is known in closed form,
// with and without a direction the data leave free, and with per-observation nuisance parameters
// eliminated exactly; on a manifold against ceres::Covariance; robust losses against their scatter.
#include "solver/uncertainty/marginal_covariance.h"

#include <iostream>
#include <random>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <gtest/gtest.h>

#include "residuals/rigid.h"

namespace rigcal {
namespace {

// (y - (a + b x) - c - e) / sigma; c and e enter only when given.
struct Line {
  Line(double x, double y, double sigma) : x(x), y(y), sigma(sigma) {}
  template <typename T>
  bool operator()(const T* ab, T* r) const {
    r[0] = (T(y) - ab[0] - ab[1] * T(x)) / T(sigma);
    return true;
  }
  double x, y, sigma;
};
struct LineWithOffset : Line {
  using Line::Line;
  template <typename T>
  bool operator()(const T* ab, const T* c, T* r) const {
    r[0] = (T(y) - ab[0] - ab[1] * T(x) - c[0]) / T(sigma);
    return true;
  }
};
struct Prior {
  explicit Prior(double tau) : tau(tau) {}
  template <typename T>
  bool operator()(const T* e, T* r) const {
    r[0] = e[0] / T(tau);
    return true;
  }
  double tau;
};

std::vector<double> Xs() {
  std::vector<double> x;
  for (int i = 0; i < 25; ++i) x.push_back(-3.0 + 0.37 * i);
  return x;
}

// Closed form: Cov(a, b) = sigma^2 (X^T X)^-1 with rows [1, x].
Eigen::Matrix2d LineCovariance(const std::vector<double>& x, double variance) {
  Eigen::Matrix2d XtX = Eigen::Matrix2d::Zero();
  for (double xi : x) XtX += Eigen::Vector2d(1, xi) * Eigen::RowVector2d(1, xi);
  return variance * XtX.inverse();
}

TEST(MarginalCovariance, MatchesClosedFormRegression) {
  ceres::Problem problem;
  double ab[2] = {0.4, 1.2};
  std::vector<ceres::ResidualBlockId> ids;
  const double sigma = 0.3;
  for (double x : Xs())
    ids.push_back(problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Line, 1, 2>(new Line(x, 0.4 + 1.2 * x, sigma)), nullptr, ab));
  const std::vector<MarginalRequest> req = {MarginalRequest::Coordinate("a", ab, 0), MarginalRequest::Coordinate("b", ab, 1),
                                            {"a+2b", {{{ab, 0}, 1.0}, {{ab, 1}, 2.0}}}};
  const MarginalCovariance c = ComputeMarginalCovariance(problem, ids, req, {});
  const Eigen::Matrix2d truth = LineCovariance(Xs(), sigma * sigma);
  ASSERT_TRUE(c.determined[0] && c.determined[1] && c.determined[2]);
  EXPECT_NEAR(c.covariance(0, 0), truth(0, 0), 1e-12);
  EXPECT_NEAR(c.covariance(1, 1), truth(1, 1), 1e-12);
  EXPECT_NEAR(c.covariance(0, 1), truth(0, 1), 1e-12);
  EXPECT_NEAR(c.covariance(2, 2), truth(0, 0) + 4 * truth(1, 1) + 4 * truth(0, 1), 1e-12);
  EXPECT_TRUE(c.null_directions.empty());
  EXPECT_EQ(c.rank, 2);
}

// (y - (a + b x + c x^2)) / sigma with c held: the consider covariance of (a, b), by hand,
// sigma^2 (X^T X)^-1 + S sigma_c^2 S^T with S = -(X^T X)^-1 X^T x^2 the estimate's sensitivity to c
// (X's rows [1, x]). The hold enters as a prior 1000 times tighter than sigma_c whose score variance
// counts 10^6 times (MarginalOptions::score_scale, as solver/uncertainty/consider.h uses it). Freeing
// c under a prior of sigma_c instead (the posterior's covariance, what consider did before) is
// smaller, and is not what the held estimate scatters by.
struct Quadratic {
  Quadratic(double x, double y, double sigma) : x(x), y(y), sigma(sigma) {}
  template <typename T>
  bool operator()(const T* ab, const T* c, T* r) const {
    r[0] = (T(y) - ab[0] - ab[1] * T(x) - c[0] * T(x * x)) / T(sigma);
    return true;
  }
  double x, y, sigma;
};
struct Held {
  Held(double c0, double tau) : c0(c0), tau(tau) {}
  template <typename T>
  bool operator()(const T* c, T* r) const {
    r[0] = (c[0] - T(c0)) / T(tau);
    return true;
  }
  double c0, tau;
};

TEST(MarginalCovariance, ScoreScaleGivesTheConsiderCovarianceOfAHeldParameter) {
  const double sigma = 0.3, sigma_c = 0.05;
  Eigen::Matrix2d XtX = Eigen::Matrix2d::Zero();
  Eigen::Vector2d Xtq = Eigen::Vector2d::Zero();
  for (double x : Xs()) XtX += Eigen::Vector2d(1, x) * Eigen::RowVector2d(1, x), Xtq += Eigen::Vector2d(1, x) * x * x;
  const Eigen::Vector2d S = -XtX.inverse() * Xtq;
  const Eigen::Matrix2d consider = sigma * sigma * XtX.inverse() + S * sigma_c * sigma_c * S.transpose();
  for (const bool as_consider : {true, false}) {
    ceres::Problem problem;
    double ab[2] = {0.4, 1.2}, c = 0.0;
    std::vector<ceres::ResidualBlockId> ids;
    for (double x : Xs())
      ids.push_back(problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Quadratic, 1, 2, 1>(new Quadratic(x, 0.4 + 1.2 * x, sigma)),
                                             nullptr, ab, &c));
    const ceres::ResidualBlockId hold = problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<Held, 1, 1>(new Held(0.0, as_consider ? 1e-3 * sigma_c : sigma_c)), nullptr, &c);
    ids.push_back(hold);
    MarginalOptions o;
    if (as_consider) o.score_scale = [hold](ceres::ResidualBlockId id) { return id == hold ? 1e6 : 1.0; };
    const MarginalCovariance m =
        ComputeMarginalCovariance(problem, ids, {MarginalRequest::Coordinate("a", ab, 0), MarginalRequest::Coordinate("b", ab, 1)}, o);
    ASSERT_TRUE(m.determined[0] && m.determined[1]);
    if (as_consider) {
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) EXPECT_NEAR(m.covariance(i, j), consider(i, j), 2e-4 * consider.cwiseAbs().maxCoeff()) << i << j;  // measured 5.2e-5: the hold is 1000x, not infinitely, tight
    } else {
      // The posterior under the prior: at least 10% below the consider variance of a here.
      EXPECT_LT(m.covariance(0, 0), 0.9 * consider(0, 0));
      EXPECT_GT(m.covariance(0, 0), sigma * sigma * XtX.inverse()(0, 0));
    }
  }
}

// An offset c that is indistinguishable from a: a and c are not determined, b still is, with the
// regression's variance of b (the line's slope does not depend on its offset).
TEST(MarginalCovariance, NamesTheFreeDirectionAndKeepsTheRest) {
  ceres::Problem problem;
  double ab[2] = {0.4, 1.2}, c0[1] = {0.0};
  std::vector<ceres::ResidualBlockId> ids;
  const double sigma = 0.3;
  for (double x : Xs())
    ids.push_back(problem.AddResidualBlock(new ceres::AutoDiffCostFunction<LineWithOffset, 1, 2, 1>(
                                               new LineWithOffset(x, 0.4 + 1.2 * x, sigma)), nullptr, ab, c0));
  MarginalOptions o;
  o.block_name = [&](const double* b) { return b == ab ? std::string("line") : std::string("offset"); };
  const MarginalCovariance c = ComputeMarginalCovariance(
      problem, ids, {MarginalRequest::Coordinate("a", ab, 0), MarginalRequest::Coordinate("b", ab, 1), MarginalRequest::Coordinate("c", c0, 0)}, o);
  EXPECT_FALSE(c.determined[0]);
  EXPECT_TRUE(c.determined[1]);
  EXPECT_FALSE(c.determined[2]);
  EXPECT_TRUE(std::isnan(c.Sigma(0)));
  EXPECT_NEAR(c.covariance(1, 1), LineCovariance(Xs(), sigma * sigma)(1, 1), 1e-9);
  ASSERT_EQ(c.null_directions.size(), 1u);
  EXPECT_NE(c.null_directions[0].find("line"), std::string::npos) << c.null_directions[0];
  EXPECT_NE(c.null_directions[0].find("offset"), std::string::npos) << c.null_directions[0];
  EXPECT_EQ(c.rank, 2);
  EXPECT_EQ(c.size, 3);
}

// Per-observation nuisance e_i with prior sigma tau, marginalised as diagonal blocks: the line's
// covariance is the regression's with variance sigma^2 + tau^2 per observation.
TEST(MarginalCovariance, DiagonalBlocksAreEliminatedExactly) {
  ceres::Problem problem;
  double ab[2] = {0.4, 1.2};
  std::vector<double> e(Xs().size(), 0.0);
  std::vector<ceres::ResidualBlockId> ids;
  const double sigma = 0.3, tau = 0.4;
  MarginalOptions o;
  for (size_t i = 0; i < Xs().size(); ++i) {
    const double x = Xs()[i];
    ids.push_back(problem.AddResidualBlock(new ceres::AutoDiffCostFunction<LineWithOffset, 1, 2, 1>(
                                               new LineWithOffset(x, 0.4 + 1.2 * x, sigma)), nullptr, ab, &e[i]));
    ids.push_back(problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Prior, 1, 1>(new Prior(tau)), nullptr, &e[i]));
    o.diagonal_blocks.push_back(&e[i]);
  }
  const MarginalCovariance c = ComputeMarginalCovariance(problem, ids, {MarginalRequest::Coordinate("a", ab, 0), MarginalRequest::Coordinate("b", ab, 1)}, o);
  const Eigen::Matrix2d truth = LineCovariance(Xs(), sigma * sigma + tau * tau);
  ASSERT_TRUE(c.determined[0] && c.determined[1]);
  EXPECT_NEAR(c.covariance(0, 0), truth(0, 0), 1e-10);
  EXPECT_NEAR(c.covariance(1, 1), truth(1, 1), 1e-10);
  EXPECT_NEAR(c.covariance(0, 1), truth(0, 1), 1e-10);
}

// Y = R X + t observed with noise sigma, the pose one block [quaternion w x y z, t] on Ceres' product
// manifold: the marginal covariance works in its tangent space (PlusJacobian of the cost functions'
// ambient Jacobians) and must equal ceres::Covariance's there, on one thread and on two (the blocks
// are split between the threads; a wrong Plus Jacobian, or a thread's sums lost, would differ).
struct PointInPose {
  PointInPose(const Eigen::Vector3d& x, const Eigen::Vector3d& y, double sigma) : x(x), y(y), sigma(sigma) {}
  template <typename T>
  bool operator()(const T* pose, T* r) const {
    const T p[3] = {T(x[0]), T(x[1]), T(x[2])};
    T q[3];
    ceres::QuaternionRotatePoint(pose, p, q);
    for (int i = 0; i < 3; ++i) r[i] = (q[i] + pose[4 + i] - T(y[i])) / T(sigma);
    return true;
  }
  Eigen::Vector3d x, y;
  double sigma;
};

TEST(MarginalCovariance, PoseOnAManifoldMatchesCeresCovarianceOnAnyThreads) {
  double pose[7] = {0.9, 0.1, -0.3, 0.2, 40.0, -15.0, 700.0};
  const double n = std::sqrt(0.81 + 0.01 + 0.09 + 0.04);
  for (int i = 0; i < 4; ++i) pose[i] /= n;
  ceres::Problem problem;
  std::vector<ceres::ResidualBlockId> ids;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-200.0, 200.0);
  for (int i = 0; i < 40; ++i) {
    const Eigen::Vector3d x(u(rng), u(rng), 0.3 * u(rng));
    ids.push_back(problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PointInPose, 3, 7>(new PointInPose(x, x, 0.5)), nullptr, pose));
  }
  problem.SetManifold(pose, new ceres::ProductManifold<ceres::QuaternionManifold, ceres::EuclideanManifold<3>>());
  std::vector<MarginalRequest> req;
  for (int t = 0; t < 6; ++t) req.push_back(MarginalRequest::Coordinate("pose " + std::to_string(t), pose, t));
  ceres::Covariance cov({});
  ASSERT_TRUE(cov.Compute({pose}, &problem));
  double truth[36];
  ASSERT_TRUE(cov.GetCovarianceMatrixInTangentSpace({pose}, truth));
  for (int threads : {1, 2}) {
    MarginalOptions o;
    o.threads = threads;
    const MarginalCovariance c = ComputeMarginalCovariance(problem, ids, req, o);
    for (int i = 0; i < 6; ++i) {
      ASSERT_TRUE(c.determined[i]) << threads << " threads, " << i;
      for (int j = 0; j < 6; ++j) {
        const double scale = std::sqrt(truth[i * 6 + i] * truth[j * 6 + j]);
        EXPECT_NEAR(c.covariance(i, j), truth[i * 6 + j], 1e-9 * scale) << threads << " threads, " << i << "," << j;
      }
    }
  }
}

// A robust loss changes the estimator's scatter: a Cauchy loss at 1.5 sigma on Gaussian data. Over
// 400 realizations the spread of the slope matches the predicted sigma (two-sided, within 3 standard
// errors of a spread from 400 samples: 0.89-1.11; measured 1.015). Without the sandwich, the inverse
// of the expected information alone would predict 1.31x the spread (computed from the loss), and ceres::Covariance 1.07x
// (predicted / ceres 0.944, measured).
TEST(MarginalCovariance, RobustLossesGetTheSandwich) {
  std::mt19937_64 gen(11);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<double> slopes;
  double predicted = 0, naive = 0;
  const double sigma = 0.5;
  for (int run = 0; run < 400; ++run) {
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    ceres::CauchyLoss loss(1.5);
    double ab[2] = {0.0, 0.0};
    std::vector<ceres::ResidualBlockId> ids;
    for (int i = 0; i < 200; ++i) {
      const double x = -2.0 + 0.02 * i, y = 0.4 + 1.2 * x + sigma * normal(gen);
      ids.push_back(problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Line, 1, 2>(new Line(x, y, sigma)), &loss, ab));
    }
    ceres::Solver::Options so;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    slopes.push_back(ab[1]);
    const MarginalCovariance c = ComputeMarginalCovariance(problem, ids, {MarginalRequest::Coordinate("b", ab, 1)}, {});
    predicted += c.covariance(0, 0) / 400;
    ceres::Covariance cov({});
    const std::vector<std::pair<const double*, const double*>> blocks = {{ab, ab}};
    ASSERT_TRUE(cov.Compute(blocks, &problem));
    double C[4];
    cov.GetCovarianceBlock(ab, ab, C);
    naive += C[3] / 400;
  }
  double mean = 0, var = 0;
  for (double b : slopes) mean += b / slopes.size();
  for (double b : slopes) var += (b - mean) * (b - mean) / (slopes.size() - 1);
  const double ratio = std::sqrt(var / predicted);
  EXPECT_GT(ratio, 0.89);
  EXPECT_LT(ratio, 1.11);
  std::cout << "spread / predicted " << ratio << ", predicted / ceres::Covariance " << std::sqrt(predicted / naive) << "\n";
  EXPECT_LT(std::sqrt(predicted / naive), 0.97);
  EXPECT_GT(std::sqrt(predicted / naive), 0.9);
}

}  // namespace
}  // namespace rigcal
