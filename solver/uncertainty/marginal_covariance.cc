#include "solver/uncertainty/marginal_covariance.h"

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
#include "residuals/row_losses.h"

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

// A residual block's expected information (a) and score variance (b) per unit of J^T J, for residuals
// that are the noise itself (r ~ N(0, I_k) after weighting) under the block's robust loss rho(s),
// s = |r|^2 (Ceres' cost is rho(s) / 2):
//   k = 1: a = E[rho' + 2 rho'' s], b = E[rho'^2 s];  k = 2: a = E[rho'] + E[rho'' s], b = E[rho'^2 s] / 2.
// Without a loss a = b = 1. The covariance of an M-estimator is H^-1 G H^-1 (H = sum a J^T J,
// G = sum b J^T J): for a Cauchy loss at 3 sigma its sigmas are 0.89x those of H^-1 alone, at
// 1.5 sigma 0.76x, at 1 sigma 0.67x (computed from the loss; the pinhole-stereo scatter at 1 px was
// 0.6-0.64x the prediction before). ceres::Covariance predicted 1.07x the scatter of a Cauchy loss at
// 1.5 sigma, this 1.01x (tests/solver/uncertainty/marginal_covariance_test.cc, RobustLossesGetTheSandwich).
struct LossWeights {
  double a = 1, b = 1;
};
LossWeights ExpectedLossWeights(const ceres::LossFunction* loss, int k) {
  LossWeights w;
  if (!loss || (k != 1 && k != 2)) return w;
  double a = 0, b = 0, mass = 0;
  const int n = 6000;
  if (k == 1) {
    const double lim = 12.0, h = 2 * lim / n;
    for (int i = 0; i < n; ++i) {
      const double r = -lim + (i + 0.5) * h, p = std::exp(-0.5 * r * r) / std::sqrt(2 * M_PI) * h, sq = r * r;
      double rho[3];
      loss->Evaluate(sq, rho);
      a += p * (rho[1] + 2 * rho[2] * sq), b += p * rho[1] * rho[1] * sq, mass += p;
    }
  } else {
    const double lim = 150.0, h = lim / n;  // s ~ chi-square with 2 degrees of freedom: density exp(-s/2) / 2
    for (int i = 0; i < n; ++i) {
      const double sq = (i + 0.5) * h, p = 0.5 * std::exp(-0.5 * sq) * h;
      double rho[3];
      loss->Evaluate(sq, rho);
      a += p * (rho[1] + rho[2] * sq), b += p * rho[1] * rho[1] * sq / 2, mass += p;
    }
  }
  w.a = a / mass, w.b = b / mass;
  return w;
}

struct Reduced {
  Eigen::MatrixXd S;  // the information H over the dense columns, diagonal blocks marginalised
  Eigen::MatrixXd M;  // the score variance G, reduced alongside (the sandwich's middle)
};

// H = sum a_i j_i j_i^T and G = sum b_i j_i j_i^T over the rows, dense columns only, with the
// diagonal blocks p marginalised exactly: S = H_dd - sum h_p h_p^T / H_pp,
// M = G_dd - sum (g_p h_p^T + h_p g_p^T) / H_pp + sum h_p h_p^T G_pp / H_pp^2, so that the dense
// block of H^-1 G H^-1 is S^-1 M S^-1.
Reduced ReducedInformation(const ceres::CRSMatrix& J, const std::vector<LossWeights>& row_weight, int dense, int threads) {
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
  const bool sandwich = std::any_of(row_weight.begin(), row_weight.end(), [](const LossWeights& w) { return w.a != w.b; });
  const int workers = std::max(1, std::min(WorkerThreads(threads), 4));
  std::vector<Eigen::MatrixXd> ph(workers, Eigen::MatrixXd::Zero(n, n)), pg(sandwich ? workers : 0, Eigen::MatrixXd::Zero(n, n));
  ParallelFor(workers, [&](int w) {
    Eigen::MatrixXd& H = ph[w];
    auto add_outer = [&](Eigen::MatrixXd& X, int r, double weight) {
      for (int a = J.rows[r]; a < J.rows[r + 1]; ++a) {
        const int ca = J.cols[a];
        if (ca >= n || J.values[a] == 0.0) continue;
        const double va = weight * J.values[a];
        for (int b = J.rows[r]; b < J.rows[r + 1]; ++b)
          if (J.cols[b] < n) X(ca, J.cols[b]) += va * J.values[b];
      }
    };
    for (size_t i = w; i < plain_rows.size(); i += workers) {
      const int r = plain_rows[i];
      add_outer(H, r, row_weight[r].a);
      if (sandwich) add_outer(pg[w], r, row_weight[r].b);
    }
    std::vector<double> hv(n, 0.0), gv(n, 0.0);
    std::vector<int> touched;
    std::vector<char> is_touched(n, 0);
    for (size_t g = w; g < groups.size(); g += workers) {
      double hpp = 0, gpp = 0;
      touched.clear();
      for (int i = groups[g].first; i < groups[g].second; ++i) {
        const int r = diag_rows[i].second;
        const LossWeights& lw = row_weight[r];
        double jp = 0;
        for (int k = J.rows[r]; k < J.rows[r + 1]; ++k)
          if (J.cols[k] >= n) jp = J.values[k];
        hpp += lw.a * jp * jp, gpp += lw.b * jp * jp;
        for (int a = J.rows[r]; a < J.rows[r + 1]; ++a) {
          const int ca = J.cols[a];
          if (ca >= n) continue;
          if (!is_touched[ca]) is_touched[ca] = 1, touched.push_back(ca);
          hv[ca] += lw.a * jp * J.values[a];
          gv[ca] += lw.b * jp * J.values[a];
        }
        add_outer(H, r, lw.a);
        if (sandwich) add_outer(pg[w], r, lw.b);
      }
      if (hpp > 0) {
        for (int a : touched)
          for (int b : touched) {
            H(a, b) -= hv[a] * hv[b] / hpp;
            if (sandwich) pg[w](a, b) += -(gv[a] * hv[b] + hv[a] * gv[b]) / hpp + hv[a] * hv[b] * gpp / (hpp * hpp);
          }
      }
      for (int a : touched) hv[a] = gv[a] = 0.0, is_touched[a] = 0;
    }
  }, workers);
  for (int w = 1; w < workers; ++w) ph[0] += ph[w];
  Reduced out;
  out.S = 0.5 * (ph[0] + ph[0].transpose());
  if (sandwich) {
    for (int w = 1; w < workers; ++w) pg[0] += pg[w];
    out.M = 0.5 * (pg[0] + pg[0].transpose());
  }
  return out;
}

// H += sum over blocks of J^T diag(a) J and G += J^T diag(b) J, block by block with dense products:
// blocks that touch no diagonal block (every block without a per-pixel detail). Evaluated one block
// at a time on the caller's thread (ceres' block evaluation sets the parameter blocks' state).
// One residual block's place in the dense information: its parameter blocks, each block's first
// column there (-1 for a held block) and its tangent size.
struct BlockLayout {
  const ceres::CostFunction* cost = nullptr;
  std::vector<double*> params;
  std::vector<int> offset, size;
  int rows = 0, total = 0;
};

// d ambient / d tangent of every block in c (row-major, ambient x tangent), from the manifolds.
std::unordered_map<const double*, Eigen::MatrixXd> PlusJacobians(ceres::Problem& problem, const Columns& c) {
  std::unordered_map<const double*, Eigen::MatrixXd> out;
  for (double* p : c.order) {
    const ceres::Manifold* m = problem.GetManifold(p);
    if (!m) continue;
    Eigen::Matrix<double, -1, -1, Eigen::RowMajor> J(m->AmbientSize(), m->TangentSize());
    m->PlusJacobian(p, J.data());
    out[p] = J;
  }
  return out;
}

// H += J^T diag(a) J (and G += J^T diag(b) J) over the blocks, each block's rows at once, the blocks
// shared among the worker threads (each sums into its own matrices). The cost functions are
// evaluated directly (they are thread-safe: Ceres' own evaluator calls them from its threads; the
// Problem's EvaluateResidualBlock writes the parameter blocks' state and is not), in ambient
// coordinates, and taken to the tangent spaces with the manifolds' PlusJacobian.
// On the default scenario with every depth pixel (19830 blocks, 3.25 M rows) this was 2.1 s on one
// thread, block pair by block pair; docs/benchmarks.md has the figure after.
void AccumulateBlocks(ceres::Problem& problem, const std::vector<ceres::ResidualBlockId>& blocks,
                      const std::vector<std::vector<LossWeights>>& weights, const Columns& c, bool sandwich, Eigen::MatrixXd* H,
                      Eigen::MatrixXd* G, int threads) {
  std::vector<BlockLayout> layout(blocks.size());
  for (size_t i = 0; i < blocks.size(); ++i) {
    BlockLayout& l = layout[i];
    l.cost = problem.GetCostFunctionForResidualBlock(blocks[i]);
    problem.GetParameterBlocksForResidualBlock(blocks[i], &l.params);
    l.rows = l.cost->num_residuals();
    for (double* p : l.params) {
      const bool free = !problem.IsParameterBlockConstant(p);
      l.offset.push_back(free ? c.offset.at(p) : -1);
      l.size.push_back(free ? problem.ParameterBlockTangentSize(p) : 0);
      l.total += l.size.back();
    }
  }
  const auto plus = PlusJacobians(problem, c);
  using RowMajor = Eigen::Matrix<double, -1, -1, Eigen::RowMajor>;
  const int n_threads = std::max(1, std::min<int>(WorkerThreads(threads), static_cast<int>(blocks.size())));
  std::vector<Eigen::MatrixXd> Hs(n_threads, Eigen::MatrixXd::Zero(H->rows(), H->cols()));
  std::vector<Eigen::MatrixXd> Gs(sandwich ? n_threads : 0, Eigen::MatrixXd::Zero(H->rows(), H->cols()));
  ParallelFor(n_threads, [&](int t) {
    std::vector<double> res;
    std::vector<RowMajor> amb;
    std::vector<double*> amb_ptr;
    Eigen::MatrixXd J, WaJ, WbJ, JtWJ;
    for (size_t i = t; i < blocks.size(); i += n_threads) {
      const BlockLayout& l = layout[i];
      const int k = l.rows;
      const std::vector<int32_t>& ambient = l.cost->parameter_block_sizes();
      res.resize(k);
      amb.resize(l.params.size());
      amb_ptr.assign(l.params.size(), nullptr);
      for (size_t b = 0; b < l.params.size(); ++b)
        if (l.size[b] > 0) amb[b].resize(k, ambient[b]), amb_ptr[b] = amb[b].data();
      if (!l.cost->Evaluate(l.params.data(), res.data(), amb_ptr.data())) continue;
      // The block's rows over its free columns, in tangent coordinates.
      J.resize(k, l.total);
      for (size_t b = 0, col = 0; b < l.params.size(); col += l.size[b], ++b) {
        if (l.size[b] == 0) continue;
        const auto it = plus.find(l.params[b]);
        if (it == plus.end()) J.middleCols(col, l.size[b]) = amb[b];
        else J.middleCols(col, l.size[b]).noalias() = amb[b] * it->second;
      }
      WaJ = J;
      for (int r = 0; r < k; ++r) WaJ.row(r) *= weights[i][r].a;
      JtWJ.noalias() = WaJ.transpose() * J;
      auto scatter = [&](const Eigen::MatrixXd& M, Eigen::MatrixXd* out) {
        for (size_t a = 0, ca = 0; a < l.params.size(); ca += l.size[a], ++a)
          for (size_t b = 0, cb = 0; b < l.params.size(); cb += l.size[b], ++b)
            if (l.size[a] > 0 && l.size[b] > 0)
              out->block(l.offset[a], l.offset[b], l.size[a], l.size[b]) += M.block(ca, cb, l.size[a], l.size[b]);
      };
      scatter(JtWJ, &Hs[t]);
      if (sandwich) {
        WbJ = J;
        for (int r = 0; r < k; ++r) WbJ.row(r) *= weights[i][r].b;
        JtWJ.noalias() = WbJ.transpose() * J;
        scatter(JtWJ, &Gs[t]);
      }
    }
  }, n_threads);
  for (int t = 0; t < n_threads; ++t) {
    *H += Hs[t];
    if (sandwich) *G += Gs[t];
  }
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

// --- ComputeMarginalCovariance's steps, in order ---

// 1. The residual blocks by whether they touch a diagonal block, each row's expected loss weights
// (ExpectedLossWeights), and whether any loss makes the covariance a sandwich.
struct WeightedBlocks {
  std::vector<ceres::ResidualBlockId> plain, with_diag;
  std::vector<std::vector<LossWeights>> plain_weights;  // per plain block, per row
  std::vector<LossWeights> diag_row_weight;             // per row of the with_diag blocks, in order
  bool sandwich = false;
};
WeightedBlocks WeighBlocks(ceres::Problem& problem, const std::vector<ceres::ResidualBlockId>& residuals,
                           const std::vector<const double*>& diagonal_blocks,
                           const std::function<double(ceres::ResidualBlockId)>& information_scale,
                           const std::function<double(ceres::ResidualBlockId)>& score_scale) {
  std::map<std::pair<const ceres::LossFunction*, int>, LossWeights> cache;
  auto weights = [&](const ceres::LossFunction* loss, int k) {
    auto it = cache.find({loss, k});
    if (it == cache.end()) it = cache.emplace(std::make_pair(loss, k), ExpectedLossWeights(loss, k)).first;
    return it->second;
  };
  const std::unordered_set<const double*> diag(diagonal_blocks.begin(), diagonal_blocks.end());
  WeightedBlocks out;
  std::vector<double*> params;
  for (ceres::ResidualBlockId id : residuals) {
    const ceres::CostFunction* cost = problem.GetCostFunctionForResidualBlock(id);
    const int k = cost->num_residuals();
    std::vector<LossWeights> w;
    // A block of rows with their own losses (residuals/row_losses.h): each row is a residual of one.
    if (const auto* rows = dynamic_cast<const RowLosses*>(cost)) {
      for (int j = 0; j < k; ++j) w.push_back(weights(rows->RowLoss(j), 1));
    } else {
      w.assign(k, weights(problem.GetLossFunctionForResidualBlock(id), k));
    }
    if (information_scale) {
      const double scale = information_scale(id);
      for (auto& x : w) x.a *= scale, x.b *= scale;  // H and G alike: the sandwich's sigmas grow by 1 / sqrt(scale)
    }
    if (score_scale) {
      const double scale = score_scale(id);
      for (auto& x : w) x.b *= scale;
    }
    for (const auto& x : w) out.sandwich = out.sandwich || x.a != x.b;
    problem.GetParameterBlocksForResidualBlock(id, &params);
    const bool touches_diag = std::any_of(params.begin(), params.end(), [&](double* p) { return diag.count(p) > 0; });
    if (touches_diag) {
      out.with_diag.push_back(id);
      out.diag_row_weight.insert(out.diag_row_weight.end(), w.begin(), w.end());
    } else {
      out.plain.push_back(id);
      out.plain_weights.push_back(std::move(w));
    }
  }
  return out;
}

// 2. The information H (and the score variance G for a sandwich) over the dense columns, the diagonal
// blocks marginalised. False when the Jacobian cannot be evaluated.
bool AccumulateInformation(ceres::Problem& problem, const WeightedBlocks& wb, const Columns& c, int threads, Eigen::MatrixXd* H,
                           Eigen::MatrixXd* G) {
  *H = Eigen::MatrixXd::Zero(c.dense, c.dense);
  if (wb.sandwich) *G = Eigen::MatrixXd::Zero(c.dense, c.dense);
  if (!wb.plain.empty()) {
    // One evaluation through the evaluation callback refreshes its caches; then block by block.
    if (!problem.EvaluateResidualBlock(wb.plain.front(), false, nullptr, nullptr, nullptr)) return false;
    AccumulateBlocks(problem, wb.plain, wb.plain_weights, c, wb.sandwich, H, wb.sandwich ? G : nullptr, threads);
  }
  if (!wb.with_diag.empty()) {
    // Blocks with a diagonal block: a CRS Jacobian, the diagonal blocks marginalised row by row.
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = c.order;
    eo.residual_blocks = wb.with_diag;
    eo.apply_loss_function = false;  // the losses enter through their expected weights
    eo.num_threads = WorkerThreads(threads);
    ceres::CRSMatrix J;
    if (!problem.Evaluate(eo, nullptr, nullptr, nullptr, &J)) return false;
    std::vector<LossWeights> rw = wb.diag_row_weight;
    if (!wb.sandwich)
      for (auto& w : rw) w.b = w.a;
    const Reduced red = ReducedInformation(J, rw, c.dense, threads);
    *H += red.S;
    if (wb.sandwich) *G += red.M.size() ? red.M : red.S;
  }
  *H = (0.5 * (*H + H->transpose())).eval();
  if (wb.sandwich) *G = (0.5 * (*G + G->transpose())).eval();
  return true;
}

// 3. The requests as columns in the dense coordinates; a request on a held block, a block these
// residuals do not touch, or a diagonal block (those are marginalised) is not valid.
Eigen::MatrixXd RequestColumns(const std::vector<MarginalRequest>& requests, const Columns& c, std::vector<char>* valid) {
  const int q = static_cast<int>(requests.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(c.dense, q);
  valid->assign(q, 1);
  for (int j = 0; j < q; ++j)
    for (const auto& [where, coef] : requests[j].terms) {
      auto it = c.offset.find(where.first);
      if (it == c.offset.end() || it->second >= c.dense) {
        (*valid)[j] = 0;
        continue;
      }
      A(it->second + where.second, j) += coef;
    }
  return A;
}

// 4. Jacobi scaling (the columns' sizes differ by 17 orders: a wall plane's m against a distortion
// coefficient) over the columns with information; columns without any are null directions on their
// own, and requests on them are not valid.
struct Scaled {
  std::vector<int> live;  // the dense columns with information
  Eigen::MatrixXd H, A, G;
};
Scaled JacobiScale(const Eigen::MatrixXd& H, const Eigen::MatrixXd& G, const Eigen::MatrixXd& A, bool sandwich, const Columns& c,
                   const MarginalOptions& o, std::vector<char>* valid, MarginalCovariance* out) {
  Scaled sc;
  std::vector<int> dead;
  for (int i = 0; i < c.dense; ++i) (H(i, i) > 0 && std::isfinite(H(i, i)) ? sc.live : dead).push_back(i);
  const int n = static_cast<int>(sc.live.size()), q = static_cast<int>(A.cols());
  Eigen::VectorXd s(n);
  sc.H.resize(n, n), sc.A.resize(n, q);
  for (int i = 0; i < n; ++i) s(i) = 1.0 / std::sqrt(H(sc.live[i], sc.live[i]));
  if (sandwich) sc.G.resize(n, n);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < n; ++k) {
      sc.H(i, k) = H(sc.live[i], sc.live[k]) * s(i) * s(k);
      if (sandwich) sc.G(i, k) = G(sc.live[i], sc.live[k]) * s(i) * s(k);
    }
    sc.A.row(i) = A.row(sc.live[i]) * s(i);
  }
  for (int i : dead) {
    out->null_directions.push_back((o.block_name ? o.block_name(c.owner[i]) : std::string("a parameter")) + " (no information)");
    for (int j = 0; j < q; ++j)
      if (A(i, j) != 0.0) (*valid)[j] = 0;
  }
  return sc;
}

// 5. The requests' covariance: a Cholesky factorisation when the scaled information is well
// conditioned (reciprocal condition > 1e-13), else an eigen decomposition whose eigenvalues below
// null_threshold of the largest are the directions the data leave free (named; requests touching
// them not valid) and the rest the determined subspace (pseudo-inverse).
Eigen::MatrixXd RequestCovariance(const Scaled& sc, bool sandwich, const Columns& c, const MarginalOptions& o, std::vector<char>* valid,
                                  MarginalCovariance* out) {
  const int n = static_cast<int>(sc.live.size()), q = static_cast<int>(sc.A.cols());
  Eigen::MatrixXd C;
  Eigen::LLT<Eigen::MatrixXd> llt(sc.H);
  if (llt.info() == Eigen::Success && llt.rcond() > 1e-13) {
    const Eigen::MatrixXd X = llt.solve(sc.A);
    C = sandwich ? Eigen::MatrixXd(X.transpose() * sc.G * X) : Eigen::MatrixXd(sc.A.transpose() * X);
    out->rank = n;
    out->method = "Cholesky of the Jacobi-scaled reduced information (" + std::to_string(n) + " parameters)" +
                  std::string(sandwich ? ", sandwich for the robust losses" : "");
    return C;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(sc.H);
  const Eigen::VectorXd& lambda = es.eigenvalues();
  const double lmax = lambda.maxCoeff();
  int null = 0;
  while (null < n && lambda(null) < o.null_threshold * lmax) ++null;
  const Eigen::MatrixXd V = es.eigenvectors();
  Eigen::MatrixXd VtA = V.transpose() * sc.A;
  if (sandwich) {
    // S^+ A on the determined subspace, then (S^+ A)^T M (S^+ A).
    Eigen::MatrixXd W = VtA.bottomRows(n - null);
    for (int k = 0; k < n - null; ++k) W.row(k) /= lambda(null + k);
    const Eigen::MatrixXd X = V.rightCols(n - null) * W;
    C = X.transpose() * sc.G * X;
  } else {
    Eigen::MatrixXd W = VtA.bottomRows(n - null);
    for (int k = 0; k < n - null; ++k) W.row(k) /= std::sqrt(lambda(null + k));
    C = W.transpose() * W;
  }
  for (int k = 0; k < null; ++k) out->null_directions.push_back(DescribeDirection(V.col(k), sc.live, c, o.block_name));
  for (int j = 0; j < q; ++j) {
    const double norm = sc.A.col(j).norm();
    if (norm > 0 && VtA.col(j).head(null).norm() > 1e-4 * norm) (*valid)[j] = 0;
  }
  out->rank = n - null;
  std::ostringstream m;
  m << "eigen decomposition of the Jacobi-scaled reduced information: rank " << out->rank << " of " << c.dense;
  out->method = m.str();
  return C;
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
  const WeightedBlocks wb = WeighBlocks(problem, residuals, o.diagonal_blocks, o.information_scale, o.score_scale);
  Eigen::MatrixXd H, G;
  if (!AccumulateInformation(problem, wb, c, o.threads, &H, &G)) {
    out.method = "the Jacobian could not be evaluated";
    return out;
  }
  std::vector<char> valid;
  const Eigen::MatrixXd A = RequestColumns(requests, c, &valid);
  const Scaled sc = JacobiScale(H, G, A, wb.sandwich, c, o, &valid, &out);
  out.size = c.dense;
  Eigen::MatrixXd C = RequestCovariance(sc, wb.sandwich, c, o, &valid, &out);
  C = (0.5 * (C + C.transpose())).eval();  // the sandwich's products are symmetric only to rounding
  for (int j = 0; j < q; ++j) {
    out.determined[j] = valid[j];
    if (!valid[j]) continue;
    for (int k = 0; k < q; ++k)
      if (valid[k]) out.covariance(j, k) = C(j, k);
  }
  return out;
}

}  // namespace rigcal
