#include "solver/joint.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <memory>
#include <sstream>

#include <ceres/ceres.h>
#include <glog/logging.h>

#include "io/calibration_file.h"
#include "io/depth_rays.h"
#include "io/error.h"
#include "io/parallel.h"
#include "residuals/cost_functions.h"
#include "residuals/geometry.h"
#include "residuals/rigid.h"
#include "solver/depth_ray_cache.h"

namespace rigcal {

bool ParseLoss(const std::string& name, LossType* type) {
  if (name == "none") *type = LossType::kNone;
  else if (name == "huber") *type = LossType::kHuber;
  else if (name == "cauchy") *type = LossType::kCauchy;
  else return false;
  return true;
}

const char* LossName(LossType type) {
  return type == LossType::kNone ? "none" : type == LossType::kHuber ? "huber" : "cauchy";
}

namespace {
const std::set<std::string> kHoldable = {"left", "right", "ir", "T_left_right", "T_left_ir", "shift", "shift_v",
                                         "W", "D", "board_poses", "wall_planes"};
}

std::set<std::string> ParseHoldList(const std::string& list) {
  std::set<std::string> hold;
  std::stringstream s(list);
  std::string item;
  while (std::getline(s, item, ','))
    if (!item.empty() && item != "none") hold.insert(item);
  return hold;
}

std::string JointOptions::Validate() const {
  for (const LossOptions* l : {&corner_loss, &board_depth_loss, &wall_depth_loss})
    if (!(l->scale > 0)) return "loss scales must be positive";
  if (!(corner_sigma_px > 0) || !(depth_sigma_mm >= 0) || !(depth_sigma_mm_at_1m >= 0) ||
      !(depth_sigma_mm + depth_sigma_mm_at_1m > 0))
    return "noise sigmas must be positive";
  if (depth_step_px < 1) return "depth_step_px must be >= 1";
  if (d_cell_px < 1) return "d_cell_px must be >= 1";
  if (max_iterations < 0) return "max_iterations must be >= 0";
  if (d_prior_mm < 0 || w_prior < 0) return "prior sigmas must be >= 0 (0 = off)";
  for (const auto& h : hold)
    if (!kHoldable.count(h)) return "unknown block to hold: '" + h + "'";
  return "";
}

namespace {

// The parameter blocks, owned here so that pointers stay put.
struct Blocks {
  std::map<std::string, std::vector<double>> intr;  // per camera
  PoseBlocks right_left, ir_left;                   // T_right_left, T_ir_left
  std::map<std::string, PoseBlocks> left_board;     // T_left_board per stem
  std::map<std::string, Eigen::Vector3d> wall_m;    // m = n / d per wall stem
  double shift[2] = {0, 0};
  double w[2] = {0, 0};                             // see DepthGauge
  std::vector<double> D;                            // per depth pixel, or per grid node (row major)
  int width = 0, height = 0;                        // depth image
  int cell = 1, nx = 0, ny = 0;                     // D grid: node (i, j) at pixel (i cell, j cell)
  // D at a pixel and the nodes it uses (one for cell 1, four for a grid).
  int Nodes(int u, int v, double** nodes, GridWeights* g) {
    if (cell == 1) {
      nodes[0] = &D[v * width + u];
      return 1;
    }
    const int i = u / cell, j = v / cell;
    const double a = static_cast<double>(u) / cell - i, c = static_cast<double>(v) / cell - j;
    nodes[0] = &D[j * nx + i], nodes[1] = &D[j * nx + i + 1], nodes[2] = &D[(j + 1) * nx + i], nodes[3] = &D[(j + 1) * nx + i + 1];
    g->w[0] = (1 - a) * (1 - c), g->w[1] = a * (1 - c), g->w[2] = (1 - a) * c, g->w[3] = a * c;
    return 4;
  }
  double At(int u, int v) {
    double* n[4];
    GridWeights g;
    if (Nodes(u, v, n, &g) == 1) return *n[0];
    return g.w[0] * *n[0] + g.w[1] * *n[1] + g.w[2] * *n[2] + g.w[3] * *n[3];
  }
};

enum class ResidualKind { kLeft, kRight, kIr, kBoardDepth, kWallDepth };
const char* KindName(ResidualKind k) {
  switch (k) {
    case ResidualKind::kLeft: return "left corners";
    case ResidualKind::kRight: return "right corners";
    case ResidualKind::kIr: return "ir corners";
    case ResidualKind::kBoardDepth: return "board depth";
    case ResidualKind::kWallDepth: return "wall depth";
  }
  return "";
}

struct ResidualInfo {
  ceres::ResidualBlockId id;
  ResidualKind kind;
  int stem;       // index into stems
  double sigma;   // to turn the weighted residual back into px or mm
  Eigen::Vector2d observed = Eigen::Vector2d::Zero();  // corners: the observed pixel
};

ceres::LossFunction* MakeLoss(const LossOptions& o, double sigma) {
  // The scale is given in the residual's unit; residuals are divided by sigma.
  const double s = o.scale / sigma;
  switch (o.type) {
    case LossType::kNone: return nullptr;
    case LossType::kHuber: return new ceres::HuberLoss(s);
    case LossType::kCauchy: return new ceres::CauchyLoss(s);
  }
  return nullptr;
}

// Losses shared between residuals of (about) the same sigma: one object per 1% sigma bin. They are
// wrappers, so that a new noise scale of the type can reset them without touching the residuals.
class LossBank {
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
  // The residuals of this type are now divided by sigma * scale: the loss scale (px or mm) follows.
  void Rescale(double scale) {
    scale_ = scale;
    for (auto& [bin, l] : bank_) l->Reset(MakeLoss(o_, std::exp(bin / 100.0) * scale_), ceres::TAKE_OWNERSHIP);
  }

 private:
  LossOptions o_;
  double scale_ = 1.0;
  std::map<int, std::unique_ptr<ceres::LossFunctionWrapper>> bank_;
};

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

std::vector<double> Stddevs(const Eigen::MatrixXd& C) {
  std::vector<double> s;
  for (int i = 0; i < C.rows(); ++i) s.push_back(std::sqrt(std::max(0.0, C(i, i))));
  return s;
}

}  // namespace

JointResult RunJoint(const CalibrationInput& in, const StagedResult& init, const JointOptions& o) {
  const std::string problem_text = o.Validate();
  if (!problem_text.empty()) throw Error("joint options: " + problem_text);
  const auto t0 = std::chrono::steady_clock::now();
  JointResult res;
  const BoardSpec& board = in.spec.board;
  const RigCalibration& c0 = init.calib;
  const bool has_right = c0.Has("right"), has_ir = c0.Has("ir"), has_depth = c0.depth.has_value() && has_ir;

  Blocks b;
  for (const auto& [name, cam] : c0.cameras) b.intr[name] = cam.params;
  if (has_right) b.right_left = PoseBlocks::FromMatrix(InverseTransform(*c0.T_left_right));
  if (has_ir) b.ir_left = PoseBlocks::FromMatrix(InverseTransform(*c0.T_left_ir));

  // Board poses: from the left camera where it saw the board, else through the staged extrinsics.
  std::vector<std::string> stems;
  for (const auto& ob : in.corners)
    if (std::find(stems.begin(), stems.end(), ob.stem) == stems.end()) stems.push_back(ob.stem);
  std::sort(stems.begin(), stems.end());
  for (const auto& stem : stems) {
    auto it = init.T_left_board.find(stem);
    Eigen::Matrix4d T;
    bool ok = it != init.T_left_board.end();
    if (ok) T = it->second;
    for (const char* cam : {"right", "ir"}) {
      if (ok || !c0.Has(cam)) continue;
      const CornerObservation* ob = in.Find(cam, stem);
      if (!ob) continue;
      Eigen::Matrix4d T_cam_board;
      if (!BoardPoseFromCorners(c0.cameras.at(cam), board, ob->points, &T_cam_board)) continue;
      T = (std::string(cam) == "right" ? *c0.T_left_right : *c0.T_left_ir) * T_cam_board;
      ok = true;
    }
    if (ok) b.left_board[stem] = PoseBlocks::FromMatrix(T);
    else res.log.push_back("board " + stem + ": no pose from any camera's corners; its observations are left out");
  }

  ceres::Problem::Options popts;
  popts.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  std::unique_ptr<DepthRayCache> cache;
  DepthGauge gauge;
  std::vector<ResidualInfo> infos;
  std::vector<std::pair<ResidualKind, const double*>> unused;
  LossBank corner_losses[3] = {LossBank(o.corner_loss), LossBank(o.corner_loss), LossBank(o.corner_loss)};
  LossBank board_losses(o.board_depth_loss), wall_losses(o.wall_depth_loss);
  // Noise scale per residual type (left, right, ir corners, board depth, wall depth): residuals are
  // divided by sigma * scale; the scales are estimated from the residuals after a first solve.
  double noise_scale[5] = {1, 1, 1, 1, 1};
  double inv_noise_scale[5] = {1, 1, 1, 1, 1};
  auto stem_index = [&](const std::string& s) { return static_cast<int>(std::lower_bound(stems.begin(), stems.end(), s) - stems.begin()); };

  // Depth: which pixels, with which measurement, for which frame.
  struct DepthSample {
    int pixel;  // cache index
    double z_mm;
    int frame;  // stem index (board) or wall index
    bool wall;
  };
  std::vector<DepthSample> samples;
  std::vector<std::string> wall_stems;
  if (has_depth) {
    const DepthCalibration& d0 = *c0.depth;
    const Camera& ir0 = c0.cameras.at("ir");
    b.shift[0] = d0.shift_u_px;
    b.shift[1] = d0.shift_v_px;
    cv::Size size(ir0.width, ir0.height);
    if (!in.board_depth.empty()) size = in.board_depth.front().second.size();
    else if (!in.wall_depth.empty()) size = in.wall_depth.front().second.size();
    b.width = size.width;
    b.height = size.height;
    // D in the solve's gauge: f(Z_ref) D with f_ref = 1, i.e. millimetres at Z_ref.
    const double f_ref0 = DepthMagnitude(d0.W, gauge.z_ref_mm);
    b.cell = o.d_cell_px;
    b.nx = b.cell == 1 ? size.width : (size.width - 1) / b.cell + 2;
    b.ny = b.cell == 1 ? size.height : (size.height - 1) / b.cell + 2;
    b.D.assign(static_cast<size_t>(b.nx) * b.ny, 0.0);
    if (std::abs(f_ref0) > 1e-9) {
      // f(Z) = f_ref0 (1 + (W1/f_ref0)(Z - Zr) + (W2/f_ref0)(Z^2 - Zr^2)) exactly, since W0 drops out.
      b.w[0] = d0.W[1] * 1e3 / f_ref0;  // per metre (see DepthGauge)
      b.w[1] = d0.W[2] * 1e6 / f_ref0;
      for (int j = 0; j < b.ny; ++j)
        for (int i = 0; i < b.nx; ++i)
          b.D[j * b.nx + i] = f_ref0 * d0.D(std::min(i * b.cell, size.width - 1), std::min(j * b.cell, size.height - 1));
    }
    // Pixels: every step-th depth pixel with a measurement in some frame.
    std::vector<char> used(static_cast<size_t>(size.area()), 0);
    std::vector<Eigen::Vector2i> pixels;
    // The starting rays of every depth pixel, once for all frames (selection and wall starts only;
    // the solve's rays and Jacobians live in the DepthRayCache).
    const cv::Mat3d rays0 = DepthRayMap(ir0, size, b.shift[0], b.shift[1], o.threads);
    // Board frames: pixels whose ray meets the board inside its outline (inset), from the staged pose.
    const double margin = init.depth && std::isfinite(init.depth->board_margin_mm) ? init.depth->board_margin_mm : 0.0;
    const Eigen::Matrix4d T_ir_left0 = b.ir_left.ToMatrix();
    struct Candidate {
      int u, v;
      double z;
      int frame;
      bool wall;
    };
    std::vector<Candidate> cands;
    for (const auto& [stem, raw] : in.board_depth) {
      auto it = b.left_board.find(stem);
      if (it == b.left_board.end() || raw.size() != size) continue;
      const Eigen::Matrix4d T_board_ir = InverseTransform(T_ir_left0 * it->second.ToMatrix());
      const Eigen::Matrix3d R = T_board_ir.topLeftCorner<3, 3>();
      const Eigen::Vector3d org = T_board_ir.topRightCorner<3, 1>();
      const double z_mid = T_board_ir.inverse()(2, 3);
      const double inset_mm = o.board_edge_inset_px * z_mid / ir0.fx();
      for (int v = 0; v < size.height; v += o.depth_step_px) {
        for (int u = 0; u < size.width; u += o.depth_step_px) {
          const cv::Vec3d& ray = rays0(v, u);
          if (raw(v, u) == 0 || std::isnan(ray[0])) continue;
          const Eigen::Vector3d d = R * Eigen::Vector3d(ray[0], ray[1], 1.0);
          const double t = -org.z() / d.z();
          const double x = org.x() + t * d.x(), y = org.y() + t * d.y();
          if (!(t > 0) || x < board.MinX() - margin + inset_mm || x > board.MaxX() + margin - inset_mm ||
              y < board.MinY() - margin + inset_mm || y > board.MaxY() + margin - inset_mm)
            continue;
          cands.push_back({u, v, raw(v, u) * in.spec.depth_unit_mm, stem_index(stem), false});
        }
      }
    }
    for (const auto& [stem, raw] : in.wall_depth) {
      if (raw.size() != size) continue;
      // Initial plane: a fit to the points corrected by the initial depth model.
      std::vector<Eigen::Vector3d> pts;
      for (int v = 2; v < size.height; v += 5)
        for (int u = 2; u < size.width; u += 5) {
          const cv::Vec3d& ray = rays0(v, u);
          if (raw(v, u) == 0 || std::isnan(ray[0])) continue;
          const double z = CorrectDepth(d0.W, raw(v, u) * in.spec.depth_unit_mm, d0.D(u, v));
          pts.push_back(z * Eigen::Vector3d(ray[0], ray[1], 1.0));
        }
      Plane plane;
      if (!FitPlane(pts, &plane, 4.0) || !(plane.d > 0)) {
        res.log.push_back("wall " + stem + ": no initial plane; left out");
        continue;
      }
      const int wi = static_cast<int>(wall_stems.size());
      wall_stems.push_back(stem);
      b.wall_m[stem] = plane.n / plane.d;
      for (int v = 0; v < size.height; v += o.depth_step_px)
        for (int u = 0; u < size.width; u += o.depth_step_px)
          if (raw(v, u) != 0) cands.push_back({u, v, raw(v, u) * in.spec.depth_unit_mm, wi, true});
    }
    for (const auto& c : cands) used[c.v * size.width + c.u] = 1;
    for (int v = 0; v < size.height; ++v)
      for (int u = 0; u < size.width; ++u)
        if (used[v * size.width + u]) pixels.emplace_back(u, v);
    cache = std::make_unique<DepthRayCache>(b.intr.at("ir").data(), b.shift, pixels, o.threads);
    for (const auto& c : cands) {
      const int idx = cache->Find(c.u, c.v);
      if (idx >= 0 && cache->rays().valid[idx]) samples.push_back({idx, c.z, c.frame, c.wall});
    }
    popts.evaluation_callback = cache.get();
  }

  ceres::Problem problem(popts);
  // Corners.
  const std::vector<Eigen::Vector3d> X = board.Corners();
  for (const auto& ob : in.corners) {
    auto pose = b.left_board.find(ob.stem);
    if (pose == b.left_board.end() || !c0.Has(ob.camera)) continue;
    double* intr = b.intr.at(ob.camera).data();
    const CameraModelType model = c0.cameras.at(ob.camera).model;
    const ResidualKind kind = ob.camera == "left" ? ResidualKind::kLeft : ob.camera == "right" ? ResidualKind::kRight : ResidualKind::kIr;
    PoseBlocks* rig = ob.camera == "right" ? &b.right_left : &b.ir_left;
    for (size_t i = 0; i < ob.points.size(); ++i) {
      ceres::CostFunction* cf = DispatchModel(model, [&](auto m) -> ceres::CostFunction* {
        using Model = decltype(m);
        const double* inv = &inv_noise_scale[static_cast<int>(kind)];
        if (kind == ResidualKind::kLeft) return LeftCornerResidual<Model>::Create(X[ob.ids[i]], ob.points[i], o.corner_sigma_px, inv);
        return RigCornerResidual<Model>::Create(X[ob.ids[i]], ob.points[i], o.corner_sigma_px, inv);
      });
      ceres::ResidualBlockId id;
      if (kind == ResidualKind::kLeft)
        id = problem.AddResidualBlock(cf, corner_losses[static_cast<int>(kind)].Get(o.corner_sigma_px), intr, pose->second.q_wxyz,
                                      pose->second.t_mm);
      else
        id = problem.AddResidualBlock(cf, corner_losses[static_cast<int>(kind)].Get(o.corner_sigma_px), intr, rig->q_wxyz, rig->t_mm,
                                      pose->second.q_wxyz, pose->second.t_mm);
      infos.push_back({id, kind, stem_index(ob.stem), o.corner_sigma_px, ob.points[i]});
    }
  }
  // Depth.
  for (const DepthSample& s : samples) {
    const double sigma = o.depth_sigma_mm + o.depth_sigma_mm_at_1m * (s.z_mm / 1000.0) * (s.z_mm / 1000.0);
    const Eigen::Vector2i& p = cache->rays().pixels[s.pixel];
    double* d[4] = {nullptr, nullptr, nullptr, nullptr};
    GridWeights gw{{1, 0, 0, 0}};
    const bool grid = b.Nodes(p.x(), p.y(), d, &gw) == 4;
    double* ir = b.intr.at("ir").data();
    const DepthRays* rays = &cache->rays();
    ceres::ResidualBlockId id;
    const ResidualKind kind = s.wall ? ResidualKind::kWallDepth : ResidualKind::kBoardDepth;
    const DepthObservation obs{rays, s.pixel, s.z_mm, 1.0 / sigma, gauge, &inv_noise_scale[static_cast<int>(kind)]};
    if (s.wall) {
      double* m = b.wall_m[wall_stems[s.frame]].data();
      ceres::LossFunction* loss = wall_losses.Get(sigma);
      id = grid ? problem.AddResidualBlock(WallDepthGridResidual::Create(obs, gw), loss, ir, b.shift, b.w, d[0], d[1], d[2], d[3], m)
                : problem.AddResidualBlock(WallDepthResidual::Create(obs), loss, ir, b.shift, b.w, d[0], m);
    } else {
      PoseBlocks& pose = b.left_board.at(stems[s.frame]);
      ceres::LossFunction* loss = board_losses.Get(sigma);
      id = grid ? problem.AddResidualBlock(BoardDepthGridResidual::Create(obs, gw), loss, ir, b.shift, b.w, d[0], d[1], d[2], d[3],
                                           b.ir_left.q_wxyz, b.ir_left.t_mm, pose.q_wxyz, pose.t_mm)
                : problem.AddResidualBlock(BoardDepthResidual::Create(obs), loss, ir, b.shift, b.w, d[0], b.ir_left.q_wxyz,
                                           b.ir_left.t_mm, pose.q_wxyz, pose.t_mm);
    }
    infos.push_back({id, kind, s.frame, sigma});
  }
  res.depth_residuals = static_cast<int>(samples.size());
  if (has_depth && o.d_prior_mm > 0)
    for (double& d : b.D)
      if (problem.HasParameterBlock(&d)) problem.AddResidualBlock(PriorResidual<1>::Create(&d, o.d_prior_mm), nullptr, &d);
  if (has_depth && o.w_prior > 0 && problem.HasParameterBlock(b.w)) {
    const double zero[2] = {0.0, 0.0};
    problem.AddResidualBlock(PriorResidual<2>::Create(zero, o.w_prior), nullptr, b.w);
  }

  // Manifolds and held blocks.
  auto quat = [&](double* q) {
    if (problem.HasParameterBlock(q)) problem.SetManifold(q, new ceres::QuaternionManifold);
  };
  quat(b.right_left.q_wxyz);
  quat(b.ir_left.q_wxyz);
  for (auto& [stem, p] : b.left_board) quat(p.q_wxyz);
  auto hold = [&](double* block) {
    if (problem.HasParameterBlock(block)) problem.SetParameterBlockConstant(block);
  };
  for (const char* cam : {"left", "right", "ir"})
    if (o.hold.count(cam) && b.intr.count(cam)) hold(b.intr[cam].data());
  if (o.hold.count("T_left_right")) hold(b.right_left.q_wxyz), hold(b.right_left.t_mm);
  if (o.hold.count("T_left_ir")) hold(b.ir_left.q_wxyz), hold(b.ir_left.t_mm);
  if (o.hold.count("board_poses"))
    for (auto& [stem, p] : b.left_board) hold(p.q_wxyz), hold(p.t_mm);
  if (o.hold.count("wall_planes"))
    for (auto& [stem, m] : b.wall_m) hold(m.data());
  if (problem.HasParameterBlock(b.shift)) {
    if (o.hold.count("shift")) hold(b.shift);
    else if (o.hold.count("shift_v")) problem.SetManifold(b.shift, new ceres::SubsetManifold(2, {1}));
  }
  if (o.hold.count("W")) hold(b.w);
  int d_blocks = 0;
  for (double& d : b.D) {
    if (!problem.HasParameterBlock(&d)) continue;
    ++d_blocks;
    if (o.hold.count("D")) problem.SetParameterBlockConstant(&d);
  }
  res.d_parameters = d_blocks;
  res.d_cell_px = b.cell;
  if (problem.NumResidualBlocks() == 0) throw Error("the joint problem has no residuals (no corners with a board pose)");

  // The weighted residuals of every block in `infos` order, without the loss (rays refreshed first).
  auto evaluate = [&]() {
    if (cache) cache->Update();
    ceres::Problem::EvaluateOptions eo;
    eo.apply_loss_function = false;
    eo.num_threads = WorkerThreads(o.threads);
    for (const auto& info : infos) eo.residual_blocks.push_back(info.id);
    std::vector<double> r;
    problem.Evaluate(eo, nullptr, &r, nullptr, nullptr);
    return r;
  };
  // Residual statistics in px / mm (weighted residuals times sigma, without the loss).
  auto stats = [&]() {
    const std::vector<double> r = evaluate();
    std::map<ResidualKind, std::vector<double>> by_kind;
    std::map<ResidualKind, std::map<int, std::pair<double, int>>> by_frame;
    std::map<ResidualKind, std::map<int, double>> sum_frame;
    res.corner_residuals.clear();
    size_t k = 0;
    for (const auto& info : infos) {
      const int dim = info.kind == ResidualKind::kBoardDepth || info.kind == ResidualKind::kWallDepth ? 1 : 2;
      double sq = 0;
      const double unit = info.sigma * noise_scale[static_cast<int>(info.kind)];  // back to px or mm
      for (int j = 0; j < dim; ++j) sq += std::pow(r[k + j] * unit, 2);
      k += dim;
      by_kind[info.kind].push_back(std::sqrt(sq));
      auto& f = by_frame[info.kind][info.stem];
      f.first += sq, f.second += 1;
      if (dim == 1) sum_frame[info.kind][info.stem] += r[k - 1] * unit;
      if (dim == 2) {
        const char* cam = info.kind == ResidualKind::kLeft ? "left" : info.kind == ResidualKind::kRight ? "right" : "ir";
        res.corner_residuals[cam].emplace_back(info.observed, Eigen::Vector2d(r[k - 2], r[k - 1]) * unit);
      }
    }
    std::vector<ResidualStats> out;
    res.frame_rms.clear();
    res.frame_mean.clear();
    for (auto& [kind, v] : by_kind) {
      ResidualStats s;
      s.name = KindName(kind);
      s.unit = kind == ResidualKind::kBoardDepth || kind == ResidualKind::kWallDepth ? "mm" : "px";
      s.count = static_cast<int>(v.size());
      double sq = 0;
      for (double x : v) sq += x * x;
      s.rms = std::sqrt(sq / v.size());
      s.max_abs = *std::max_element(v.begin(), v.end());
      s.median_abs = Median(v);
      out.push_back(s);
      for (const auto& [frame, acc] : by_frame[kind]) {
        const std::string name = kind == ResidualKind::kWallDepth ? wall_stems[frame] : stems[frame];
        res.frame_rms[s.name][name] = std::sqrt(acc.first / acc.second);
        if (s.unit == "mm") res.frame_mean[s.name][name] = sum_frame[kind][frame] / acc.second;
      }
    }
    return out;
  };
  res.before = stats();
  res.setup_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  ceres::Solver::Options so;
  so.max_num_iterations = o.max_iterations;
  so.num_threads = WorkerThreads(o.threads);
  so.function_tolerance = 1e-10;
  so.parameter_tolerance = 1e-10;
  so.gradient_tolerance = 1e-12;
  // Schur elimination: the per-pixel D blocks first (each depth residual has exactly one), which
  // leaves a small dense system of intrinsics, extrinsics, poses, planes, shift and W.
  // With a D grid (four nodes per residual) Ceres picks the e-blocks itself (board pose and wall
  // plane blocks) and the D nodes join the sparse reduced system.
  auto* ordering = new ceres::ParameterBlockOrdering;
  int e_blocks = 0;
  if (b.cell == 1)
    for (double& d : b.D)
      if (problem.HasParameterBlock(&d) && !problem.IsParameterBlockConstant(&d)) ordering->AddElementToGroup(&d, 0), ++e_blocks;
  std::vector<double*> all;
  problem.GetParameterBlocks(&all);
  for (double* p : all)
    if (!ordering->IsMember(p)) ordering->AddElementToGroup(p, e_blocks > 0 ? 1 : 0);
  if (e_blocks > 0) {
    so.linear_solver_type = ceres::DENSE_SCHUR;
    so.linear_solver_ordering.reset(ordering);
  } else {
    delete ordering;
    so.linear_solver_type = ceres::SPARSE_SCHUR;
  }
  so.minimizer_progress_to_stdout = false;
  so.logging_type = ceres::SILENT;
  struct Progress : ceres::IterationCallback {
    ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
      LOG(INFO) << "joint: iteration " << s.iteration << " cost " << s.cost << " step " << (s.step_is_successful ? "ok" : "rejected")
                << " (" << std::fixed << std::setprecision(2) << s.iteration_time_in_seconds << " s)";
      return ceres::SOLVER_CONTINUE;
    }
  } progress;
  so.callbacks.push_back(&progress);
  LOG(INFO) << "joint: " << problem.NumParameterBlocks() << " parameter blocks (" << d_blocks << " D values), "
            << problem.NumResidualBlocks() << " residual blocks (" << samples.size() << " depth)";
  ceres::Solver::Summary summary;
  const auto ts = std::chrono::steady_clock::now();
  ceres::Solve(so, &problem, &summary);
  if (o.estimate_noise && summary.IsSolutionUsable()) {
    // The noise of each residual type from the residuals themselves (1.4826 MAD of the normalised
    // residuals, robust to outliers), then a second solve with those weights: the weights, and with
    // them the covariance, follow the data rather than a guessed sigma.
    const std::vector<double> r = evaluate();
    std::vector<std::vector<double>> by_kind(5);
    size_t k = 0;
    for (const auto& info : infos) {
      const int dim = info.kind == ResidualKind::kBoardDepth || info.kind == ResidualKind::kWallDepth ? 1 : 2;
      for (int j = 0; j < dim; ++j) by_kind[static_cast<int>(info.kind)].push_back(std::abs(r[k + j]));
      k += dim;
    }
    for (int kind = 0; kind < 5; ++kind) {
      if (by_kind[kind].size() < 20) continue;
      const double factor = 1.4826 * Median(by_kind[kind]);
      if (!(factor > 0) || !std::isfinite(factor)) continue;
      noise_scale[kind] *= factor;
      inv_noise_scale[kind] = 1.0 / noise_scale[kind];
      if (kind < 3) corner_losses[kind].Rescale(noise_scale[kind]);
      if (kind == 3) board_losses.Rescale(noise_scale[kind]);
      if (kind == 4) wall_losses.Rescale(noise_scale[kind]);
      const double base = kind < 3 ? o.corner_sigma_px : 1.0;
      std::ostringstream msg;
      msg << "noise of " << KindName(static_cast<ResidualKind>(kind)) << ": " << std::setprecision(3)
          << (kind < 3 ? base * noise_scale[kind] : noise_scale[kind])
          << (kind < 3 ? " px (estimated)" : " x the depth noise model (estimated)");
      res.noise.push_back(msg.str());
      LOG(INFO) << "joint: " << msg.str();
    }
    ceres::Solver::Summary second;
    ceres::Solve(so, &problem, &second);
    summary.iterations.insert(summary.iterations.end(), second.iterations.begin() + 1, second.iterations.end());
    summary.termination_type = second.termination_type;
    summary.message = second.message;
    summary.final_cost = second.final_cost;
    res.full_report = summary.FullReport() + "\n--- second solve, weights from the estimated noise ---\n" + second.FullReport();
  }
  res.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - ts).count();
  res.brief_report = summary.BriefReport();
  if (res.full_report.empty()) res.full_report = summary.FullReport();
  res.iterations = static_cast<int>(summary.iterations.size()) - 1;
  res.converged = summary.termination_type == ceres::CONVERGENCE;
  std::ostringstream ls;
  ls << ceres::LinearSolverTypeToString(summary.linear_solver_type_used) << ", Schur structure "
     << summary.schur_structure_used << ", elimination group sizes";
  for (int g : summary.linear_solver_ordering_used) ls << " " << g;
  res.linear_solver = ls.str();
  LOG(INFO) << "joint: " << res.brief_report;
  LOG(INFO) << "joint: linear solver " << res.linear_solver;
  if (summary.termination_type == ceres::FAILURE || summary.termination_type == ceres::USER_FAILURE)
    throw Error("joint refinement failed: " + summary.message);
  res.after = stats();

  // Back into a calibration.
  RigCalibration& c = res.calib;
  c = c0;
  for (auto& [name, cam] : c.cameras) cam.params = b.intr.at(name);
  if (has_right) c.T_left_right = InverseTransform(b.right_left.ToMatrix());
  if (has_ir) c.T_left_ir = InverseTransform(b.ir_left.ToMatrix());
  for (const auto& [stem, p] : b.left_board) res.T_left_board[stem] = p.ToMatrix();
  for (const auto& [stem, m] : b.wall_m) {
    const double d = 1.0 / m.norm();
    res.wall_planes[stem] = Eigen::Vector4d(m.x() * d, m.y() * d, m.z() * d, d);
  }
  if (has_depth) {
    DepthCalibration& d = *c.depth;
    d.shift_u_px = b.shift[0];
    d.shift_v_px = b.shift[1];
    // f(Z) = 1 + w0 (Z - Zr) / 1 m + w1 (Z^2 - Zr^2) / 1 m^2 as W0 + W1 Z + W2 Z^2 (Z in mm), then
    // the RMS-1 gauge of D.
    const double w1 = b.w[0] * 1e-3, w2 = b.w[1] * 1e-6;
    double W[3] = {1.0 - w1 * gauge.z_ref_mm - w2 * gauge.z_ref_mm * gauge.z_ref_mm, w1, w2};
    cv::Mat1f D(b.height, b.width, 0.0f);
    cv::Mat1b has(b.height, b.width, uchar(0));
    for (int v = 0; v < b.height; ++v)
      for (int u = 0; u < b.width; ++u) {
        D(v, u) = static_cast<float>(b.At(u, v));
        double* n[4];
        GridWeights g;
        const int k = b.Nodes(u, v, n, &g);
        bool any = false;
        for (int i = 0; i < k; ++i) any = any || problem.HasParameterBlock(n[i]);
        has(v, u) = any ? 1 : 0;
      }
    const double rms = std::sqrt(cv::mean(D.mul(D), cv::countNonZero(has) ? has : cv::noArray())[0]);
    double scale = rms > 0 ? 1.0 / rms : 1.0;
    if (cv::mean(D)[0] * scale < 0) scale = -scale;
    D *= scale;
    for (double& wi : W) wi /= scale;
    d.distortion_map = D;
    for (int i = 0; i < 3; ++i) d.W[i] = W[i];
  }
  c.provenance["method"] = "joint (rigcal, Ceres)";
  c.provenance["source"] = in.source;

  // Uncertainty of intrinsics, extrinsics, shift and W (ceres::Covariance; D marginalised by it).
  if (o.covariance) {
    const auto tc = std::chrono::steady_clock::now();
    if (cache) cache->Update();
    ceres::Covariance::Options co;
    co.num_threads = WorkerThreads(o.threads);
    co.algorithm_type = ceres::SPARSE_QR;
    ceres::Covariance cov(co);
    std::vector<std::pair<const double*, const double*>> want;
    std::vector<std::pair<std::string, double*>> blocks;
    for (auto& [name, v] : b.intr) blocks.emplace_back(name, v.data());
    if (has_right) blocks.emplace_back("T_left_right", b.right_left.t_mm), blocks.emplace_back("T_left_right", b.right_left.q_wxyz);
    if (has_ir) blocks.emplace_back("T_left_ir", b.ir_left.t_mm), blocks.emplace_back("T_left_ir", b.ir_left.q_wxyz);
    if (has_depth) blocks.emplace_back("depth", b.shift), blocks.emplace_back("W", b.w);
    for (auto& [name, p] : blocks)
      if (problem.HasParameterBlock(p) && !problem.IsParameterBlockConstant(p)) want.emplace_back(p, p);
    const bool ok = !want.empty() && cov.Compute(want, &problem);
    res.covariance_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - tc).count();
    if (!ok) {
      res.log.push_back("covariance: ceres::Covariance could not compute it (rank-deficient Jacobian: some parameter is not "
                        "determined by the data); no uncertainties written");
      for (auto& [name, p] : blocks) c.uncertainty[name] = {{}, {}, false, "rank-deficient: not determined by the data"};
    } else {
      auto get = [&](double* p, int n) {
        Eigen::MatrixXd C(n, n);
        cov.GetCovarianceBlock(p, p, C.data());
        return Stddevs(C);
      };
      for (auto& [name, v] : b.intr) {
        if (!problem.HasParameterBlock(v.data()) || problem.IsParameterBlockConstant(v.data())) continue;
        Uncertainty u;
        u.names = c.cameras.at(name).model == CameraModelType::kFisheye
                      ? std::vector<std::string>{"fx", "fy", "cx", "cy", "k1", "k2", "k3", "k4"}
                      : std::vector<std::string>{"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
        u.stddev = get(v.data(), static_cast<int>(v.size()));
        u.note = "1 sigma, px and unitless, from ceres::Covariance at the solution";
        c.uncertainty[name] = u;
      }
      // Transforms: translation (mm) and rotation (deg; QuaternionManifold's tangent is half the
      // rotation vector) of the solved direction T_cam_left.
      auto transform = [&](const std::string& key, PoseBlocks& pose, const std::string& dir) {
        if (!problem.HasParameterBlock(pose.t_mm) || problem.IsParameterBlockConstant(pose.t_mm)) return;
        Uncertainty u{{"tx", "ty", "tz"}, get(pose.t_mm, 3), true, "1 sigma of " + dir + ": translation mm, rotation deg"};
        Eigen::Matrix3d Cr;
        if (problem.HasParameterBlock(pose.q_wxyz) && !problem.IsParameterBlockConstant(pose.q_wxyz) &&
            cov.GetCovarianceBlockInTangentSpace(pose.q_wxyz, pose.q_wxyz, Cr.data())) {
          for (int i = 0; i < 3; ++i) {
            u.names.push_back(std::string("r") + "xyz"[i]);
            u.stddev.push_back(2.0 * std::sqrt(std::max(0.0, Cr(i, i))) * 180.0 / M_PI);
          }
        }
        c.uncertainty[key] = u;
      };
      if (has_right) transform("T_left_right", b.right_left, "T_right_left");
      if (has_ir) transform("T_left_ir", b.ir_left, "T_ir_left");
      if (has_depth && problem.HasParameterBlock(b.shift) && !problem.IsParameterBlockConstant(b.shift)) {
        Uncertainty u{{"shift_u", "shift_v"}, get(b.shift, 2), true, "1 sigma, px (shift_v held: 0)"};
        // A shift whose sigma exceeds half a pixel is not determined by these frames.
        if (u.stddev[0] > 0.5) {
          u.determined = false;
          u.note = "shift_u sigma above 0.5 px: too few tilted boards or walls to determine the shift";
        }
        c.uncertainty["depth"] = u;
      }
      if (has_depth && problem.HasParameterBlock(b.w) && !problem.IsParameterBlockConstant(b.w)) {
        // W as written: W = [1 - w0 Zr - w1 Zr^2, w0, w1] / scale, with the scale of D's normalisation.
        Eigen::Matrix2d Cw;
        cov.GetCovarianceBlock(b.w, b.w, Cw.data());
        const double zr = gauge.z_ref_mm;
        const double scale = c.depth->W[1] != 0 ? b.w[0] * 1e-3 / c.depth->W[1] : 1.0;
        Eigen::Matrix<double, 3, 2> J;
        J << -zr * 1e-3, -zr * zr * 1e-6, 1e-3, 0, 0, 1e-6;
        J /= scale;
        c.uncertainty["W"] = {{"W0", "W1", "W2"}, Stddevs(J * Cw * J.transpose()), true,
                              "1 sigma with D fixed in shape: only f(Z) D is determined (gauge f(2 m) held during the solve)"};
      }
    }
  }
  Table1Row row;
  row.model = has_right ? CameraModelName(c.cameras.at("right").model) : CameraModelName(c.cameras.at("left").model);
  for (const auto& s : res.after) {
    if (s.name == "left corners" || s.name == "right corners") row.delta_lr = std::isnan(row.delta_lr) ? s.rms : std::hypot(row.delta_lr, s.rms) / std::sqrt(2.0);
    if (s.name == "ir corners") row.delta_li = s.rms;
  }
  Table1Geometry(c, in, &row);
  row.ok = true;
  res.table1.push_back(row);
  return res;
}

std::string JointReport(const JointResult& j, const StagedResult& staged, const CalibrationInput& in) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(3);
  s << "# rigcal joint calibration\n\nsource: " << in.source << "\n\n";
  s << "## Solver\n\n" << j.brief_report << "\n\nlinear solver: " << j.linear_solver << "\n\n"
    << j.iterations << " iterations (two solves: the second with weights from the estimated noise), setup " << j.setup_seconds << " s, solve " << j.solve_seconds << " s, covariance "
    << j.covariance_seconds << " s; " << j.depth_residuals << " depth residuals, " << j.d_parameters << " D values ("
    << (j.d_cell_px == 1 ? std::string("one per depth pixel") : "grid of " + std::to_string(j.d_cell_px) + " px cells, bilinear") << ")\n\n";
  if (!j.noise.empty()) {
    s << "Estimated noise (sets the weights and the uncertainties):\n\n";
    for (const auto& n : j.noise) s << "- " << n << "\n";
    s << "\n";
  }
  s << "## Residuals (px for corners, mm for depth; without the robust loss)\n\n"
    << "| residuals | count | RMS before | RMS after | median after | max after |\n|---|---|---|---|---|---|\n";
  for (const auto& a : j.after) {
    double before = NAN;
    for (const auto& b : j.before)
      if (b.name == a.name) before = b.rms;
    s << "| " << a.name << " [" << a.unit << "] | " << a.count << " | " << before << " | " << a.rms << " | " << a.median_abs
      << " | " << a.max_abs << " |\n";
  }
  s << "\n## Table 1 (pixels), staged against joint\n\n| method | stereo model | Delta_LR | Delta_LI | Delta_LRI | Delta_||y |\n|---|---|---|---|---|---|\n";
  for (const auto& r : staged.table1)
    if (r.ok) s << "| staged | " << r.model << " | " << r.delta_lr << " | " << r.delta_li << " | " << r.delta_lri << " | " << r.delta_y << " |\n";
  for (const auto& r : j.table1)
    s << "| joint | " << r.model << " | " << r.delta_lr << " | " << r.delta_li << " | " << r.delta_lri << " | " << r.delta_y << " |\n";
  s << "\nJoint Delta_LR and Delta_LI are the RMS corner residuals of left/right and of ir; staged ones are OpenCV's\n"
       "stereoCalibrate RMS. Delta_LRI and Delta_||y are computed the same way for both.\n\n";
  s << "## Calibration\n\n```\n" << DescribeCalibration(j.calib) << "```\n";
  if (!j.log.empty()) {
    s << "\n## Notes\n\n";
    for (const auto& l : j.log) s << "- " << l << "\n";
  }
  return s.str();
}

}  // namespace rigcal
