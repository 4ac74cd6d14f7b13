#include "solver/joint_uncertainty.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

#include <Eigen/Dense>
#include <glog/logging.h>

#include "io/parallel.h"

namespace rigcal {

double MarginalCovariance::Sigma(int i) const {
  if (i < 0 || !determined[i]) return NAN;
  return std::sqrt(std::max(0.0, covariance(i, i)));
}

int MarginalCovariance::Find(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  return -1;
}

namespace {

struct Columns {
  std::vector<double*> order;                    // dense blocks, then diagonal blocks
  std::unordered_map<const double*, int> offset;  // tangent column of each block
  std::vector<const double*> owner;              // block of each dense column
  int dense = 0, total = 0;
};

Columns CollectColumns(ceres::Problem& problem, const std::vector<ceres::ResidualBlockId>& residuals,
                       const std::vector<const double*>& diagonal) {
  const std::unordered_set<const double*> diag(diagonal.begin(), diagonal.end());
  std::vector<double*> dense, diag_used;
  std::unordered_set<const double*> seen;
  std::vector<double*> blocks;
  for (ceres::ResidualBlockId id : residuals) {
    problem.GetParameterBlocksForResidualBlock(id, &blocks);
    for (double* b : blocks) {
      if (problem.IsParameterBlockConstant(b) || !seen.insert(b).second) continue;
      (diag.count(b) ? diag_used : dense).push_back(b);
    }
  }
  Columns c;
  for (double* b : dense) {
    c.offset[b] = c.dense;
    const int n = problem.ParameterBlockTangentSize(b);
    for (int k = 0; k < n; ++k) c.owner.push_back(b);
    c.dense += n;
  }
  c.total = c.dense;
  for (double* b : diag_used) c.offset[b] = c.total++;
  c.order = dense;
  c.order.insert(c.order.end(), diag_used.begin(), diag_used.end());
  return c;
}

// The information J^T J over the dense columns, with the diagonal blocks marginalised exactly:
// H_dd - sum_p b_p b_p^T / h_p, b_p = J_d^T j_p over the rows of diagonal column p.
Eigen::MatrixXd ReducedInformation(const ceres::CRSMatrix& J, int dense, int threads) {
  const int n = dense;
  std::vector<std::pair<int, int>> diag_rows;  // (diagonal column, row)
  std::vector<int> plain_rows;
  for (int r = 0; r < J.num_rows; ++r) {
    int diag_col = -1;
    for (int k = J.rows[r]; k < J.rows[r + 1]; ++k)
      if (J.cols[k] >= n && J.values[k] != 0.0) diag_col = J.cols[k];
    if (diag_col >= 0) diag_rows.emplace_back(diag_col, r);
    else plain_rows.push_back(r);
  }
  std::sort(diag_rows.begin(), diag_rows.end());
  std::vector<std::pair<int, int>> groups;  // [begin, end) into diag_rows
  for (size_t i = 0; i < diag_rows.size();) {
    size_t j = i;
    while (j < diag_rows.size() && diag_rows[j].first == diag_rows[i].first) ++j;
    groups.emplace_back(static_cast<int>(i), static_cast<int>(j));
    i = j;
  }
  const int workers = std::max(1, std::min(WorkerThreads(threads), 4));
  std::vector<Eigen::MatrixXd> partial(workers, Eigen::MatrixXd::Zero(n, n));
  ParallelFor(workers, [&](int w) {
    Eigen::MatrixXd& H = partial[w];
    std::vector<int> cols;
    std::vector<double> vals;
    for (size_t i = w; i < plain_rows.size(); i += workers) {
      const int r = plain_rows[i];
      for (int a = J.rows[r]; a < J.rows[r + 1]; ++a) {
        const double va = J.values[a];
        if (va == 0.0) continue;
        const int ca = J.cols[a];
        for (int b = J.rows[r]; b < J.rows[r + 1]; ++b) H(ca, J.cols[b]) += va * J.values[b];
      }
    }
    std::vector<double> acc(n, 0.0);
    std::vector<int> touched;
    for (size_t g = w; g < groups.size(); g += workers) {
      double h = 0;
      touched.clear();
      for (int i = groups[g].first; i < groups[g].second; ++i) {
        const int r = diag_rows[i].second;
        double jp = 0;
        for (int k = J.rows[r]; k < J.rows[r + 1]; ++k)
          if (J.cols[k] >= n) jp = J.values[k];
        h += jp * jp;
        for (int a = J.rows[r]; a < J.rows[r + 1]; ++a) {
          const int ca = J.cols[a];
          if (ca >= n) continue;
          if (acc[ca] == 0.0) touched.push_back(ca);
          acc[ca] += jp * J.values[a];
          for (int b = J.rows[r]; b < J.rows[r + 1]; ++b)
            if (J.cols[b] < n) H(ca, J.cols[b]) += J.values[a] * J.values[b];
        }
      }
      if (h > 0)
        for (int a : touched)
          for (int b : touched) H(a, b) -= acc[a] * acc[b] / h;
      for (int a : touched) acc[a] = 0.0;
    }
  }, workers);
  for (int w = 1; w < workers; ++w) partial[0] += partial[w];
  Eigen::MatrixXd H = 0.5 * (partial[0] + partial[0].transpose());
  return H;
}

std::string DescribeDirection(const Eigen::VectorXd& v, const std::vector<int>& live, const Columns& c,
                              const std::function<std::string(const double*)>& name) {
  std::map<std::string, double> weight;
  for (int i = 0; i < v.size(); ++i) {
    const std::string n = name ? name(c.owner[live[i]]) : "";
    weight[n.empty() ? "other" : n] += v(i) * v(i);
  }
  std::vector<std::pair<double, std::string>> sorted;
  for (const auto& [n, w] : weight)
    if (w > 0.05) sorted.emplace_back(w, n);
  std::sort(sorted.rbegin(), sorted.rend());
  std::ostringstream s;
  for (size_t i = 0; i < sorted.size(); ++i) s << (i ? ", " : "") << sorted[i].second;
  return s.str();
}

}  // namespace

MarginalCovariance ComputeMarginalCovariance(ceres::Problem& problem, const std::vector<ceres::ResidualBlockId>& residuals,
                                             const std::vector<MarginalRequest>& requests, const MarginalOptions& o) {
  MarginalCovariance out;
  const int q = static_cast<int>(requests.size());
  for (const auto& r : requests) out.names.push_back(r.name);
  out.covariance = Eigen::MatrixXd::Constant(q, q, NAN);
  out.determined.assign(q, 0);
  const Columns c = CollectColumns(problem, residuals, o.diagonal_blocks);
  if (c.dense == 0 || residuals.empty()) {
    out.method = "no free parameters";
    return out;
  }
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = c.order;
  eo.residual_blocks = residuals;
  eo.apply_loss_function = true;
  eo.num_threads = WorkerThreads(o.threads);
  ceres::CRSMatrix J;
  if (!problem.Evaluate(eo, nullptr, nullptr, nullptr, &J)) {
    out.method = "the Jacobian could not be evaluated";
    return out;
  }
  const Eigen::MatrixXd H = ReducedInformation(J, c.dense, o.threads);

  // Requests as columns in the dense coordinates (a request on a diagonal block is not supported:
  // those are marginalised).
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(c.dense, q);
  std::vector<char> valid(q, 1);
  for (int j = 0; j < q; ++j)
    for (const auto& [where, coef] : requests[j].terms) {
      auto it = c.offset.find(where.first);
      if (it == c.offset.end() || it->second >= c.dense) {
        valid[j] = 0;  // held, or not touched by these residuals
        continue;
      }
      A(it->second + where.second, j) += coef;
    }
  // Jacobi scaling (the columns' sizes differ by 17 orders: a wall plane's m against a distortion
  // coefficient); columns without any information are null directions on their own.
  std::vector<int> live, dead;
  for (int i = 0; i < c.dense; ++i) (H(i, i) > 0 && std::isfinite(H(i, i)) ? live : dead).push_back(i);
  const int n = static_cast<int>(live.size());
  Eigen::VectorXd s(n);
  Eigen::MatrixXd Hs(n, n), As(n, q);
  for (int i = 0; i < n; ++i) s(i) = 1.0 / std::sqrt(H(live[i], live[i]));
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < n; ++k) Hs(i, k) = H(live[i], live[k]) * s(i) * s(k);
    As.row(i) = A.row(live[i]) * s(i);
  }
  for (int i : dead) {
    out.null_directions.push_back((o.block_name ? o.block_name(c.owner[i]) : std::string("a parameter")) + " (no information)");
    for (int j = 0; j < q; ++j)
      if (A(i, j) != 0.0) valid[j] = 0;
  }
  out.size = c.dense;
  Eigen::MatrixXd C;
  Eigen::LLT<Eigen::MatrixXd> llt(Hs);
  if (llt.info() == Eigen::Success && llt.rcond() > 1e-13) {
    const Eigen::MatrixXd X = llt.solve(As);
    C = As.transpose() * X;
    out.rank = n;
    out.method = "Cholesky of the Jacobi-scaled reduced information (" + std::to_string(n) + " parameters)";
  } else {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Hs);
    const Eigen::VectorXd& lambda = es.eigenvalues();
    const double lmax = lambda.maxCoeff();
    int null = 0;
    while (null < n && lambda(null) < o.null_threshold * lmax) ++null;
    const Eigen::MatrixXd V = es.eigenvectors();
    Eigen::MatrixXd VtA = V.transpose() * As;
    Eigen::MatrixXd W = VtA.bottomRows(n - null);
    for (int k = 0; k < n - null; ++k) W.row(k) /= std::sqrt(lambda(null + k));
    C = W.transpose() * W;
    for (int k = 0; k < null; ++k) out.null_directions.push_back(DescribeDirection(V.col(k), live, c, o.block_name));
    for (int j = 0; j < q; ++j) {
      const double norm = As.col(j).norm();
      if (norm > 0 && VtA.col(j).head(null).norm() > 1e-4 * norm) valid[j] = 0;
    }
    out.rank = n - null;
    std::ostringstream m;
    m << "eigen decomposition of the Jacobi-scaled reduced information: rank " << out.rank << " of " << c.dense;
    out.method = m.str();
  }
  for (int j = 0; j < q; ++j) {
    out.determined[j] = valid[j];
    if (!valid[j]) continue;
    for (int k = 0; k < q; ++k)
      if (valid[k]) out.covariance(j, k) = C(j, k);
  }
  return out;
}

}  // namespace rigcal
