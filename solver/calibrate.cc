#include "solver/calibrate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <memory>
#include <optional>
#include <set>
#include <sstream>

#include <ceres/ceres.h>
#include <glog/logging.h>

#include "io/error.h"
#include "io/progress.h"
#include "solver/joint/depth_samples.h"
#include "solver/joint/frame_rejection.h"
#include "solver/joint/joint_blocks.h"
#include "solver/joint/joint_detail.h"
#include "solver/joint/joint_noise.h"
#include "solver/joint/joint_problem.h"
#include "solver/evaluate/check.h"
#include "solver/staged/depth_only_start.h"
#include "solver/uncertainty/camera_guard.h"
#include "solver/uncertainty/consider.h"
#include "solver/uncertainty/marginal_covariance.h"
#include "solver/uncertainty/parameter_requests.h"

namespace rigcal {

namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct IterationLog : ceres::IterationCallback {
  explicit IterationLog(std::string label) : label(std::move(label)) {}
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
  IterationLog progress(label);
  so.callbacks.push_back(&progress);
  ceres::Solver::Summary summary;
  ceres::Solve(so, &p->problem(), &summary);
  Progress("joint (" + label + "): " + summary.BriefReport());
  if (summary.termination_type == ceres::FAILURE || summary.termination_type == ceres::USER_FAILURE)
    throw Error("joint refinement failed (" + label + "): " + summary.message);
  return summary;
}

// --- Steps ---

// A low-order mode of D that the data do not determine goes back to its start value (the staged walls'
// D, whose plane fits leave it near zero), as the shift and the shape parameters do: held where the
// first solve left it, it kept what that solve had put into it (on kinect-v1-xw1120, the depth
// camera's cy 21 px and T_left_ir 43 mm from the published calibration against 6 px and 25 mm).
// `mode` is a linear functional of the nodes; its difference is removed along the same functional's
// least-squares direction (the nodes' change of least norm).
void ResetDMode(const MarginalRequest& mode, const JointBlocks& start, JointBlocks* b) {
  double now = 0, was = 0, norm2 = 0;
  const double* base = b->dmap.nodes.data();
  for (const auto& [where, coef] : mode.terms) {
    const size_t i = static_cast<size_t>(where.first - base);
    now += coef * b->dmap.nodes[i];
    was += coef * start.dmap.nodes[i];
    norm2 += coef * coef;
  }
  if (!(norm2 > 0)) return;
  for (const auto& [where, coef] : mode.terms) b->dmap.nodes[static_cast<size_t>(where.first - base)] += (was - now) * coef / norm2;
}

// What `holds` holds beyond `before`, back at its neutral start: the shift at the start's (the staged
// search's, or 0 for shift_v, the contract's horizontal misalignment), the depth model's shape flat and
// its other parameters at the start, D's low-order modes at the start's (ResetDMode).
void ResetHeldToStart(JointProblem* p, const Holds& holds, const Holds& before, const JointBlocks& start) {
  JointBlocks& b = p->mutable_blocks();
  if (holds.shift_u && !before.shift_u) b.shift[0] = start.shift[0];
  if (holds.shift_v && !before.shift_v) b.shift[1] = start.shift[1];
  const auto shape = b.depth_model->ShapeParams(b.gauge.encoding);
  for (int i : holds.depth_params) {
    if (before.depth_params.count(i)) continue;
    const bool is_shape = std::find(shape.begin(), shape.end(), i) != shape.end();
    b.depth_params[i] = is_shape ? 0.0 : start.depth_params[i];
  }
  const std::vector<MarginalRequest> modes = DModeRequests(*p);
  for (int m : holds.d_modes)
    if (std::find(before.d_modes.begin(), before.d_modes.end(), m) == before.d_modes.end() && m < static_cast<int>(modes.size()))
      ResetDMode(modes[m], start, &b);
}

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
  coordinate("shift_u", b.shift, 0, o.undetermined_shift_px, [&] { h.shift_u = true; });
  coordinate("shift_v", b.shift, 1, o.undetermined_shift_px, [&] { h.shift_v = true; });
  const auto names = b.depth_model->SolveParamNames(b.gauge.encoding);
  const auto shape = b.depth_model->ShapeParams(b.gauge.encoding);
  for (size_t i = 0; i < names.size(); ++i) {
    const bool is_shape = std::find(shape.begin(), shape.end(), static_cast<int>(i)) != shape.end();
    coordinate("depth model " + names[i], b.depth_params.data(), static_cast<int>(i),
               is_shape ? o.undetermined_shape : INFINITY, [&, i] { h.depth_params.insert(static_cast<int>(i)); });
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
      if (std::find(h.d_modes.begin(), h.d_modes.end(), static_cast<int>(m)) == h.d_modes.end())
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
  // One at a time, the worst first: holding a parameter conditions the others on it (for the joint
  // Gaussian, C <- C - C[:, j] C[j, j]^-1 C[j, :]), so that a mode that traded only with an undetermined
  // shift is judged without that trade. Undetermined ones (a direction the data leave free) go first.
  const int n = static_cast<int>(cands.size());
  std::vector<char> held(n, 0);
  auto hold = [&](int i, const std::string& why) {
    std::ostringstream s;
    s << std::setprecision(3) << cands[i].request.name << ": " << why
      << (cands[i].request.name.rfind("D ", 0) == 0 ? "; held in place by a prior" : "; held at its neutral start value");
    res->held.push_back(s.str());
    LOG(WARNING) << "joint: " << s.str();
    cands[i].hold();
    held[i] = 1;
  };
  std::vector<int> determined;
  for (int i = 0; i < n; ++i) {
    LOG(INFO) << "joint: the data determine " << cands[i].request.name << " to " << cov.Sigma(i) << " (1 sigma, all candidates free; held above "
              << cands[i].threshold << ")";
    if (!cov.determined[i]) hold(i, "not determined by the data (a direction they leave free)");
    else determined.push_back(i);
  }
  Eigen::MatrixXd C(determined.size(), determined.size());
  for (size_t a = 0; a < determined.size(); ++a)
    for (size_t b2 = 0; b2 < determined.size(); ++b2) C(a, b2) = cov.covariance(determined[a], determined[b2]);
  std::vector<char> done(determined.size(), 0);
  while (true) {
    int worst = -1;
    double ratio = 1.0;
    for (size_t a = 0; a < determined.size(); ++a) {
      const double r = done[a] ? 0.0 : std::sqrt(std::max(0.0, C(a, a))) / cands[determined[a]].threshold;
      if (r > ratio) ratio = r, worst = static_cast<int>(a);
    }
    if (worst < 0) break;
    std::ostringstream why;
    why << std::setprecision(3) << "the data determine it only to " << std::sqrt(C(worst, worst)) << " (1 sigma), above "
        << cands[determined[worst]].threshold;
    hold(determined[worst], why.str());
    done[worst] = 1;
    const Eigen::VectorXd c = C.col(worst);
    const double cww = C(worst, worst);
    if (cww > 0) C -= c * c.transpose() / cww;
  }
  for (size_t a = 0; a < determined.size(); ++a)
    if (!done[a])
      LOG(INFO) << "joint: " << cands[determined[a]].request.name << " stays free: " << std::sqrt(std::max(0.0, C(a, a)))
                << " (1 sigma given what is held; threshold " << cands[determined[a]].threshold << ")";
  // A flat D whose mean is held leaves nothing for the shape of f(Z) to scale: the shape goes too (on
  // kinect-comparison it had stayed free, 8.6 mm of f(Z) D at 3 m where the truth has none).
  if (h.d_flat && std::find(h.d_modes.begin(), h.d_modes.end(), 0) != h.d_modes.end())
    for (int i : b.depth_model->ShapeParams(b.gauge.encoding))
      if (!h.depth_params.count(i)) {
        h.depth_params.insert(i);
        res->held.push_back("depth model " + b.depth_model->SolveParamNames(b.gauge.encoding)[i] +
                            ": D is held flat and its mean held, so nothing is left for it to shape; held at its neutral start value");
        LOG(WARNING) << "joint: " << res->held.back();
      }
  ResetHeldToStart(p, h, p->holds(), start);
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

// The cameras from their corners alone: the same blocks in a problem without depth residuals. With
// the guard on, returns their corners-only values and sigmas (solver/uncertainty/camera_guard.h).
CameraReference RefineCamerasFromCorners(const CalibrationInput& in, const JointOptions& o, JointBlocks* b) {
  JointOptions co = o;
  co.max_iterations = std::max(o.max_iterations, 1);
  JointProblem corners(in, co, b, {});
  corners.BuildProblem();
  Holds h;
  h.blocks = o.hold;
  corners.SetHolds(h);
  SolveStep(&corners, "cameras from corners");
  if (!o.guard_cameras) return {};
  // The reference as the whole problem will be solved: its own noise estimated, its losses rescaled to
  // it, solved again (kinect-v2 at image level: left cy 539.3 px from the first solve, 539.9 from the
  // second, against the truth's 540.7; the sigmas assume the second).
  if (o.estimate_noise) {
    EstimateNoise(&corners, o.corner_sigma_px);
    SolveStep(&corners, "cameras from corners, their noise estimated", 0, 1e-9);
  }
  return CornerReference(&corners, o.corner_sigma_px, o.threads);
}

// The blocks a solve holds to keep the cameras where their corners put them: the intrinsics of every
// camera with corners and the transforms between two such cameras. (Not the board poses: they stay
// the Schur complement's eliminated blocks; held, Ceres eliminated D's nodes instead, 280 s and 17 GB
// per iteration on the default rig.)
std::set<std::string> CornerCameraBlocks(const CalibrationInput& in, const JointBlocks& b) {
  std::set<std::string> with;
  for (const auto& ob : in.corners)
    if (b.intr.count(ob.camera)) with.insert(ob.camera);
  std::set<std::string> out = with;
  if (with.count("left") && with.count("right")) out.insert("T_left_right");
  if (with.count("left") && with.count("ir")) out.insert("T_left_ir");
  return out;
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
    if (n.rfind("D.", 0) == 0) continue;
    if ((n == "depth.shift_u" && p.holds().shift_u) || (n == "depth.shift_v" && p.holds().shift_v)) continue;  // held
    static const std::string kModel = "depth_model.";
    if (n.rfind(kModel, 0) == 0 && b.has_depth) {
      const auto names = b.depth_model->SolveParamNames(b.gauge.encoding);
      const auto it = std::find(names.begin(), names.end(), n.substr(kModel.size()));
      if (it == names.end() || p.holds().depth_params.count(static_cast<int>(it - names.begin()))) continue;  // held
    }
    cm.names.push_back(n);
    idx.push_back(static_cast<int>(i));
  }
  cm.matrix.resize(idx.size(), idx.size());
  for (size_t a = 0; a < idx.size(); ++a)
    for (size_t k = 0; k < idx.size(); ++k) cm.matrix(a, k) = cov.covariance(idx[a], idx[k]);
  cm.note = "joint covariance at the solution (robust losses applied); transforms in the solved directions T_right_left and "
            "T_ir_left: t mm, rotation vector deg of the left perturbation R' = exp(r) R; NaN: not determined; held parameters are absent, "
            "except a held distortion, with the spread it was given (docs/joint.md, \"Held is not known\")";
  c->covariance = cm;
}

// The problem built again with `o` (other frames left out, or other samples) from the blocks' current
// values, with the holds and noise scales of `from`.
std::unique_ptr<JointProblem> RebuiltProblem(const CalibrationInput& in, const JointOptions& o, JointBlocks* b,
                                             const std::vector<DepthSample>& samples, const JointProblem& from) {
  auto next = std::make_unique<JointProblem>(in, o, b, samples);
  next->BuildProblem();
  next->SetHolds(from.holds());
  for (int k = 0; k < kNumResidualKinds; ++k) next->SetNoiseScale(static_cast<ResidualKind>(k), from.NoiseScale(static_cast<ResidualKind>(k)));
  return next;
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
    p = RebuiltProblem(in, o2, b, samples, *p);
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
  auto next = RebuiltProblem(in, p->options(), b, *samples, *p);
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
  CameraReference reference;            // the cameras from their corners alone (the guard's reference)
  double dispersion[kNumResidualKinds] = {1, 1, 1, 1, 1};  // WeighByDispersion's factors
  std::optional<JointBlocks> depth_stage;  // the solution with the cameras held at their corners
  // Left out of the solves before the frames are judged (a depth-only start's boards at odds with the
  // others), then judged with the rest: out only if the judge says so.
  std::set<std::pair<std::string, std::string>> provisional;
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
    r->reference = RefineCamerasFromCorners(in, r->o, &r->b);
    if (staged_depth) r->refined = RefreshDepthStart(in, init, r->o, &r->b, r->res);
  }
  if (provisional && (!r->refined.depth || r->refined.depth->provisional))
    throw Error("the start's depth model was left to the joint (fast start), but the depth steps on the refined cameras "
                "do not apply to this depth model or encoding; start from the staged procedure instead");
}

// D's nodes touched by data set to their mean (a flat D of the same mean); the others too.
void FlattenD(const std::vector<int>& data_nodes, JointBlocks* b) {
  if (data_nodes.empty()) return;
  double mean = 0;
  for (int i : data_nodes) mean += b->dmap.nodes[i];
  mean /= data_nodes.size();
  std::fill(b->dmap.nodes.begin(), b->dmap.nodes.end(), mean);
  std::fill(b->dmap.fine.begin(), b->dmap.fine.end(), 0.0);
}

// For a depth sensor without IR images, the depth camera's distortion starts held at zero: planes tell
// it from D only weakly (freed in DecideDepthOnlyDistortion when the data determine it).
void HoldWhatPlanesCannotTell(JointRun* r) {
  const JointBlocks& b = r->b;
  if (!b.has_depth || !IsDepthOnly(r->in)) return;
  JointResult& res = *r->res;
  if (!r->o.depth_only_distortion && !r->holds.blocks.count("ir") && !r->holds.blocks.count("ir_distortion")) {
    r->holds.blocks.insert("ir_distortion");
    res.held.push_back("ir distortion: a depth camera seen only through its depth maps (no IR images); planes tell its distortion "
                       "from D only weakly, so it starts held at zero (--depth_only_distortion frees it)");
    LOG(WARNING) << "joint: " << res.held.back();
  }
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
  // D's shape, that is: its mean stays free (a correction f(Z) D that depends on the distance alone,
  // e.g. the constant offset of a Kinect v2's ToF depth, iai_kinect2's depthShift), and the nodes
  // start at their mean.
  if (b.has_depth && b.depth_model->HasPattern() && p->Count(ResidualKind::kWallDepth) == 0 && !r->o.estimate_d_without_walls &&
      !r->holds.blocks.count("D")) {
    r->holds.d_flat = true;
    FlattenD(p->DataNodes(), &r->b);
    res.held.push_back("D's shape: no wall frames (flat surfaces filling the depth view), and board depth alone lets D's shape "
                       "trade with the IR camera; held flat, its mean (a correction by distance alone) free "
                       "(estimate_d_without_walls / --d_without_walls frees it)");
    LOG(WARNING) << "joint: " << res.held.back();
  }
  HoldWhatPlanesCannotTell(r);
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

// 3a. The staged release's middle stage: the depth model, D, the walls and (for a sensor without IR
// images) the depth camera and T_left_ir, with every camera that has corners held where its corners
// put it. Its solution is what the guard falls back to (GuardCameras).
void DepthStage(JointRun* r) {
  if (!r->b.has_depth || r->reference.empty()) return;
  Holds h = r->holds;
  for (const std::string& block : CornerCameraBlocks(r->in, r->b)) h.blocks.insert(block);
  r->p()->SetHolds(h);
  const ceres::Solver::Summary s = SolveStep(r->p(), "depth stage: cameras held at their corners", 0, 1e-6);
  r->p()->SetHolds(r->holds);
  r->depth_stage = r->b;
  if (s.termination_type == ceres::NO_CONVERGENCE) LOG(WARNING) << "joint: the depth stage ended at its iteration limit";
}

// 4. Frames that contradict the rest left out, and the board pixels chosen again with the solution.
void JudgeFramesAndPixels(JointRun* r) {
  JointResult& res = *r->res;
  res.frames_judged = r->o.reject_frames;
  if (r->o.reject_frames) {
    JointOptions o = r->o;
    if (!r->provisional.empty()) {
      // The frames held back come back to be judged with the others at this solution.
      for (const auto& k : r->provisional) o.exclude.erase(k);
      r->owner = RebuiltProblem(r->in, o, &r->b, r->samples, *r->p());
    }
    r->owner = LeaveOutContradictingFrames(r->in, o, r->samples, std::move(r->owner), &r->b, &res);
    res.depth_residuals = r->p()->Count(ResidualKind::kBoardDepth) + r->p()->Count(ResidualKind::kWallDepth);
  }
  r->owner = ChooseBoardPixelsAgain(r->in, r->o, r->refined, &r->samples, std::move(r->owner), &r->b, &res, &r->summary);
}

// 4b. A depth-only camera's distortion starts held (HoldWhatPlanesCannotTell). Freed when the data
// determine it: the sigma, from the data alone, of the displacement it makes at each image corner
// (5% inset, u and v) at most undetermined_distortion_px. Measured: kinect-v1 (26 boards tilted up to
// 45 deg at 0.7-3.2 m) and kinect-v1-xw1120 (8 boards nearly facing the camera at 0.65-1.4 m) in the
// note of docs/joint.md, "Depth-only sensors".
void DecideDepthOnlyDistortion(JointRun* r) {
  JointProblem* p = r->p();
  JointResult& res = *r->res;
  const std::string held = "ir_distortion";
  if (!IsDepthOnly(r->in) || r->o.depth_only_distortion || r->o.hold.count(held) || !p->holds().blocks.count(held)) return;
  const JointBlocks& b = p->blocks();
  const std::vector<double>& k = b.intr.at("ir");
  if (b.models.at("ir") != CameraModelType::kPinhole) return;
  Holds free = p->holds();
  free.blocks.erase(held);
  p->SetHolds(free);
  std::vector<MarginalRequest> reqs;
  const double* block = k.data();
  const Eigen::Matrix<double, 8, 5> at_corners = PinholeDistortionAtCorners(k, b.dmap.width, b.dmap.height);
  for (int row = 0; row < 8; ++row) {
    MarginalRequest q{"ir distortion at an image corner", {}};
    for (int i = 0; i < 5; ++i) q.terms.push_back({{block, TangentIndex(*p, block, 4 + i)}, at_corners(row, i)});
    reqs.push_back(q);
  }
  std::vector<ceres::ResidualBlockId> ids = p->DataResidualIds();
  const auto reg = p->RegulariserIds();
  ids.insert(ids.end(), reg.begin(), reg.end());
  double worst = 0;
  {
    JointProblem::RawResiduals raw(p);
    const MarginalCovariance cov = ComputeMarginalCovariance(p->problem(), ids, reqs, CovarianceOptions(*p, r->o.threads));
    for (size_t i = 0; i < reqs.size(); ++i) worst = std::max(worst, cov.determined[i] ? cov.Sigma(static_cast<int>(i)) : INFINITY);
  }
  std::ostringstream m;
  m << std::setprecision(3) << "ir distortion: the data determine its displacement at the image corners to " << worst
    << " px (1 sigma, worst corner)";
  if (worst <= r->o.undetermined_distortion_px) {
    m << ": estimated";
    r->holds.blocks.erase(held);
    res.held.erase(std::remove_if(res.held.begin(), res.held.end(), [&](const std::string& h) { return h.rfind("ir distortion", 0) == 0; }),
                   res.held.end());
    res.log.push_back(m.str());
    LOG(INFO) << "joint: " << m.str();
    return;
  }
  Holds again = p->holds();
  again.blocks.insert(held);
  p->SetHolds(again);
  m << ", above " << r->o.undetermined_distortion_px << " px: held at zero";
  for (std::string& h : res.held)
    if (h.rfind("ir distortion", 0) == 0) h = m.str();
  LOG(INFO) << "joint: " << m.str();
}

// 4a. Residuals with structure their noise does not explain (the spatially correlated errors of a real
// depth sensor) carry less information than independent ones: each residual type whose model-check
// pools scatter d times their standard errors (ModelCheck::dispersion) is weighted as d times noisier
// from here on, in the second solve, in what the data determine and in the uncertainty. Independent
// noise leaves d = 1 (every shipped scenario). On kinect-v1-xw1120 the depth pools scatter 6.4 times
// theirs: counted as independent, the depth's D slopes seemed determined to 0.07 / 0.22 disparity units
// and moved the depth camera's cy by 54 px between two starts, and its 445 000 rows pulled the colour
// camera's fx by 38 px against its corners.
void WeighByDispersion(JointRun* r) {
  if (!r->o.estimate_noise) return;  // the user's sigmas are taken as they are
  JointProblem* p = r->p();
  const ModelCheck check = CheckModel(*p, EvaluateResiduals(p));
  for (int k = 0; k < kNumResidualKinds; ++k) {
    const ResidualKind kind = static_cast<ResidualKind>(k);
    const double d = check.Dispersion(kind);
    if (d == 1.0 || p->Count(kind) == 0) continue;
    p->SetNoiseScale(kind, p->NoiseScale(kind) * d);
    r->dispersion[k] = d;
    std::ostringstream m;
    m << std::setprecision(3) << ResidualKindName(kind) << ": its residuals' pools scatter " << d
      << " times their standard errors (model check); weighted as that much noisier (fewer independent residuals)";
    r->res->noise.push_back(m.str());
    LOG(WARNING) << "joint: " << m.str();
  }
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
  WeighByDispersion(r);
  DecideDepthOnlyDistortion(r);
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

// 5a. A solve that ends at its iteration limit is given as many iterations again; if it still has not
// converged, the result says so at its top (never passed over in silence).
void FinishConvergence(JointRun* r) {
  ceres::Solver::Summary& summary = r->summary;
  if (summary.termination_type != ceres::NO_CONVERGENCE) return;
  const double radius = summary.iterations.empty() ? 0.0 : summary.iterations.back().trust_region_radius;
  LOG(WARNING) << "joint: the solve ended at its limit of " << r->o.max_iterations << " iterations; solving on";
  const ceres::Solver::Summary more = SolveStep(r->p(), "further iterations", radius, 1e-9);
  summary.iterations.insert(summary.iterations.end(), more.iterations.begin() + 1, more.iterations.end());
  summary.termination_type = more.termination_type;
  summary.message = more.message;
  summary.final_cost = more.final_cost;
  if (more.termination_type == ceres::NO_CONVERGENCE) {
    r->res->warnings.push_back("the joint did not converge in " + std::to_string(summary.iterations.size() - 1) +
                               " iterations (" + more.message + "): the parameters may still be moving");
    LOG(WARNING) << "joint: " << r->res->warnings.back();
  }
}

// 5b. The camera guard: the cameras with corners against their corners-only values. Beyond the limit,
// the depth rows are pulling the cameras where their corners do not put them: the result is the depth
// stage's again (cameras held at their corners, solved with the estimated noise and the holds), and
// the report names the moves; the uncertainty still comes from the whole problem.
void GuardCameras(JointRun* r) {
  JointResult& res = *r->res;
  if (r->reference.empty()) return;
  bool tripped = false;
  double sum2 = 0;
  const std::vector<GuardMove> moves = GuardMoves(r->b, r->reference);
  for (const GuardMove& m : moves) {
    res.guard_moves.push_back(m.Describe());
    tripped = tripped || m.sigmas() > r->o.guard_sigmas;
    sum2 += m.sigmas() * m.sigmas();
  }
  // All moves together: each is smaller than its corners-only sigma when the depth is explained
  // (a move's variance is the corners-only one less the joint's), so their sum of squares stays below
  // chi-square's 0.999 quantile with as many degrees of freedom (Wilson-Hilferty). Measured RMS over
  // the 37 guarded parameters: default 0.61, vertical-shift 0.56, kinect-v1 (9) 0.58; default-no-walls
  // 1.42 / 1.64 / 1.50 (seeds 1, 3, 4), whose largest single moves stayed at 3.2 / 2.9 / 3.7 while ir
  // k1 was 8.7 of its joint sigmas off (seed 3). The limit is 1.37 for 37 parameters, 1.76 for 9.
  const double n = static_cast<double>(moves.size());
  const double wh = 2.0 / (9.0 * std::max(1.0, n));
  const double chi2 = n * std::pow(1.0 - wh + 3.09 * std::sqrt(wh), 3);
  const double rms = moves.empty() ? 0.0 : std::sqrt(sum2 / n), limit = moves.empty() ? 0.0 : std::sqrt(chi2 / n);
  LOG(INFO) << "joint: the guard's moves: largest " << (moves.empty() ? 0.0 : moves.front().sigmas()) << ", RMS " << rms << " over "
            << moves.size() << " parameters (corners-only sigmas; limit " << limit << ")";
  const bool together = !moves.empty() && sum2 > chi2;
  if (together && !tripped)
    res.guard_moves.insert(res.guard_moves.begin(), [&] {
      std::ostringstream s;
      s << std::setprecision(3) << "all " << moves.size() << " guarded parameters together: RMS " << rms
        << " of their corners-only sigmas, above the chi-square limit " << limit;
      return s.str();
    }());
  tripped = tripped || together;
  if (!tripped || !r->depth_stage) return;
  res.guard_tripped = true;
  std::ostringstream w;
  w << "the depth moved a camera beyond " << r->o.guard_sigmas << " of its corners-only sigmas (" << res.guard_moves.front()
    << "): the depth model cannot explain some depth rows (a wrong or too simple model, an unmodelled effect, frames whose "
       "colour and depth are from different moments); the calibration keeps the cameras from their corners and the depth "
       "part from the depth stage (docs/joint.md, \"Staged release and the camera guard\")";
  res.warnings.push_back(w.str());
  LOG(WARNING) << "joint: " << w.str();
  JointProblem* p = r->p();
  const Holds holds = p->holds();
  const JointBlocks final_solution = r->b;
  CopyBlockValues(*r->depth_stage, &r->b);
  if (!p->Evaluable()) {
    // A depth residual has no value at the depth stage's depth part (its pixels were chosen again, or
    // frames left out, since): the cameras and board poses from there (the corners'), the depth part
    // from the final solution, solved again with the cameras held. IR in 8 of 30 frames without walls
    // and a D 1.4 times the paper's (a scratch sweep, seed 1): the joint's T_left_ir ended 61 mm and
    // 2 deg off, which the guard saw (210 sigmas) and could not undo.
    CopyBlockValues(final_solution, &r->b);
    CopyCameraValues(*r->depth_stage, &r->b);
    // The board pixels chosen again at these cameras, where the final solution's fall off the boards.
    int changed = 0;
    if (!p->Evaluable() && ChooseBoardSamplesAgain(r->in, StartFromBlocks(r->b, r->refined), p->options(), r->b, 0.01, &r->samples, &changed)) {
      r->owner = RebuiltProblem(r->in, p->options(), &r->b, r->samples, *p);
      p = r->p();
      res.log.push_back("the guard: " + std::to_string(changed) + " board depth samples chosen again at the cameras from their corners");
    }
    if (!p->Evaluable()) {
      CopyBlockValues(final_solution, &r->b);
      res.warnings.push_back("the guard could not fall back to the cameras from their corners (the final problem has no value "
                             "there): the cameras are the joint's, moved by the depth as above");
      LOG(WARNING) << "joint: " << res.warnings.back();
      return;
    }
  }
  Holds h = holds;
  for (const std::string& block : CornerCameraBlocks(r->in, r->b)) h.blocks.insert(block);
  p->SetHolds(h);
  r->summary = SolveStep(p, "the guard: cameras held at their corners", 0, 1e-9);
  p->SetHolds(holds);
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

// One line for the file (provenance.verdict) and `rigcal show`: "passed" or what failed.
std::string Verdict(const JointResult& res) {
  std::string failed;
  auto add = [&](const std::string& what) { failed += (failed.empty() ? "" : "; ") + what; };
  for (const auto& w : res.warnings) add(w.substr(0, w.find(':')));
  if (!res.model_check.flags.empty())
    add("the model check failed (" + std::to_string(res.model_check.flags.size()) + " of " + std::to_string(res.model_check.pools) +
        " pools of residuals show structure beyond the noise: see the report)");
  return failed.empty() ? "passed (converged, cameras within the guard, the model check found nothing)" : failed;
}

// 7. The calibration, the residuals at the solution and the model check, the board poses and walls.
void CollectResults(const StagedResult& init, JointRun* r) {
  JointProblem* p = r->p();
  JointResult& res = *r->res;
  const ResidualValues values = EvaluateResiduals(p);
  const ResidualSummary rs = Summarize(*p, values);
  res.after = rs.stats, res.frame_rms = rs.frame_rms, res.frame_mean = rs.frame_mean, res.corner_residuals = rs.corner_residuals;
  // The model check in the residuals' own noise, not the dispersion's wider weights (which would hide
  // the very structure that widened them).
  ResidualValues own = values;
  for (size_t i = 0; i < p->infos().size(); ++i) {
    const double d = r->dispersion[static_cast<int>(p->infos()[i].kind)];
    if (d == 1.0) continue;
    const int dim = IsDepthKind(p->infos()[i].kind) ? 1 : 2;
    for (int j = 0; j < dim; ++j) own.normalised[own.first[i] + j] *= d;
  }
  res.model_check = CheckModel(*p, own);
  cv::Mat1b estimated = p->EstimatedDPixels();
  if (p->holds().d_flat) {
    // D held flat: one value for the whole map, also where no board reached (a correction by
    // distance alone holds everywhere).
    FlattenD(p->DataNodes(), &r->b);
    estimated.setTo(1);
  }
  res.calib = CalibrationFromBlocks(r->b, init.calib, estimated);
  res.calib.provenance["method"] = "joint (rigcal, Ceres)";
  res.calib.provenance["verdict"] = Verdict(res);
  res.calib.provenance["source"] = r->in.source;
  for (const auto& [stem, pose] : r->b.left_board) res.T_left_board[stem] = pose.ToMatrix();
  for (const auto& [stem, m] : r->b.wall_m) {
    const double d = 1.0 / m.norm();
    res.wall_planes[stem] = Eigen::Vector4d(m.x() * d, m.y() * d, m.z() * d, d);
  }
}

// 7b. rigcal check on the calibration's own frames (docs/check.md; docs/joint.md, "Checked on its
// own frames"): each board frame's corrected depth against the plane of its colour corners. Fitted
// to those frames, a calibration whose depth model explains them stays within the check's limit;
// beyond it the model does not (kinect-v1-real seed 12: ratio 3.04 with frames 015, 016, 021 and 023
// named, the colour camera's k1 5 of its joint sigmas off, the model check silent). The board depth
// then counts as that much noisier in the covariance (the sigmas widen by what the check measured;
// the estimate stays) and the verdict says so.
void CheckOwnFrames(JointRun* r) {
  JointResult& res = *r->res;
  if (!r->o.check_own_frames || !r->b.has_depth || r->in.board_depth.empty()) return;
  CheckOptions co;
  co.threads = r->o.threads;
  co.depth_step_px = std::max(2, r->o.depth_step_px);
  // The frames the calibration was made from: those the joint left out (asked to, or judged
  // contradicting) are not its own.
  CalibrationInput own = r->in;
  std::set<std::pair<std::string, std::string>> out = r->p()->options().exclude;
  for (const FrameRejection& f : res.rejected) out.insert({f.type, f.stem});
  for (const auto& [type, stem_] : out) {
    const std::string& stem = stem_;  // a named variable: clang's C++17 cannot capture a structured binding
    if (type == ResidualKindName(ResidualKind::kBoardDepth))
      own.board_depth.erase(std::remove_if(own.board_depth.begin(), own.board_depth.end(), [&](const auto& d) { return d.first == stem; }),
                            own.board_depth.end());
    for (const auto& entry : r->b.intr) {
      const std::string& cam = entry.first;
      if (type == cam + " corners")
        own.corners.erase(std::remove_if(own.corners.begin(), own.corners.end(),
                                         [&](const CornerObservation& o) { return o.camera == cam && o.stem == stem; }),
                          own.corners.end());
    }
  }
  if (own.board_depth.empty()) return;
  CheckResult c;
  try {
    c = CheckCalibration(own, res.calib, co);
  } catch (const Error& e) {
    res.log.push_back(std::string("check on its own frames: ") + e.what());
    return;
  }
  res.own_depth = c.depth;
  for (const CheckVerdict& v : c.verdicts) {
    if (v.group.rfind("depth boards", 0) != 0) continue;
    std::ostringstream m;
    m << std::setprecision(3) << "depth boards on the calibration's own frames: ratio " << v.ratio << ", limit " << v.limit;
    if (v.consistent) {
      LOG(INFO) << "joint: " << m.str() << ": consistent";
      continue;
    }
    const ResidualKind kind = ResidualKind::kBoardDepth;
    const double f = v.ratio / std::max(1.0, r->dispersion[static_cast<int>(kind)]);
    if (f > 1.0) r->p()->SetNoiseScale(kind, r->p()->NoiseScale(kind) * f);
    m << " (rigcal check)";
    for (size_t i = 0; i < v.far_frames.size(); ++i) m << (i ? ", " : "; frames beyond 3 times their prediction: ") << v.far_frames[i];
    if (f > 1.0) m << "; the board depth counts as " << f << " times noisier in the sigmas";
    else m << "; the board depth already counts as " << r->dispersion[static_cast<int>(kind)] << " times noisier (its dispersion)";
    res.warnings.push_back("the depth model does not explain the board depth: " + m.str());
    LOG(WARNING) << "joint: " << res.warnings.back();
  }
  res.calib.provenance["verdict"] = Verdict(res);
}

// After the guard tripped the cameras are where their corners alone put them, and so is what is known
// of them: each guarded parameter's row and column of the covariance scaled to its corners-only sigma
// (correlations kept, so the matrix stays positive semi-definite). Before, default-no-walls seed 3
// kept the corners' ir cy 3.1 px from the truth with the whole problem's sigma of 0.29 px (10.5 sigmas).
void SigmasFromTheCorners(const CameraReference& ref, MarginalCovariance* cov) {
  for (size_t k = 0; k < ref.names.size(); ++k) {
    const int i = cov->Find(ref.names[k]);
    const double now = cov->Sigma(i);
    if (i < 0 || !(now > 0) || !(ref.sigmas[k] > 0)) continue;
    const double f = ref.sigmas[k] / now;
    cov->covariance.row(i) *= f;
    cov->covariance.col(i) *= f;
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
  MarginalCovariance cov;
  {
    // Held is not known: what was held for lack of data gets its spread back for the covariance.
    // The board depth's structure beyond its noise, as the second solve weighed it (its dispersion after
    // the first solve) or, depth in mm, as its size at the solution over the paper's D's
    // (JointOptions::consider_d_structure_mm): after the first solve D's mean and slopes were still
    // free to hide some of it (a D twice the paper's without walls: nothing weighed, 0.83 mm of
    // structure at the end, IR cx 3.6 sigmas off). The dispersion at the end alone would not do: it
    // grows with the residuals' number, and on default-no-walls it reached 5 with 0.16 mm of structure.
    double structure = r->dispersion[static_cast<int>(ResidualKind::kBoardDepth)];
    const auto s = res.model_check.structure.find("depth");
    if (p->measurement().encoding == DepthEncoding::kDepthMm && s != res.model_check.structure.end())
      structure = std::max(structure, s->second / r->o.consider_d_structure_mm);
    ConsiderHeld consider(p, r->o, IsDepthOnly(r->in), structure);
    std::vector<ceres::ResidualBlockId> ids = p->DataResidualIds();
    const auto reg = p->SmoothnessIds();
    ids.insert(ids.end(), reg.begin(), reg.end());
    const auto priors = consider.Priors();
    ids.insert(ids.end(), priors.begin(), priors.end());
    MarginalOptions mo = CovarianceOptions(*p, r->o.threads);
    mo.score_scale = consider.ScoreScale();
    JointProblem::RawResiduals raw(p);
    cov = ComputeMarginalCovariance(p->problem(), ids, CalibrationRequests(*p), mo);
    res.considered = consider.lines();
    for (const auto& l : res.considered) LOG(INFO) << "joint: " << l;
  }
  if (res.guard_tripped) SigmasFromTheCorners(r->reference, &cov);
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

// 0. A depth-only start's board frames whose depth plane fits the others' worst (a board that moved
// between colour and depth) are left out of the board depth until the frames are judged: with them
// in, the depth stage fits them and the frames judged after it are the wrong ones (kinect-v1-real,
// image level, seed 3: one such frame, 015, took T_left_ir 141 mm and the depth camera's f 50 px off,
// and the rejection then left out an honest frame; held back, 2.05 mm). Then they are judged with
// the rest at the first solution (JudgeFramesAndPixels), and the honest ones come back (left out for
// good, kinect-v1 seed 1's depth correction error at 1 m went from 0.87 to 1.04 mm). A fixed share,
// the worst kHeldBackShare by the start's plane misfit (DepthOnlyStart's worst_first; never a kept
// frame), not the frames beyond a bar: a moved board that passes the bar drags the depth stage as
// much (kinect-v1-handheld, a fifth of the frames moved, seed 21: its 2 beyond the bar held back, the
// other moved ones took T_left_ir 35 mm off), and the bar's count, from a guessed depth camera, said
// little (the former rule, hold back only when at most 10% are beyond it: seed 23 and kinect-v1-real
// seed 3 with 3 beyond it, all in, 262 and 141 mm). Only when the start found a frame beyond the
// bar (DepthOnlyStart's disagreeing): without that evidence of frames from different moments,
// holding back costs geometry (kinect-v1-xw1120's 8 even frames: 2 held back and then judged at the
// other 6's solution, the odd frames' median RMS 3.70 -> 5.74 mm). And never below
// kMinFirstSolveFrames left for the first solves, which judge the held-back frames: 11 of
// kinect-v1-xw1120's 15 judged an honest near frame out (T_left_ir 3.65 -> 11.5 mm from the
// published calibration), 17 of the simulated captures' 24 never did. Measured in docs/joint.md,
// "Frames left out".
constexpr double kHeldBackShare = 0.3;
constexpr int kMinFirstSolveFrames = 16;
std::set<std::pair<std::string, std::string>> AtOddsInTheStart(const StagedResult& init, const JointOptions& o, JointResult* res) {
  std::set<std::pair<std::string, std::string>> out;
  if (!o.reject_frames || init.depth_disagreeing.empty()) return out;
  const int ranked = static_cast<int>(init.depth_worst_first.size());
  const size_t n = static_cast<size_t>(std::max(0, std::min(static_cast<int>(std::floor(kHeldBackShare * ranked)), ranked - kMinFirstSolveFrames)));
  for (size_t i = 0; i < n; ++i) {
    const std::string& stem = init.depth_worst_first[i];
    if (o.keep_frames.count(stem)) continue;
    out.insert({ResidualKindName(ResidualKind::kBoardDepth), stem});
    res->log.push_back("board depth of frame " + stem + ": among the " + std::to_string(n) + " of " +
                       std::to_string(init.depth_worst_first.size()) + " board frames whose depth plane the depth-only start "
                       "fits worst; held back from the first solves and judged with the rest after them");
    LOG(INFO) << "joint: " << res->log.back();
  }
  return out;
}

JointResult RunJoint(const CalibrationInput& in, const StagedResult& init, const JointOptions& options) {
  if (const std::string why = options.Validate(); !why.empty()) throw Error("joint options: " + why);
  const auto t0 = std::chrono::steady_clock::now();
  JointResult res;
  const std::set<std::pair<std::string, std::string>> provisional = AtOddsInTheStart(init, options, &res);
  JointOptions o = options;
  o.exclude.insert(provisional.begin(), provisional.end());
  JointRun run(in, o, &res);
  run.provisional = provisional;
  PrepareStart(init, &run);
  BuildFirstProblem(&run);
  res.setup_seconds = Seconds(t0);
  const auto ts = std::chrono::steady_clock::now();
  DepthStage(&run);
  FirstSolve(&run);
  JudgeFramesAndPixels(&run);
  SecondSolve(&run);
  FinishConvergence(&run);
  GuardCameras(&run);
  res.solve_seconds = Seconds(ts);
  RecordSolverSummary(&run);
  CollectResults(init, &run);
  CheckOwnFrames(&run);
  if (o.covariance) {
    Progress("joint: uncertainty (the covariance of every estimated block)");
    ComputeUncertainty(&run);
  }
  AppendTable1Row(in, &res);
  return res;
}

}  // namespace rigcal
