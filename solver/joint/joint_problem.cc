#include "solver/joint/joint_problem.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <glog/logging.h>

#include "io/error.h"
#include "io/parallel.h"
#include "residuals/cost_functions.h"
#include "residuals/depth_residual.h"
#include "residuals/statistics.h"

namespace rigcal {

const char* ResidualKindName(ResidualKind k) {
  switch (k) {
    case ResidualKind::kLeft: return "left corners";
    case ResidualKind::kRight: return "right corners";
    case ResidualKind::kIr: return "ir corners";
    case ResidualKind::kBoardDepth: return "board depth";
    case ResidualKind::kWallDepth: return "wall depth";
  }
  return "";
}

namespace {

// A robust loss never acts within this many sigmas of the noise: a Cauchy loss at 1 sigma takes half
// the weight off ordinary residuals, which costs efficiency and makes the covariance (which sees the
// loss's curvature, not the scatter it causes) too large (pinhole-stereo at 1 px: predicted sigma of
// cy 1.6x the spread over 20 realizations with a 1 px Cauchy scale).
constexpr double kMinLossSigmas = 3.0;

ceres::LossFunction* MakeLoss(const LossOptions& o, double sigma) {
  // The scale is given in the residual's unit; residuals are divided by sigma.
  const double s = std::max(o.scale / sigma, kMinLossSigmas);
  switch (o.type) {
    case LossType::kNone: return nullptr;
    case LossType::kHuber: return new ceres::HuberLoss(s);
    case LossType::kCauchy: return new ceres::CauchyLoss(s);
  }
  return nullptr;
}

// w (a - 2 b + c) * scale: D's second difference between three neighbouring nodes. Its null space is
// D's mean and linear (and bilinear) shape, which it leaves to the data (docs/joint.md, "Priors").
struct SecondDifference {
  SecondDifference(double w, const double* scale) : w(w), scale(scale) {}
  template <typename T>
  bool operator()(const T* a, const T* b, const T* c, T* r) const {
    r[0] = (a[0] - T(2.0) * b[0] + c[0]) * T(w * *scale);
    return true;
  }
  double w;
  const double* scale;
};

// w (b - a) * scale: D's first difference between two neighbouring nodes, for D held flat (Holds::d_flat):
// its null space is D's mean alone.
// SetFlatD's first differences: this many times a typical node's information each.
constexpr double kFlatStiffness = 1000.0;

struct FirstDifference {
  FirstDifference(double w, const double* scale) : w(w), scale(scale) {}
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    r[0] = (b[0] - a[0]) * T(w * *scale);
    return true;
  }
  double w;
  const double* scale;
};

// D's low-order modes (least-squares coefficients of 1, x, y, x y over the data nodes) held near
// their value when the prior was set: only for modes the data leave free.
class ModePrior : public ceres::CostFunction {
 public:
  ModePrior(std::vector<Eigen::RowVectorXd> rows, std::vector<double> c0, double w) : rows_(std::move(rows)), c0_(std::move(c0)), w_(w) {
    set_num_residuals(static_cast<int>(rows_.size()));
    for (int i = 0; i < rows_.front().size(); ++i) mutable_parameter_block_sizes()->push_back(1);
  }
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    const int n = static_cast<int>(rows_.front().size());
    for (size_t m = 0; m < rows_.size(); ++m) {
      double c = 0;
      for (int i = 0; i < n; ++i) c += rows_[m](i) * p[i][0];
      r[m] = (c - c0_[m]) * w_;
    }
    if (J)
      for (int i = 0; i < n; ++i)
        if (J[i])
          for (size_t m = 0; m < rows_.size(); ++m) J[i][m] = rows_[m](i) * w_;
    return true;
  }

 private:
  std::vector<Eigen::RowVectorXd> rows_;
  std::vector<double> c0_;
  double w_;
};

}  // namespace

// Losses shared between residuals of (about) the same sigma: one object per 1% sigma bin. They are
// wrappers, so that a new noise scale of the type can reset them without touching the residuals.
class JointProblem::LossBank {
 public:
  explicit LossBank(LossOptions o) : o_(o) {}
  ceres::LossFunction* Get(double sigma) {
    if (o_.type == LossType::kNone) return nullptr;
    const int bin = static_cast<int>(std::lround(std::log(sigma) * 100));
    auto it = bank_.find(bin);
    if (it != bank_.end()) return it->second.get();
    auto* l = new ceres::LossFunctionWrapper(MakeLoss(o_, std::exp(bin / 100.0) * scale_), ceres::TAKE_OWNERSHIP);
    bank_[bin].reset(l);
    return l;
  }
  void Rescale(double scale) {
    scale_ = scale;
    for (auto& [bin, l] : bank_) l->Reset(MakeLoss(o_, std::exp(bin / 100.0) * scale_), ceres::TAKE_OWNERSHIP);
  }

 private:
  LossOptions o_;
  double scale_ = 1.0;
  std::map<int, std::unique_ptr<ceres::LossFunctionWrapper>> bank_;
};

JointProblem::JointProblem(const CalibrationInput& in, const JointOptions& o, JointBlocks* b, std::vector<DepthSample> samples)
    : in_(in), o_(o), b_(b), samples_(std::move(samples)) {
  for (const LossOptions& l : {o.corner_loss, o.corner_loss, o.corner_loss, o.board_depth_loss, o.wall_depth_loss})
    losses_.push_back(std::make_unique<LossBank>(l));
  // Depth of frames left out (JointOptions::exclude), and of board frames none of whose corners remain
  // (their pose would rest on the depth alone, which leaves it three directions free).
  if (!o_.exclude.empty()) {
    auto excluded = [&](const char* type, const std::string& stem) { return o_.exclude.count({type, stem}) > 0; };
    std::set<std::string> with_corners;
    for (const auto& ob : in_.corners) {
      const char* type = ob.camera == "left" ? "left corners" : ob.camera == "right" ? "right corners" : "ir corners";
      if (b_->StemIndex(ob.stem) >= 0 && b_->intr.count(ob.camera) && !excluded(type, ob.stem)) with_corners.insert(ob.stem);
    }
    samples_.erase(std::remove_if(samples_.begin(), samples_.end(),
                                  [&](const DepthSample& d) {
                                    if (d.wall) return excluded("wall depth", b_->wall_stems[d.frame]);
                                    const std::string& stem = b_->stems[d.frame];
                                    return excluded("board depth", stem) || !with_corners.count(stem);
                                  }),
                   samples_.end());
  }
}

JointProblem::~JointProblem() = default;

void JointProblem::BuildProblem() {
  ceres::Problem::Options popts;
  popts.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  if (b_->has_depth && !samples_.empty()) {
    std::vector<Eigen::Vector2i> pixels;
    std::vector<char> used(static_cast<size_t>(b_->dmap.width) * b_->dmap.height, 0);
    for (const auto& s : samples_) used[static_cast<size_t>(s.v) * b_->dmap.width + s.u] = 1;
    for (int v = 0; v < b_->dmap.height; ++v)
      for (int u = 0; u < b_->dmap.width; ++u)
        if (used[static_cast<size_t>(v) * b_->dmap.width + u]) pixels.emplace_back(u, v);
    std::vector<BoardPlaneBlocks> boards;
    for (const auto& stem : b_->stems) {
      const PoseBlocks& p = b_->left_board.at(stem);
      boards.push_back({b_->ir_left.q(), b_->ir_left.t(), p.q(), p.t()});
    }
    cache_ = std::make_unique<DepthGeometryCache>(b_->models.at("ir"), b_->intr.at("ir").data(), b_->shift, pixels,
                                                  boards, o_.threads);
    popts.evaluation_callback = cache_.get();
  }
  problem_ = std::make_unique<ceres::Problem>(popts);
  // One info per corner and per depth row: reserved, so that 3.25 M rows are not copied through a
  // doubling vector (its transient second copy was 0.16 GB of a per-pixel-D run's peak).
  size_t corners = 0;
  for (const CornerObservation& c : in_.corners) corners += c.points.size();
  infos_.reserve(corners + samples_.size());
  AddCornerResiduals();
  AddDepthResiduals();
  // The rows hold what the samples said; the caller keeps its own copy for a rebuild (frames left out).
  std::vector<DepthSample>().swap(samples_);
  AddDRegularisation();
  using PoseManifold = ceres::ProductManifold<ceres::QuaternionManifold, ceres::EuclideanManifold<3>>;
  for (PoseBlocks* p : {&b_->right_left, &b_->ir_left})
    if (problem_->HasParameterBlock(p->data())) problem_->SetManifold(p->data(), new PoseManifold);
  for (auto& [stem, p] : b_->left_board)
    if (problem_->HasParameterBlock(p.data())) problem_->SetManifold(p.data(), new PoseManifold);
  if (infos_.empty()) throw Error("the joint problem has no residuals (no corners with a board pose)");
}

void JointProblem::AddCornerResiduals() {
  const std::vector<Eigen::Vector3d> X = in_.spec.board.Corners();
  for (const auto& ob : in_.corners) {
    const int frame = b_->StemIndex(ob.stem);
    if (frame < 0 || !b_->intr.count(ob.camera)) continue;
    PoseBlocks& pose = b_->left_board.at(ob.stem);
    double* intr = b_->intr.at(ob.camera).data();
    const ResidualKind kind = ob.camera == "left" ? ResidualKind::kLeft : ob.camera == "right" ? ResidualKind::kRight : ResidualKind::kIr;
    if (o_.exclude.count({ResidualKindName(kind), ob.stem})) continue;
    const int k = static_cast<int>(kind);
    PoseBlocks* rig = ob.camera == "right" ? &b_->right_left : &b_->ir_left;
    for (size_t i = 0; i < ob.points.size(); ++i) {
      ceres::CostFunction* cf = DispatchModel(b_->models.at(ob.camera), [&](auto m) -> ceres::CostFunction* {
        using Model = decltype(m);
        if (kind == ResidualKind::kLeft) return LeftCornerResidual<Model>::Create(X[ob.ids[i]], ob.points[i], o_.corner_sigma_px, &inv_noise_scale_[k]);
        return RigCornerResidual<Model>::Create(X[ob.ids[i]], ob.points[i], o_.corner_sigma_px, &inv_noise_scale_[k]);
      });
      ceres::LossFunction* loss = losses_[k]->Get(o_.corner_sigma_px);
      const ceres::ResidualBlockId id =
          kind == ResidualKind::kLeft
              ? problem_->AddResidualBlock(cf, loss, intr, pose.data())
              : problem_->AddResidualBlock(cf, loss, intr, rig->data(), pose.data());
      ResidualInfo info;
      info.id = id, info.kind = kind, info.frame = frame, info.sigma = o_.corner_sigma_px, info.where = ob.points[i];
      infos_.push_back(info);
      blocks_.push_back(id);
    }
  }
}

void JointProblem::AddDepthResiduals() {
  if (!cache_) return;
  const DepthModel& model = *b_->depth_model;
  const DepthMeasurement& meas = in_.spec.depth;
  const int n_model = static_cast<int>(b_->depth_params.size());
  DepthMapBlocks& dmap = b_->dmap;
  std::vector<double> node_info(dmap.nodes.size(), 0.0);
  // Rows are grouped into one block per frame and D cell: they share the plane and the D nodes, so
  // that a block is one dense Jacobian and one Schur update.
  auto key = [&](const DepthSample& s) -> long {
    const long cell = std::min(s.v / dmap.cell, dmap.ny - 2) * static_cast<long>(dmap.nx) + std::min(s.u / dmap.cell, dmap.nx - 2);
    return ((static_cast<long>(s.wall) * 100000 + s.frame) << 32) + cell;
  };
  // Sorted by (key, index): the samples' order within a block, as a stable sort would keep it. The
  // keys are computed once (a comparison computing both keys was 1.4% of the per-pixel D run).
  std::vector<std::pair<long, int>> keyed(samples_.size());
  for (size_t i = 0; i < keyed.size(); ++i) keyed[i] = {key(samples_[i]), static_cast<int>(i)};
  std::sort(keyed.begin(), keyed.end());
  std::vector<int> order(keyed.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = keyed[i].second;
  int skipped = 0;
  for (size_t first = 0; first < order.size();) {
    size_t last = first;
    while (last < order.size() && keyed[last].first == keyed[first].first) ++last;
    const DepthSample& s0 = samples_[order[first]];
    const ResidualKind kind = s0.wall ? ResidualKind::kWallDepth : ResidualKind::kBoardDepth;
    const int k = static_cast<int>(kind);
    DepthBlockSetup setup;
    setup.rays = &cache_->rays();
    setup.planes = s0.wall ? nullptr : &cache_->planes();
    setup.frame = s0.frame;
    setup.model = &model;
    setup.gauge = &b_->gauge;
    setup.inv_scale = &inv_noise_scale_[k];
    setup.apply_loss = &apply_row_losses_;
    // The block's D blocks: the union of its rows' nodes with a weight (and their details).
    std::vector<double*> d_blocks;
    std::vector<DepthRow> rows;
    std::vector<const DepthSample*> row_samples;
    std::vector<double> z_starts;
    for (size_t i = first; i < last; ++i) {
      const DepthSample& s = samples_[order[i]];
      const int pixel = cache_->Find(s.u, s.v);
      if (pixel < 0 || !cache_->rays().valid[pixel]) continue;
      DepthRow row;
      row.pixel = pixel;
      row.measured = static_cast<float>(s.measured);
      row.inv_sigma = static_cast<float>(1.0 / (meas.encoding == DepthEncoding::kKinectDisparity
                                                    ? o_.disparity_sigma
                                                    : o_.depth_sigma_mm + o_.depth_sigma_mm_at_1m * (s.measured / 1000.0) * (s.measured / 1000.0)));
      row.loss = losses_[k]->Get(1.0 / row.inv_sigma);
      if (model.HasPattern()) {
        double* blocks[5];
        double weights[5];
        int n = dmap.Blocks(s.u, s.v, blocks, weights);
        // The per-pixel detail is no parameter of the solve: it is read by the row and estimated
        // between solves (solver/joint/joint_detail.h).
        if (dmap.detail) row.d_fixed = blocks[--n];
        for (int j = 0; j < n; ++j) {
          auto it = std::find(d_blocks.begin(), d_blocks.end(), blocks[j]);
          if (it == d_blocks.end()) d_blocks.push_back(blocks[j]), it = d_blocks.end() - 1;
          const size_t slot = it - d_blocks.begin();
          if (slot >= 5) continue;  // cannot happen: a cell's four nodes
          row.d_weight[slot] = static_cast<float>(weights[j]);
        }
      }
      rows.push_back(row);
      row_samples.push_back(&s);
    }
    setup.num_d = static_cast<int>(d_blocks.size());
    std::vector<double*> params = {b_->intr.at("ir").data(), b_->shift, b_->depth_params.data()};
    params.insert(params.end(), d_blocks.begin(), d_blocks.end());
    if (s0.wall) params.push_back(b_->wall_m.at(b_->wall_stems[s0.frame]).data());
    else params.insert(params.end(), {b_->ir_left.data(), b_->left_board.at(b_->stems[s0.frame]).data()});
    // Rows without a prediction at the start are left out (a ray that misses its plane, a model
    // without a root there).
    DepthResidualBlock probe(setup, rows, n_model);
    std::vector<DepthRow> kept;
    std::vector<const DepthSample*> kept_samples;
    std::vector<double> dm_dd_kept;
    for (size_t r = 0; r < rows.size(); ++r) {
      double z_plane, m_pred, dm_dd, d = rows[r].d_fixed ? *rows[r].d_fixed : 0.0;
      for (int j = 0; j < setup.num_d; ++j) d += rows[r].d_weight[j] * *d_blocks[j];
      if (!probe.Predict(params.data(), static_cast<int>(r), &z_plane, &m_pred) ||
          !model.Measured(b_->gauge, b_->depth_params.data(), d, z_plane, &m_pred, nullptr, &dm_dd, nullptr)) {
        ++skipped;
        continue;
      }
      kept.push_back(rows[r]);
      kept_samples.push_back(row_samples[r]);
      dm_dd_kept.push_back(dm_dd);
    }
    first = last;
    if (kept.empty()) continue;
    const ceres::ResidualBlockId id = problem_->AddResidualBlock(new DepthResidualBlock(setup, kept, n_model), nullptr, params);
    blocks_.push_back(id);
    for (size_t r = 0; r < kept.size(); ++r) {
      const DepthSample& s = *kept_samples[r];
      ResidualInfo info;
      info.id = id, info.kind = kind, info.frame = s.frame, info.sigma = 1.0 / kept[r].inv_sigma;
      info.where = Eigen::Vector2d(s.u, s.v);
      info.z_mm = s.measured;
      if (meas.encoding == DepthEncoding::kKinectDisparity) {
        double z;
        info.z_mm = model.Corrected(b_->gauge, b_->depth_params.data(), 0.0, s.measured, &z) ? z : NAN;
      }
      infos_.push_back(info);
      // Each node's information about D from the data (for the regularisation's size).
      const double g2 = dm_dd_kept[r] * dm_dd_kept[r] * kept[r].inv_sigma * kept[r].inv_sigma;
      for (int j = 0; j < setup.num_d; ++j) {
        const double w = kept[r].d_weight[j];
        if (w == 0.0) continue;
        const double* blk = d_blocks[j];
        node_info[blk - dmap.nodes.data()] += w * w * g2;
      }
    }
  }
  if (skipped > 0) LOG(INFO) << "joint: " << skipped << " depth samples have no prediction at the start; left out";
  std::vector<double> infos;
  for (size_t i = 0; i < node_info.size(); ++i)
    if (node_info[i] > 0) data_nodes_.push_back(static_cast<int>(i)), infos.push_back(node_info[i]);
  node_information_ = infos.empty() ? 0.0 : Median(infos);
  if (dmap.detail) {
    std::vector<char> has(dmap.fine.size(), 0);
    for (const ResidualInfo& i : infos_)
      if (i.kind == ResidualKind::kWallDepth) has[static_cast<size_t>(i.where.y()) * dmap.width + static_cast<size_t>(i.where.x())] = 1;
    detail_pixels_ = static_cast<int>(std::count(has.begin(), has.end(), 1));
  }
  const int board = Count(ResidualKind::kBoardDepth), wall = Count(ResidualKind::kWallDepth);
  LOG(INFO) << "joint: " << board << " board and " << wall << " wall depth residuals in " << blocks_.size() << " residual blocks";
}

void JointProblem::AddDRegularisation() {
  if (!b_->has_depth || !b_->depth_model->HasPattern() || o_.d_regularisation <= 0 || node_information_ <= 0) return;
  DepthMapBlocks& m = b_->dmap;
  const double w = std::sqrt(o_.d_regularisation * node_information_);
  auto in = [&](int i, int j) { return i >= 0 && j >= 0 && i < m.nx && j < m.ny && problem_->HasParameterBlock(&m.nodes[j * m.nx + i]); };
  for (int j = 0; j < m.ny; ++j)
    for (int i = 0; i < m.nx; ++i) {
      if (in(i - 1, j) && in(i, j) && in(i + 1, j))
        regularisers_.push_back(problem_->AddResidualBlock(
            new ceres::AutoDiffCostFunction<SecondDifference, 1, 1, 1, 1>(new SecondDifference(w, &reg_inv_scale_)), nullptr,
            &m.nodes[j * m.nx + i - 1], &m.nodes[j * m.nx + i], &m.nodes[j * m.nx + i + 1]));
      if (in(i, j - 1) && in(i, j) && in(i, j + 1))
        regularisers_.push_back(problem_->AddResidualBlock(
            new ceres::AutoDiffCostFunction<SecondDifference, 1, 1, 1, 1>(new SecondDifference(w, &reg_inv_scale_)), nullptr,
            &m.nodes[(j - 1) * m.nx + i], &m.nodes[j * m.nx + i], &m.nodes[(j + 1) * m.nx + i]));
    }
}

void JointProblem::SetModePriors(const std::vector<int>& modes) {
  for (auto id : mode_priors_) problem_->RemoveResidualBlock(id);
  mode_priors_.clear();
  if (modes.empty() || data_nodes_.size() < 8) return;
  DepthMapBlocks& m = b_->dmap;
  const int n = static_cast<int>(data_nodes_.size());
  Eigen::MatrixXd B(n, 4);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d p = m.NodePosition(data_nodes_[i]);
    B.row(i) << 1.0, p.x(), p.y(), p.x() * p.y();
  }
  const Eigen::MatrixXd P = (B.transpose() * B).ldlt().solve(B.transpose());  // coefficients = P nodes
  std::vector<Eigen::RowVectorXd> rows;
  std::vector<double> c0;
  std::vector<double*> blocks;
  for (int i = 0; i < n; ++i) blocks.push_back(&m.nodes[data_nodes_[i]]);
  for (int mode : modes) {
    rows.push_back(P.row(mode));
    double c = 0;
    for (int i = 0; i < n; ++i) c += P(mode, i) * *blocks[i];
    c0.push_back(c);
  }
  // As strong as the data of all nodes together would be on a mode: it holds the mode in place.
  const double w = std::sqrt(node_information_ * n);
  mode_priors_.push_back(problem_->AddResidualBlock(new ModePrior(rows, c0, w), nullptr, blocks));
}

void JointProblem::SetFlatD(bool flat) {
  for (auto id : flat_priors_) problem_->RemoveResidualBlock(id);
  flat_priors_.clear();
  if (!flat || !b_->has_depth || !b_->depth_model->HasPattern() || node_information_ <= 0) return;
  DepthMapBlocks& m = b_->dmap;
  // A thousand times a typical node's information per difference: the nodes move as one.
  const double w = std::sqrt(kFlatStiffness * node_information_);
  auto in = [&](int i, int j) { return i >= 0 && j >= 0 && i < m.nx && j < m.ny && problem_->HasParameterBlock(&m.nodes[j * m.nx + i]); };
  for (int j = 0; j < m.ny; ++j)
    for (int i = 0; i < m.nx; ++i) {
      if (!in(i, j)) continue;
      for (const auto& [di, dj] : {std::make_pair(1, 0), std::make_pair(0, 1)})
        if (in(i + di, j + dj))
          flat_priors_.push_back(problem_->AddResidualBlock(
              new ceres::AutoDiffCostFunction<FirstDifference, 1, 1, 1>(new FirstDifference(w, &reg_inv_scale_)), nullptr,
              &m.nodes[j * m.nx + i], &m.nodes[(j + dj) * m.nx + i + di]));
    }
}

void JointProblem::SetHolds(const Holds& h) {
  holds_ = h;
  ceres::Problem& p = *problem_;
  auto set = [&](double* block, bool hold) {
    if (!p.HasParameterBlock(block)) return;
    if (hold) p.SetParameterBlockConstant(block);
    else p.SetParameterBlockVariable(block);
  };
  const auto& named = h.blocks;
  for (auto& [name, v] : b_->intr) {
    // "<camera>_distortion": the distortion coefficients held, the projection's fx fy cx cy free.
    const bool distortion = named.count(name + "_distortion") > 0 && !named.count(name);
    std::vector<int> fixed;
    for (int i = 4; distortion && i < static_cast<int>(v.size()); ++i) fixed.push_back(i);
    if (p.HasParameterBlock(v.data())) p.SetManifold(v.data(), fixed.empty() ? nullptr : new ceres::SubsetManifold(v.size(), fixed));
    set(v.data(), named.count(name) > 0);
  }
  set(b_->right_left.data(), named.count("T_left_right") > 0);
  set(b_->ir_left.data(), named.count("T_left_ir") > 0);
  for (auto& [stem, pose] : b_->left_board) set(pose.data(), named.count("board_poses") > 0);
  for (auto& [stem, m] : b_->wall_m) set(m.data(), named.count("wall_planes") > 0);
  if (b_->has_depth) {
    if (p.HasParameterBlock(b_->shift)) {
      const bool hu = h.shift_u || named.count("shift") || named.count("shift_u");
      const bool hv = h.shift_v || named.count("shift") || named.count("shift_v");
      p.SetManifold(b_->shift, hu != hv ? new ceres::SubsetManifold(2, {hu ? 0 : 1}) : nullptr);
      set(b_->shift, hu && hv);
    }
    double* dp = b_->depth_params.data();
    if (p.HasParameterBlock(dp)) {
      std::set<int> held(h.depth_params.begin(), h.depth_params.end());
      for (int i : b_->depth_model->AlwaysHeld(b_->gauge.encoding)) held.insert(i);
      const int n = static_cast<int>(b_->depth_params.size());
      const bool all = named.count("W") || static_cast<int>(held.size()) >= n;
      p.SetManifold(dp, !all && !held.empty() ? new ceres::SubsetManifold(n, std::vector<int>(held.begin(), held.end())) : nullptr);
      set(dp, all);
    }
    for (double& d : b_->dmap.nodes) set(&d, named.count("D") > 0);
    SetModePriors(named.count("D") ? std::vector<int>() : h.d_modes);
    SetFlatD(h.d_flat && !named.count("D"));
  }
}

ceres::Solver::Options JointProblem::SolverOptions() const {
  ceres::Solver::Options so;
  so.max_num_iterations = o_.max_iterations;
  so.num_threads = WorkerThreads(o_.threads);
  so.function_tolerance = 1e-10;
  so.parameter_tolerance = 1e-10;
  so.gradient_tolerance = 1e-12;
  // The reduced system is dense whenever walls are in it (a wall's residuals reach every D node): a
  // dense Schur complement then beats the sparse one (default scenario: 0.22 against 0.50 s of linear
  // solver per iteration, docs/benchmarks.md), up to a size where dense storage stops paying.
  int reduced = 0;
  {
    std::vector<double*> all;
    problem_->GetParameterBlocks(&all);
    for (double* p : all)
      if (!problem_->IsParameterBlockConstant(p)) reduced += problem_->ParameterBlockTangentSize(p);
  }
  so.linear_solver_type = reduced <= 4000 ? ceres::DENSE_SCHUR : ceres::SPARSE_SCHUR;
  so.minimizer_progress_to_stdout = false;
  so.logging_type = ceres::SILENT;
  // The Schur complement's e-blocks: each board pose (every residual touches at most one), leaving the
  // reduced system of the grid, intrinsics, extrinsics and planes.
  std::vector<double*> all;
  problem_->GetParameterBlocks(&all);
  std::set<const double*> poses, nodes;
  for (auto& [stem, pose] : b_->left_board) poses.insert(pose.data());
  for (double& d : b_->dmap.nodes) nodes.insert(&d);
  // Board poses only: eliminating a wall's plane would couple every pair of the D nodes its rows reach
  // (1.6 M products per wall and iteration); kept in the reduced system, a wall adds 3 values to it
  // and its blocks only their own few products.
  const std::set<const double*>& e_blocks = poses;
  // Ceres orders a group's blocks by their address (a std::set<double*>), and that order is the
  // order of the sums in the Schur complement. So a group holds only blocks of one array whose
  // address order is fixed (the poses by stem, D's nodes by pixel), and every other block
  // has a group of its own in the order it was added: the same arithmetic in every process, whatever
  // its heap did before (docs/studies.md, "Shards"). In the reduced system D's nodes come first,
  // so that a sparse factorisation eliminates them before the blocks every residual touches.
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  int next_group = 3;
  for (double* p : all) {
    if (e_blocks.count(p)) ordering->AddElementToGroup(p, 0);
    else if (nodes.count(p)) ordering->AddElementToGroup(p, 1);
    else if (poses.count(p)) ordering->AddElementToGroup(p, 2);
    else ordering->AddElementToGroup(p, next_group++);
  }
  so.linear_solver_ordering = ordering;
  return so;
}

std::vector<ceres::ResidualBlockId> JointProblem::DataResidualIds() const { return blocks_; }

std::vector<ceres::ResidualBlockId> JointProblem::SmoothnessIds() const {
  std::vector<ceres::ResidualBlockId> ids = regularisers_;
  ids.insert(ids.end(), flat_priors_.begin(), flat_priors_.end());
  return ids;
}

JointProblem::DHoldPriors JointProblem::DPriors() const {
  DHoldPriors d;
  d.modes = mode_priors_, d.flat = flat_priors_;
  // The weights SetModePriors and SetFlatD give them.
  if (node_information_ > 0) {
    d.mode_sigma = 1.0 / std::sqrt(node_information_ * static_cast<double>(data_nodes_.size()));
    d.flat_sigma = 1.0 / (std::sqrt(kFlatStiffness * node_information_) * reg_inv_scale_);
  }
  return d;
}

std::vector<ceres::ResidualBlockId> JointProblem::RegulariserIds() const {
  std::vector<ceres::ResidualBlockId> ids = SmoothnessIds();
  ids.insert(ids.end(), mode_priors_.begin(), mode_priors_.end());
  return ids;
}

std::vector<double> JointProblem::Residuals() {
  ceres::Problem::EvaluateOptions eo;
  eo.apply_loss_function = false;
  eo.num_threads = WorkerThreads(o_.threads);
  eo.residual_blocks = DataResidualIds();
  std::vector<double> r;
  RawResiduals raw(this);
  // Runs the evaluation callback: caches fresh.
  if (problem_->Evaluate(eo, nullptr, &r, nullptr, nullptr)) return r;
  // Some block has no value here (frame judging evaluates the board depth at the corners-only poses,
  // where a plane can fall behind the camera or outside the depth model's range): block by block, at
  // the same parameters, with NaN rows for the blocks that refuse, so that no row holds what a failed
  // evaluation left (Joint.RobustLossesResistOutliers' run without robust losses: two frames were
  // judged from zeros before).
  r.clear();
  int refused = 0, rows = 0;
  std::vector<double> block;
  for (ceres::ResidualBlockId id : eo.residual_blocks) {
    block.resize(problem_->GetCostFunctionForResidualBlock(id)->num_residuals());
    double cost = 0;
    if (!problem_->EvaluateResidualBlockAssumingParametersUnchanged(id, false, &cost, block.data(), nullptr))
      std::fill(block.begin(), block.end(), std::nan("")), ++refused, rows += static_cast<int>(block.size());
    r.insert(r.end(), block.begin(), block.end());
  }
  LOG(WARNING) << "joint: " << refused << " residual blocks (" << rows << " rows) have no value at the current parameters; left out of what is computed from them";
  return r;
}

bool JointProblem::Evaluable() {
  ceres::Problem::EvaluateOptions eo;
  eo.num_threads = WorkerThreads(o_.threads);
  double cost = 0;
  return problem_->Evaluate(eo, &cost, nullptr, nullptr, nullptr) && std::isfinite(cost);
}

void JointProblem::SetNoiseScale(ResidualKind kind, double scale) {
  const int k = static_cast<int>(kind);
  noise_scale_[k] = scale;
  inv_noise_scale_[k] = 1.0 / scale;
  losses_[k]->Rescale(scale);
  // The regularisers follow the depth type with the most residuals.
  const ResidualKind main = Count(ResidualKind::kWallDepth) > Count(ResidualKind::kBoardDepth) ? ResidualKind::kWallDepth
                                                                                                  : ResidualKind::kBoardDepth;
  reg_inv_scale_ = inv_noise_scale_[static_cast<int>(main)];
}

int JointProblem::Count(ResidualKind k) const {
  int n = 0;
  for (const auto& i : infos_) n += i.kind == k;
  return n;
}

cv::Mat1b JointProblem::EstimatedDPixels() const {
  const DepthMapBlocks& m = b_->dmap;
  cv::Mat1b has(m.height, m.width, uchar(0));
  if (!b_->has_depth || !b_->depth_model->HasPattern()) return has;
  DepthMapBlocks& mm = const_cast<DepthMapBlocks&>(m);
  for (int v = 0; v < m.height; ++v)
    for (int u = 0; u < m.width; ++u) {
      double* blocks[5];
      double w[5];
      const int n = mm.Blocks(u, v, blocks, w);
      bool any = false;
      for (int k = 0; k < n && !any; ++k) any = w[k] > 0 && problem_->HasParameterBlock(blocks[k]);
      has(v, u) = any ? 1 : 0;
    }
  return has;
}

int JointProblem::NumDParameters() const {
  int n = 0;
  for (const double& d : b_->dmap.nodes) n += problem_->HasParameterBlock(const_cast<double*>(&d));
  return n + detail_pixels_;
}

}  // namespace rigcal
