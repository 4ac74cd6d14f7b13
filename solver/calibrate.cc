#include "solver/calibrate.h"

#include <chrono>
#include <cmath>
#include <iomanip>
#include <memory>
#include <set>
#include <sstream>

#include <ceres/ceres.h>
#include <glog/logging.h>

#include "io/error.h"
#include "solver/joint/depth_samples.h"
#include "solver/joint/frame_rejection.h"
#include "solver/joint/joint_blocks.h"
#include "solver/joint/joint_detail.h"
#include "solver/joint/joint_noise.h"
#include "solver/joint/joint_problem.h"
#include "solver/uncertainty/marginal_covariance.h"

namespace rigcal {

namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Progress : ceres::IterationCallback {
  explicit Progress(std::string label) : label(std::move(label)) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    LOG(INFO) << "joint (" << label << "): iteration " << s.iteration << " cost " << s.cost << " (change " << s.cost_change
              << ") step " << (s.step_is_successful ? "ok" : "rejected") << " (" << std::fixed << std::setprecision(2)
              << s.iteration_time_in_seconds << " s)";
    return ceres::SOLVER_CONTINUE;
  }
  std::string label;
};

// `trust_region`: the radius to start from (the previous solve's last one), 0 for Ceres' default.
ceres::Solver::Summary SolveStep(JointProblem* p, const std::string& label, double trust_region = 0,
                                 double function_tolerance = 1e-10) {
  ceres::Solver::Options so = p->SolverOptions();
  so.function_tolerance = function_tolerance;
  if (trust_region > 0) so.initial_trust_region_radius = std::min(trust_region, so.max_trust_region_radius);
  Progress progress(label);
  so.callbacks.push_back(&progress);
  ceres::Solver::Summary summary;
  ceres::Solve(so, &p->problem(), &summary);
  LOG(INFO) << "joint (" << label << "): " << summary.BriefReport();
  if (summary.termination_type == ceres::FAILURE || summary.termination_type == ceres::USER_FAILURE)
    throw Error("joint refinement failed (" + label + "): " + summary.message);
  return summary;
}

// --- Names and coordinates of the parameters (docs/conventions.md, "Uncertainty") ---

// The tangent index of an ambient coordinate of a block, -1 when it is held.
int TangentIndex(JointProblem& p, const double* block, int ambient) {
  if (!p.problem().HasParameterBlock(const_cast<double*>(block)) || p.problem().IsParameterBlockConstant(const_cast<double*>(block)))
    return -1;
  const JointBlocks& b = p.blocks();
  const Holds& h = p.holds();
  std::set<int> held;
  if (block == b.shift) {
    if (h.shift_u || h.blocks.count("shift_u")) held.insert(0);
    if (h.shift_v || h.blocks.count("shift_v")) held.insert(1);
  } else if (block == b.depth_params.data()) {
    held = h.depth_params;
    for (int i : b.depth_model->AlwaysHeld(b.gauge.encoding)) held.insert(i);
  }
  if (held.count(ambient)) return -1;
  int index = 0;
  for (int i = 0; i < ambient; ++i) index += held.count(i) ? 0 : 1;
  return index;
}

// Requests for every parameter the calibration reports, in natural units: intrinsics as they are,
// transforms as translation (mm) and left-perturbation rotation vector (deg; the quaternion
// manifold's tangent is half the rotation vector), shift (px), the depth model's solve parameters,
// and the D nodes the registered-depth sigma needs.
std::vector<MarginalRequest> CalibrationRequests(JointProblem& p) {
  const JointBlocks& b = p.blocks();
  std::vector<MarginalRequest> out;
  auto add = [&](const std::string& name, const double* block, int ambient, double coef = 1.0) {
    const int t = TangentIndex(p, block, ambient);
    if (t >= 0) out.push_back({name, {{{block, t}, coef}}});
  };
  for (const auto& [cam, v] : b.intr) {
    const auto names = IntrinsicNames(b.models.at(cam));
    for (size_t i = 0; i < names.size(); ++i) add(cam + "." + names[i], v.data(), static_cast<int>(i));
  }
  // A pose block's tangent is [half the rotation vector of the left perturbation, translation].
  const double deg = 2.0 * 180.0 / M_PI;
  for (const auto& [solved, pose] : {std::make_pair(std::string("T_right_left"), &b.right_left), std::make_pair(std::string("T_ir_left"), &b.ir_left)}) {
    const auto names = TransformParameterNames(solved);
    double* block = const_cast<double*>(pose->data());
    if (!p.problem().HasParameterBlock(block) || p.problem().IsParameterBlockConstant(block)) continue;
    for (int i = 0; i < 3; ++i) out.push_back({names[i], {{{block, 3 + i}, 1.0}}});
    for (int i = 0; i < 3; ++i) out.push_back({names[3 + i], {{{block, i}, deg}}});
  }
  if (b.has_depth) {
    add("depth.shift_u", b.shift, 0);
    add("depth.shift_v", b.shift, 1);
    const auto names = b.depth_model->SolveParamNames(b.gauge.encoding);
    for (size_t i = 0; i < names.size(); ++i) add("depth_model." + names[i], b.depth_params.data(), static_cast<int>(i));
    for (int node : RegisteredDepthNodes(b)) add("D." + std::to_string(node), &b.dmap.nodes[node], 0);
  }
  return out;
}

MarginalOptions CovarianceOptions(const JointProblem& p, int threads) {
  const JointBlocks& b = p.blocks();
  MarginalOptions mo;
  mo.threads = threads;
  mo.block_name = [&b](const double* block) -> std::string {
    for (const auto& [cam, v] : b.intr)
      if (block == v.data()) return cam;
    if (block == b.right_left.data()) return "T_left_right";
    if (block == b.ir_left.data()) return "T_left_ir";
    if (block == b.shift) return "depth shift";
    if (block == b.depth_params.data()) return "depth model";
    if (!b.dmap.nodes.empty() && block >= b.dmap.nodes.data() && block < b.dmap.nodes.data() + b.dmap.nodes.size()) return "D";
    for (const auto& [stem, m] : b.wall_m)
      if (block == m.data()) return "wall planes";
    return "board poses";
  };
  return mo;
}

// The low-order modes of D (mean, x, y, x y) as functionals of the data nodes.
std::vector<MarginalRequest> DModeRequests(JointProblem& p) {
  const JointBlocks& b = p.blocks();
  const std::vector<int>& nodes = p.DataNodes();
  std::vector<MarginalRequest> out;
  if (nodes.size() < 8) return out;
  Eigen::MatrixXd B(nodes.size(), 4);
  for (size_t i = 0; i < nodes.size(); ++i) {
    const Eigen::Vector2d q = b.dmap.NodePosition(nodes[i]);
    B.row(i) << 1.0, q.x(), q.y(), q.x() * q.y();
  }
  const Eigen::MatrixXd P = (B.transpose() * B).ldlt().solve(B.transpose());
  const char* names[4] = {"D mean", "D slope in u", "D slope in v", "D saddle"};
  for (int m = 0; m < 4; ++m) {
    MarginalRequest r{names[m], {}};
    for (size_t i = 0; i < nodes.size(); ++i) {
      const int t = TangentIndex(p, &b.dmap.nodes[nodes[i]], 0);
      if (t >= 0) r.terms.push_back({{&b.dmap.nodes[nodes[i]], t}, P(m, i)});
    }
    out.push_back(r);
  }
  return out;
}

// --- Steps ---

// What the data determine: after the first solve, the data-only sigma of each parameter that may be
// free (the shift, the depth model's shape, D's low-order modes); those beyond their threshold are held
// (the shift and shape at their neutral start) or, for D's modes, kept in place by a prior.
Holds DecideHolds(JointProblem* p, const JointBlocks& start, const JointOptions& o, JointResult* res) {
  Holds h = p->holds();
  JointBlocks& b = p->mutable_blocks();
  if (!b.has_depth || !o.hold_undetermined) return h;
  struct Candidate {
    MarginalRequest request;
    double threshold;
    std::function<void()> hold;
  };
  std::vector<Candidate> cands;
  auto coordinate = [&](const std::string& name, double* block, int ambient, double threshold, std::function<void()> hold) {
    const int t = TangentIndex(*p, block, ambient);
    if (t >= 0) cands.push_back({MarginalRequest::Coordinate(name, block, t), threshold, std::move(hold)});
  };
  coordinate("shift_u", b.shift, 0, o.undetermined_shift_px, [&] { h.shift_u = true, b.shift[0] = start.shift[0]; });
  // (the start of the shift: the staged search's, or 0 for shift_v, the contract's horizontal misalignment)
  coordinate("shift_v", b.shift, 1, o.undetermined_shift_px, [&] { h.shift_v = true, b.shift[1] = start.shift[1]; });
  const auto names = b.depth_model->SolveParamNames(b.gauge.encoding);
  const auto shape = b.depth_model->ShapeParams(b.gauge.encoding);
  for (size_t i = 0; i < names.size(); ++i) {
    const bool is_shape = std::find(shape.begin(), shape.end(), static_cast<int>(i)) != shape.end();
    coordinate("depth model " + names[i], b.depth_params.data(), static_cast<int>(i),
               is_shape ? o.undetermined_shape : INFINITY, [&, i, is_shape] {
                 h.depth_params.insert(static_cast<int>(i));
                 b.depth_params[i] = is_shape ? 0.0 : start.depth_params[i];
               });
  }
  if (b.depth_model->HasPattern() && !h.blocks.count("D")) {
    const std::vector<MarginalRequest> modes = DModeRequests(*p);
    // D's modes are in the depth measurement's unit at the gauge's reference: undetermined when the
    // data know them no better than undetermined_d_mode measurements' noise there.
    const double z = b.gauge.z_ref_mm;
    const double noise = p->measurement().encoding == DepthEncoding::kKinectDisparity
                             ? o.disparity_sigma
                             : o.depth_sigma_mm + o.depth_sigma_mm_at_1m * (z / 1000) * (z / 1000);
    for (size_t m = 0; m < modes.size(); ++m)
      cands.push_back({modes[m], o.undetermined_d_mode * noise, [&, m] { h.d_modes.push_back(static_cast<int>(m)); }});
  }
  if (cands.empty()) return h;
  std::vector<MarginalRequest> reqs;
  for (const auto& c : cands) reqs.push_back(c.request);
  std::vector<ceres::ResidualBlockId> ids = p->DataResidualIds();
  const auto reg = p->RegulariserIds();
  ids.insert(ids.end(), reg.begin(), reg.end());
  JointProblem::RawResiduals raw(p);
  const MarginalCovariance cov = ComputeMarginalCovariance(p->problem(), ids, reqs, CovarianceOptions(*p, o.threads));
  for (size_t i = 0; i < cands.size(); ++i) {
    const double sigma = cov.Sigma(static_cast<int>(i));
    if (cov.determined[i] && sigma <= cands[i].threshold) continue;
    std::ostringstream s;
    s << std::setprecision(3) << cands[i].request.name << ": ";
    if (!cov.determined[i]) s << "not determined by the data (a direction they leave free)";
    else s << "the data determine it only to " << sigma << " (1 sigma), above " << cands[i].threshold;
    s << (cands[i].request.name.rfind("D ", 0) == 0 ? "; held in place by a prior" : "; held at its neutral start value");
    res->held.push_back(s.str());
    LOG(WARNING) << "joint: " << s.str();
    cands[i].hold();
  }
  return h;
}

// DecideHolds puts what it holds back at its neutral start. Far from the start the problem may have
// no value there: kinect-v1-models, linear model, realization 6 (seed 1047518) ended its first solves
// at 51 iterations, with the shift and c0, c1 undetermined; back at their start values, the second
// solve could not evaluate its first point and the run failed. Then they are held where the solution
// so far has them (`shift`, `params`: the values before DecideHolds).
void HoldAtTheSolutionWhereTheStartHasNoValue(JointProblem* p, const double shift[2], const std::vector<double>& params,
                                              JointResult* res) {
  if (p->Evaluable()) return;
  JointBlocks& b = p->mutable_blocks();
  b.shift[0] = shift[0], b.shift[1] = shift[1];
  std::copy(params.begin(), params.end(), b.depth_params.begin());  // in place: Ceres holds the pointer
  res->held.push_back("the parameters held above stay at the solution's values: at their neutral start the problem has no value");
  LOG(WARNING) << "joint: " << res->held.back();
}

void LogDetail(const std::string& when, const DetailUpdate& u, JointResult* res) {
  if (u.pixels == 0) return;
  std::ostringstream msg;
  msg << "per-pixel detail of D " << when << ": " << u.pixels << " pixels, RMS " << std::setprecision(3) << u.rms
      << " (change " << u.rms_change << ") in mm of f(2 m) D, shrunk by " << u.shrink;
  if (!u.kept) msg << ": below its own noise, not estimated (D is the grid)";
  LOG(INFO) << "joint: " << msg.str();
  res->log.push_back(msg.str());
}

// The cameras from their corners alone: the same blocks in a problem without depth residuals.
void RefineCamerasFromCorners(const CalibrationInput& in, const JointOptions& o, JointBlocks* b) {
  JointOptions co = o;
  co.max_iterations = std::max(o.max_iterations, 1);
  JointProblem corners(in, co, b, {});
  corners.BuildProblem();
  Holds h;
  h.blocks = o.hold;
  corners.SetHolds(h);
  SolveStep(&corners, "cameras from corners");
}

// The blocks' current calibration as a start (its IR camera and depth model for choosing samples).
StagedResult StartFromBlocks(const JointBlocks& b, const StagedResult& start) {
  StagedResult current = start;
  current.calib = CalibrationFromBlocks(b, start.calib, cv::Mat1b());
  return current;
}

// The staged depth steps again (shift, W, D, board margin) on the refined cameras: the staged start's
// depth model absorbed the staged cameras' errors. Returns the refreshed start for the depth samples.
StagedResult RefreshDepthStart(const CalibrationInput& in, const StagedResult& init, const JointOptions& o, JointBlocks* b,
                               JointResult* res) {
  StagedResult start = init;
  start.calib = CalibrationFromBlocks(*b, init.calib, cv::Mat1b());
  start.calib.depth = init.calib.depth;  // the blocks' depth is the staged one: keep its exact form
  start.T_left_board.clear();
  for (const auto& [stem, pose] : b->left_board) start.T_left_board[stem] = pose.ToMatrix();
  StagedOptions so;
  so.threads = o.threads;
  if (init.calib.depth) so.depth_model = init.calib.depth->model;
  DepthCalibration depth;
  std::vector<std::string> log;
  try {
    start.depth = EstimateDepthModel(in, start.calib, start.T_left_board, so, &depth, &log);
  } catch (const std::exception& e) {
    if (init.depth && init.depth->provisional)
      throw Error(std::string("the depth steps on the refined cameras failed (") + e.what() +
                  "), and the start has no depth model of its own");
    res->log.push_back(std::string("depth start on the refined cameras failed (") + e.what() + "); the staged depth start is kept");
    return init;
  }
  start.calib.depth = depth;
  SetDepthStart(in, depth, o, b);
  for (const auto& l : log) res->log.push_back("depth start on the refined cameras: " + l);
  return start;
}

// Uncertainty blocks and the covariance matrix of the calibration (docs/conventions.md,
// "Uncertainty"): NaN for parameters the data do not determine, 0 for parameters held.
void WriteUncertainty(const MarginalCovariance& cov, const JointProblem& p, const JointResult& res, RigCalibration* c) {
  const JointBlocks& b = p.blocks();
  const std::string undetermined_note =
      cov.null_directions.empty() ? "" : "the data leave free: " + [&] {
        std::string s;
        for (const auto& d : cov.null_directions) s += (s.empty() ? "[" : "; [") + d + "]";
        return s + "]";
      }();
  auto block = [&](const std::string& key, const std::string& prefix, const std::vector<std::string>& names, const std::string& note) {
    Uncertainty u;
    u.note = note;
    for (const auto& n : names) {
      u.names.push_back(n);
      const int i = cov.Find(prefix + n);
      if (i < 0) {
        u.stddev.push_back(0.0);  // held constant
        continue;
      }
      u.stddev.push_back(cov.Sigma(i));
      if (!cov.determined[i]) u.determined = false;
    }
    if (!u.determined && !undetermined_note.empty()) u.note += "; NaN: not determined (" + undetermined_note + ")";
    c->uncertainty[key] = u;
  };
  const std::string held_note = res.held.empty() ? "" : "; held as undetermined: see the report";
  for (const auto& [cam, v] : b.intr)
    block(cam, cam + ".", IntrinsicNames(b.models.at(cam)), "1 sigma, px and unitless; 0: held constant");
  if (c->Has("right")) block("T_left_right", "T_right_left.", {"tx", "ty", "tz", "rx", "ry", "rz"}, "1 sigma of T_right_left: translation mm, rotation vector deg");
  if (c->Has("ir")) block("T_left_ir", "T_ir_left.", {"tx", "ty", "tz", "rx", "ry", "rz"}, "1 sigma of T_ir_left: translation mm, rotation vector deg");
  if (b.has_depth) {
    block("depth", "depth.", {"shift_u", "shift_v"}, "1 sigma, px; 0: held constant");
    Uncertainty& u = c->uncertainty["depth"];
    const Holds& h = p.holds();
    for (int k = 0; k < 2; ++k)
      if ((k == 0 ? h.shift_u : h.shift_v)) u.stddev[k] = NAN, u.determined = false;
    if (h.shift_u || h.shift_v) u.note += "; NaN: held, the data do not determine it";
    block("depth_model", "depth_model.", b.depth_model->SolveParamNames(b.gauge.encoding),
          std::string("1 sigma of the ") + b.depth_model->Name() + " model's solve parameters (docs/joint.md, \"Gauge\")");
    Uncertainty& m = c->uncertainty["depth_model"];
    for (int i : h.depth_params) m.stddev[i] = NAN, m.determined = false;
  }
  // The joint covariance of intrinsics, extrinsics and shift, in `names` order.
  CovarianceMatrix cm;
  std::vector<int> idx;
  for (size_t i = 0; i < cov.names.size(); ++i) {
    const std::string& n = cov.names[i];
    if (n.rfind("D.", 0) == 0 || n.rfind("depth_model.", 0) == 0) continue;
    cm.names.push_back(n);
    idx.push_back(static_cast<int>(i));
  }
  cm.matrix.resize(idx.size(), idx.size());
  for (size_t a = 0; a < idx.size(); ++a)
    for (size_t k = 0; k < idx.size(); ++k) cm.matrix(a, k) = cov.covariance(idx[a], idx[k]);
  cm.note = "joint covariance at the solution (robust losses applied); transforms in the solved directions T_right_left and "
            "T_ir_left: t mm, rotation vector deg of the left perturbation R' = exp(r) R; NaN: not determined; held parameters are absent";
  c->covariance = cm;
}

// Judges every frame after a solve and leaves out those that contradict the rest (frame_rejection.h),
// rebuilding the problem from the current blocks and solving again, until nothing more is left out
// (at most 6 rounds). Returns the problem to continue with.
std::unique_ptr<JointProblem> LeaveOutContradictingFrames(const CalibrationInput& in, const JointOptions& o,
                                                          const std::vector<DepthSample>& samples,
                                                          std::unique_ptr<JointProblem> p, JointBlocks* b, JointResult* res) {
  FrameRejectionOptions ro;
  ro.keep = o.keep_frames;
  std::set<std::pair<std::string, std::string>> excluded = o.exclude;
  const std::string unit = in.spec.depth.Unit();
  for (int round = 0; round < 6; ++round) {
    const std::vector<FrameRejection> out = JudgeFrames(p.get(), excluded, ro);
    if (out.empty()) break;
    for (const FrameRejection& r : out) {
      excluded.insert({r.type, r.stem});
      LOG(WARNING) << "joint: " << r.Describe(unit);
      res->rejected.push_back(r);
    }
    JointOptions o2 = o;
    o2.exclude = excluded;
    auto next = std::make_unique<JointProblem>(in, o2, b, samples);
    next->BuildProblem();
    next->SetHolds(p->holds());
    for (int k = 0; k < kNumResidualKinds; ++k)
      next->SetNoiseScale(static_cast<ResidualKind>(k), p->NoiseScale(static_cast<ResidualKind>(k)));
    p = std::move(next);
    SolveStep(p.get(), "without " + std::to_string(excluded.size() - o.exclude.size()) + " frame types left out", 0,
              o.estimate_noise ? 1e-6 : 1e-10);
    if (o.estimate_noise) res->noise = EstimateNoise(p.get(), o.corner_sigma_px);
  }
  return p;
}

// The board pixels were chosen with the start's geometry. A depth-only start can be 50 mm and 2 deg
// off (planes through a guessed IR camera), and its masks then take background for board: a kinect-v1
// realization ended 60 mm off from there and 3 mm from the truth's masks. Chosen again with the
// solution so far (after the frames that contradict the rest are out: with them in, the first
// solution's masks were worse than the start's) when more than 1% of them change; then solved and
// the noise estimated again. Returns the problem to go on with.
std::unique_ptr<JointProblem> ChooseBoardPixelsAgain(const CalibrationInput& in, const JointOptions& o, const StagedResult& start,
                                                     std::vector<DepthSample>* samples, std::unique_ptr<JointProblem> p,
                                                     JointBlocks* b, JointResult* res, ceres::Solver::Summary* summary) {
  int changed = 0;
  if (!ChooseBoardSamplesAgain(in, StartFromBlocks(*b, start), p->options(), *b, 0.01, samples, &changed)) return p;
  LOG(INFO) << "joint: " << changed << " board depth samples changed with the first solution; chosen again and solved again";
  res->log.push_back(std::to_string(changed) + " board depth samples changed with the first solution's geometry; chosen again");
  auto next = std::make_unique<JointProblem>(in, p->options(), b, *samples);
  next->BuildProblem();
  next->SetHolds(p->holds());
  for (int k = 0; k < kNumResidualKinds; ++k)
    next->SetNoiseScale(static_cast<ResidualKind>(k), p->NoiseScale(static_cast<ResidualKind>(k)));
  res->depth_residuals = next->Count(ResidualKind::kBoardDepth) + next->Count(ResidualKind::kWallDepth);
  *summary = SolveStep(next.get(), "board pixels chosen again", 0, o.estimate_noise ? 1e-6 : 1e-10);
  if (b->dmap.detail && b->has_depth && b->depth_model->HasPattern()) LogDetail("after the board pixels were chosen again", UpdateDetail(next.get()), res);
  if (o.estimate_noise) res->noise = EstimateNoise(next.get(), o.corner_sigma_px);
  return next;
}

// --- RunJoint's steps, in order ---

// What one run of the joint hands from step to step.
struct JointRun {
  JointRun(const CalibrationInput& in, const JointOptions& o, JointResult* res) : in(in), o(o), res(res) {}
  const CalibrationInput& in;
  const JointOptions& o;
  JointResult* res;
  JointBlocks b;
  StagedResult refined;                 // the start, its depth model refreshed on the refined cameras
  std::vector<DepthSample> samples;
  JointBlocks start;                    // the blocks before the first solve (DecideHolds' neutral values)
  std::unique_ptr<JointProblem> owner;  // kept for rebuilding the problem without frames left out
  Holds holds;
  bool detail = false;                  // a per-pixel detail of D is estimated between the solves
  DetailUpdate last_detail;
  ceres::Solver::Summary summary;
  JointProblem* p() { return owner.get(); }
};

// 1. Blocks from the start; with depth, the cameras from their corners and the staged depth steps on
// them first.
void PrepareStart(const StagedResult& init, JointRun* r) {
  const CalibrationInput& in = r->in;
  r->b = BlocksFromStart(in, init, r->o, &r->res->log);
  r->refined = init;
  const bool provisional = init.depth && init.depth->provisional;
  const bool staged_depth = init.depth && (init.depth->shift_estimated || init.depth->distortion_estimated || provisional);
  if ((r->o.refine_start || provisional) && r->b.has_depth && !in.corners.empty()) {
    RefineCamerasFromCorners(in, r->o, &r->b);
    if (staged_depth) r->refined = RefreshDepthStart(in, init, r->o, &r->b, r->res);
  }
  if (provisional && (!r->refined.depth || r->refined.depth->provisional))
    throw Error("the start's depth model was left to the joint (fast start), but the depth steps on the refined cameras "
                "do not apply to this depth model or encoding; start from the staged procedure instead");
}

// 2. The depth samples and the problem, with the holds asked for and D held when there are no walls.
void BuildFirstProblem(JointRun* r) {
  JointResult& res = *r->res;
  r->samples = ChooseDepthSamples(r->in, r->refined, r->o, &r->b, &res.log);
  r->start = r->b;
  r->owner = std::make_unique<JointProblem>(r->in, r->o, &r->b, r->samples);
  JointProblem* p = r->p();
  p->BuildProblem();
  r->holds.blocks = r->o.hold;
  // Without walls, D's shape trades with the IR camera: boards at one distance (kinect-comparison, all
  // planes at 3 m) let a free D put 5-10 px into the IR focal length and 10-26 mm into f(Z) D, with
  // sigmas of 0.7 px (docs/joint.md, "Priors"). The paper estimates D from walls too; so does this.
  const JointBlocks& b = r->b;
  if (b.has_depth && b.depth_model->HasPattern() && p->Count(ResidualKind::kWallDepth) == 0 && !r->o.estimate_d_without_walls &&
      !r->holds.blocks.count("D")) {
    r->holds.blocks.insert("D");
    res.held.push_back("D: no wall frames (flat surfaces filling the depth view), and board depth alone lets D trade with the IR "
                       "camera; held at the start (estimate_d_without_walls / --d_without_walls frees it)");
    LOG(WARNING) << "joint: " << res.held.back();
  }
  p->SetHolds(r->holds);
  res.depth_residuals = p->Count(ResidualKind::kBoardDepth) + p->Count(ResidualKind::kWallDepth);
  res.d_parameters = p->NumDParameters();
  res.d_cell_px = r->o.d_cell_px;
  res.before = Summarize(*p, EvaluateResiduals(p)).stats;
  LOG(INFO) << "joint: " << p->problem().NumParameterBlocks() << " parameter blocks (" << res.d_parameters << " D values), "
            << p->problem().NumResidualBlocks() << " residual blocks (" << res.depth_residuals << " depth)";
}

void UpdateDetailAndLog(const std::string& when, JointRun* r) {
  r->last_detail = UpdateDetail(r->p());
  LogDetail(when, r->last_detail, r->res);
}

// 3. The first solve and the noise it shows. The first solve only starts the noise estimate and the
// second solve: a relative cost change of 1e-6 (0.2 of the default rig's cost of 2e5) is close
// enough; the second converges to 1e-9. A per-pixel detail of D is estimated at the start and after
// each solve (solver/joint/joint_detail.h), so that no solve, and no decision on what the data
// determine, sees D without it; the noise is that of the residuals the detail leaves. (Estimated only
// after the first solve, the grid took what it could of a fine pattern there and D's modes were held
// at that: f(Z) D 0.5 mm off at 2 m.)
void FirstSolve(JointRun* r) {
  const JointBlocks& b = r->b;
  r->detail = b.dmap.detail && b.has_depth && b.depth_model->HasPattern();
  if (r->detail) UpdateDetailAndLog("at the start", r);
  r->summary = SolveStep(r->p(), "first solve", 0, r->o.estimate_noise ? 1e-6 : 1e-10);
  if (r->detail) UpdateDetailAndLog("after the first solve", r);
  // The noise first: what the data determine is judged with sigmas in the data's own scale (with the
  // noise model's 0.1 px against 0.3 px corners, a shift known to 1.5 px looked known to 0.5 px).
  if (r->o.estimate_noise) {
    r->res->noise = EstimateNoise(r->p(), r->o.corner_sigma_px);
    for (const auto& n : r->res->noise) LOG(INFO) << "joint: " << n;
  }
}

// 4. Frames that contradict the rest left out, and the board pixels chosen again with the solution.
void JudgeFramesAndPixels(JointRun* r) {
  JointResult& res = *r->res;
  res.frames_judged = r->o.reject_frames;
  if (r->o.reject_frames) {
    r->owner = LeaveOutContradictingFrames(r->in, r->o, r->samples, std::move(r->owner), &r->b, &res);
    res.depth_residuals = r->p()->Count(ResidualKind::kBoardDepth) + r->p()->Count(ResidualKind::kWallDepth);
  }
  r->owner = ChooseBoardPixelsAgain(r->in, r->o, r->refined, &r->samples, std::move(r->owner), &r->b, &res, &r->summary);
}

// 5. What the data determine, then the second solve with the estimated noise and the holds (and a
// third after the detail of D moved), from the first solution with the first's trust region: no
// steps spent growing it again.
void SecondSolve(JointRun* r) {
  JointProblem* p = r->p();
  JointBlocks& b = r->b;
  JointResult& res = *r->res;
  const double shift_solved[2] = {b.shift[0], b.shift[1]};
  const std::vector<double> depth_params_solved = b.depth_params;
  const Holds decided = DecideHolds(p, r->start, r->o, &res);
  const Holds& holds = r->holds;
  const bool holds_changed = decided.shift_u != holds.shift_u || decided.shift_v != holds.shift_v ||
                             decided.depth_params != holds.depth_params || decided.d_modes != holds.d_modes;
  if (holds_changed) {
    p->SetHolds(decided);
    HoldAtTheSolutionWhereTheStartHasNoValue(p, shift_solved, depth_params_solved, &res);
  }
  if (!(r->o.estimate_noise || holds_changed || r->detail)) return;
  ceres::Solver::Summary& summary = r->summary;
  const double radius = summary.iterations.empty() ? 0.0 : summary.iterations.back().trust_region_radius;
  const ceres::Solver::Summary second = SolveStep(p, "second solve", radius, 1e-9);
  summary.iterations.insert(summary.iterations.end(), second.iterations.begin() + 1, second.iterations.end());
  if (r->detail) {
    UpdateDetailAndLog("after the second solve", r);
    if (r->last_detail.rms_change > 0) {
      const double r2 = second.iterations.empty() ? radius : second.iterations.back().trust_region_radius;
      const ceres::Solver::Summary third = SolveStep(p, "third solve (after the detail of D)", r2, 1e-9);
      summary.iterations.insert(summary.iterations.end(), third.iterations.begin() + 1, third.iterations.end());
    }
  }
  summary.termination_type = second.termination_type;
  summary.message = second.message;
  summary.final_cost = second.final_cost;
  res.full_report = summary.FullReport() + "\n--- second solve (estimated noise, held parameters) ---\n" + second.FullReport();
}

// 6. What the solves did: reports, iterations, convergence, the linear solver Ceres used.
void RecordSolverSummary(JointRun* r) {
  JointResult& res = *r->res;
  const ceres::Solver::Summary& summary = r->summary;
  res.d_detail_kept = r->detail && r->last_detail.pixels > 0 && r->last_detail.kept;
  res.d_parameters = r->p()->NumDParameters() - (r->detail && !res.d_detail_kept ? r->p()->NumDetailPixels() : 0);
  res.brief_report = summary.BriefReport();
  if (res.full_report.empty()) res.full_report = summary.FullReport();
  res.iterations = static_cast<int>(summary.iterations.size()) - 1;
  res.converged = summary.termination_type == ceres::CONVERGENCE;
  std::ostringstream ls;
  ls << ceres::LinearSolverTypeToString(summary.linear_solver_type_used) << ", Schur structure " << summary.schur_structure_used
     << ", elimination group sizes";
  for (int g : summary.linear_solver_ordering_used) ls << " " << g;
  res.linear_solver = ls.str();
}

// 7. The calibration, the residuals at the solution and the model check, the board poses and walls.
void CollectResults(const StagedResult& init, JointRun* r) {
  JointProblem* p = r->p();
  JointResult& res = *r->res;
  const ResidualValues values = EvaluateResiduals(p);
  const ResidualSummary rs = Summarize(*p, values);
  res.after = rs.stats, res.frame_rms = rs.frame_rms, res.frame_mean = rs.frame_mean, res.corner_residuals = rs.corner_residuals;
  res.model_check = CheckModel(*p, values);
  res.calib = CalibrationFromBlocks(r->b, init.calib, p->EstimatedDPixels());
  res.calib.provenance["method"] = "joint (rigcal, Ceres)";
  res.calib.provenance["source"] = r->in.source;
  for (const auto& [stem, pose] : r->b.left_board) res.T_left_board[stem] = pose.ToMatrix();
  for (const auto& [stem, m] : r->b.wall_m) {
    const double d = 1.0 / m.norm();
    res.wall_planes[stem] = Eigen::Vector4d(m.x() * d, m.y() * d, m.z() * d, d);
  }
}

// 8. The uncertainty: from the data and D's smoothness, without the priors that keep D's weak modes
// in place: those sit at the first solve's own estimate, which has the data's uncertainty, not
// theirs. Counted as information they put the IR focal lengths' sigma at 0.35-0.48 px where the
// realizations scattered by 1.3 px (noise-sweep at 1 px, the 12 of 30 runs that held D's mean;
// docs/joint.md, "Uncertainty").
void ComputeUncertainty(JointRun* r) {
  JointProblem* p = r->p();
  JointResult& res = *r->res;
  const auto tc = std::chrono::steady_clock::now();
  std::vector<ceres::ResidualBlockId> ids = p->DataResidualIds();
  const auto reg = p->SmoothnessIds();
  ids.insert(ids.end(), reg.begin(), reg.end());
  JointProblem::RawResiduals raw(p);
  const MarginalCovariance cov = ComputeMarginalCovariance(p->problem(), ids, CalibrationRequests(*p), CovarianceOptions(*p, r->o.threads));
  res.covariance_method = cov.method;
  res.null_directions = cov.null_directions;
  WriteUncertainty(cov, *p, res, &res.calib);
  for (const auto& [cam, v] : r->b.intr) res.projection.push_back(ProjectionUncertainty(res.calib, cam, cov));
  if (r->b.has_depth && res.calib.Has("right")) {
    try {
      res.registered_depth = RegisteredDepthSigma(res.calib, r->b, ComputeRectification(res.calib), cov);
    } catch (const Error& e) {
      res.registered_depth.problem = e.what();
    }
  }
  res.covariance_seconds = Seconds(tc);
  for (const auto& d : cov.null_directions) res.log.push_back("covariance: the data leave a direction free: " + d);
}

// 9. The paper's Table 1 row of the joint's calibration.
void AppendTable1Row(const CalibrationInput& in, JointResult* res) {
  Table1Row row;
  const RigCalibration& c = res->calib;
  row.model = c.Has("right") ? CameraModelName(c.cameras.at("right").model) : CameraModelName(c.cameras.at("left").model);
  for (const auto& s : res->after) {
    if (s.name == "left corners" || s.name == "right corners")
      row.delta_lr = std::isnan(row.delta_lr) ? s.rms : std::hypot(row.delta_lr, s.rms) / std::sqrt(2.0);
    if (s.name == "ir corners") row.delta_li = s.rms;
  }
  Table1Geometry(c, in, &row);
  row.ok = true;
  res->table1.push_back(row);
}

}  // namespace

JointResult RunJoint(const CalibrationInput& in, const StagedResult& init, const JointOptions& o) {
  if (const std::string why = o.Validate(); !why.empty()) throw Error("joint options: " + why);
  const auto t0 = std::chrono::steady_clock::now();
  JointResult res;
  JointRun run(in, o, &res);
  PrepareStart(init, &run);
  BuildFirstProblem(&run);
  res.setup_seconds = Seconds(t0);
  const auto ts = std::chrono::steady_clock::now();
  FirstSolve(&run);
  JudgeFramesAndPixels(&run);
  SecondSolve(&run);
  res.solve_seconds = Seconds(ts);
  RecordSolverSummary(&run);
  CollectResults(init, &run);
  if (o.covariance) ComputeUncertainty(&run);
  AppendTable1Row(in, &res);
  return res;
}

}  // namespace rigcal
