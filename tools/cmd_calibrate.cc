// rigcal calibrate DATASET --out CALIB: detection (cached), a start (the fast start, or the staged
// procedure), then the joint Ceres refinement of the whole rig.
#include <iostream>
#include <optional>
#include <sstream>
#include <string>

#include <gflags/gflags.h>
#include <glog/logging.h>

#include "io/atomic_file.h"
#include "io/calibration_file.h"
#include "io/calibration_input.h"
#include "io/error.h"
#include "solver/calibrate.h"
#include "solver/calibrate_html.h"
#include "solver/sphere/dcct.h"
#include "solver/sphere/sphere_refine.h"
#include "solver/staged/staged.h"
#include "solver/start/fast_start.h"
#include "solver/start/initial_start.h"
#include "tools/command.h"
#include "tools/log_routing.h"

DEFINE_string(corner_loss, "cauchy", "robust loss of corner residuals: none, huber or cauchy");
DEFINE_double(corner_loss_scale_px, 1.0, "corner loss scale, px");
DEFINE_string(depth_loss, "cauchy", "robust loss of depth residuals (board and wall): none, huber or cauchy");
DEFINE_double(depth_loss_scale_mm, 15.0, "depth loss scale, mm");
DEFINE_double(corner_sigma_px, 0.1, "corner noise sigma (weights corners against depth), px");
DEFINE_double(depth_sigma_mm, 0.3, "depth noise: sigma = depth_sigma_mm + depth_sigma_mm_at_1m (Z / 1 m)^2");
DEFINE_double(depth_sigma_mm_at_1m, 1.0, "depth noise growing with Z^2, mm at 1 m");
DEFINE_int32(depth_step_px, 2, "use every n-th depth pixel in rows and columns (1 = all)");
DEFINE_int32(d_cell_px, 16, "resolution of D: 1 = one value per depth pixel (use with --depth_step_px 1), n = grid nodes every n px, bilinear");
DEFINE_string(hold, "none", "comma-separated blocks held constant: left,right,ir,left_distortion,right_distortion,ir_distortion (the distortion coefficients alone),T_left_right,T_left_ir,shift,shift_u,shift_v,W,D,board_poses,wall_planes");
DEFINE_bool(estimate_noise, true, "estimate each residual type's noise from the first solution and solve again with it");
DEFINE_double(d_regularisation, 0.01, "strength of D's smoothness prior as a fraction of a typical D node's information from the data (0 = off)");
DEFINE_bool(hold_undetermined, true, "hold the shift and the depth model's shape where the data leave them undetermined, and keep D's free modes in place");
DEFINE_int32(max_iterations, 50, "Ceres iterations at most");
DEFINE_bool(covariance, true, "compute the uncertainties (the joint covariance, docs/joint.md)");
DEFINE_string(start, "fast", "where the joint starts: fast (a closed-form guess refined per camera by Ceres; the staged procedure if that fails) or staged (the paper's OpenCV procedure)");
DEFINE_string(initial, "", "start the joint from this calibration (e.g. from rigcal import) instead of --start; what it lacks comes from the fast start");
DEFINE_bool(d_without_walls, false, "estimate D even without wall frames (by default it is held at the start: board depth alone lets D trade with the IR camera)");
DEFINE_bool(strict, false, "exit 5 (after writing everything) when the result's verdict is not clean: no convergence, the camera guard tripped, or the model check failed");
DEFINE_bool(consider_held, true, "give what is held for lack of data its plausible spread in the sigmas (docs/joint.md, \"Held is not known\"); false: held is exact");
DEFINE_bool(depth_only_distortion, false, "estimate the distortion of a depth camera without IR images (by default held at zero: planes do not tell it from D)");
DEFINE_bool(reject_frames, true, "leave out whole frames whose corners of a camera or whose depth contradict the rest (docs/joint.md, \"Frames left out\")");
DEFINE_string(keep, "", "comma-separated frame stems never left out by --reject_frames");
DEFINE_bool(compare_staged, false, "also run the staged procedure for the report's staged-against-joint comparison (always with --start staged)");
DEFINE_bool(table1_models, false, "also run the staged procedure with the other stereo model for the paper's Table 1 comparison (rigcal staged does by default; about 5 s on the default scenario)");
DEFINE_bool(full_report, false, "log Ceres' full report");
DEFINE_bool(detail, false, "every log line on the console (by default the console shows progress, warnings and a summary, and the whole log goes to CALIB.log)");
DEFINE_string(method, "joint", "joint (the board joint refinement) or dcct (a sphere target: the second seed's DCCT, docs/spheres.md)");
DEFINE_string(depth_model, "", "depth model: polynomial (the paper's), herrera (Kinect disparity only) or linear (Zhang & Zhang); default herrera for kinect_disparity depth, polynomial for depth in mm");
DECLARE_string(out);
DECLARE_string(report);
DECLARE_string(detector);
DECLARE_bool(redetect);
DECLARE_int32(threads);

namespace rigcal {
namespace {

// A sphere target (docs/spheres.md): --method dcct, or the joint on sphere frames alone (DCCT's start,
// then rigcal's refinement of the outline and depth points, solver/sphere/sphere_refine.h). Writes
// CALIB and a short report.
int CalibrateOnSphereFrames(const CalibrationInput& in, bool refine, std::optional<LogRouting>* routing) {
  LOG(INFO) << "calibrate: " << (refine ? "the sphere refinement from DCCT's start" : "DCCT") << " on " << in.sphere_depth.size()
            << " sphere frames";
  DcctOptions o;
  o.threads = std::max(1, FLAGS_threads);
  o.max_iterations = FLAGS_max_iterations;
  const DcctResult d = RunDcct(in, o);
  for (const auto& p : d.problems) LOG(WARNING) << p;
  std::string log = d.log;
  RigCalibration calib = d.calib;
  std::string radius_warning;  // a ball not of the declared size, at the top of the report
  if (refine) {
    SphereRefineOptions so;
    so.threads = o.threads;
    so.max_iterations = FLAGS_max_iterations;
    so.covariance = FLAGS_covariance;
    const SphereRefineResult r = RefineOnSpheres(in, d, so);
    log += r.log;
    calib = r.calib;
    if (!r.radius.consistent) {
      LOG(WARNING) << r.radius.note;
      radius_warning = "**" + r.radius.note + "**\n\n";
    }
  }
  LOG(INFO) << log;
  WriteCalibration(FLAGS_out, calib);
  std::ostringstream md;
  md << "# " << (refine ? "Sphere refinement" : "DCCT calibration") << " of " << in.source << "\n\n" << radius_warning << d.frames.size()
     << " sphere frames used, " << d.problems.size() << " left out.\n\n```\n" << log << "```\n";
  if (!d.problems.empty()) {
    md << "\n## Frames left out\n\n";
    for (const auto& p : d.problems) md << "- " << p << "\n";
  }
  const bool disparity = in.spec.depth.encoding != DepthEncoding::kDepthMm;
  const std::string depth_line = disparity ? "the raw disparity through the conversion (c0, c1) started from the balls (docs/spheres.md, \"Raw disparity\")"
                                           : "the depth as exact (no depth model)";
  md << (refine ? "\nThe refinement takes " + depth_line + (disparity ? " and estimated with the rest, its pattern D held at zero" : "") +
                      ", and no depth shift; both lenses' radial distortion is estimated (docs/spheres.md, \"Not built yet\").\n"
                : "\nDCCT models both cameras as undistorted pinholes, takes " + depth_line + ", no depth shift, and reports no\n"
                  "uncertainty (docs/spheres.md).\n");
  const std::string report_path = FLAGS_report.empty() ? FLAGS_out + ".report.md" : FLAGS_report;
  WriteFileAtomically(report_path, md.str());
  std::cout << "\n" << DescribeCalibration(calib) << "\nwrote " << FLAGS_out << ", " << report_path << "\n";
  if (*routing) (*routing)->Commit();
  if (FLAGS_strict && !radius_warning.empty()) {
    std::cerr << "rigcal calibrate: --strict: the ball is not of the declared radius\n";
    return 5;
  }
  return 0;
}

int RunCalibrate(const std::vector<std::string>& args) {
  if (args.size() != 1) return UsageError("calibrate", "expects exactly one DATASET folder");
  if (FLAGS_out.empty()) return UsageError("calibrate", "--out CALIB is required");
  JointOptions jo;
  if (!ParseLoss(FLAGS_corner_loss, &jo.corner_loss.type) || !ParseLoss(FLAGS_depth_loss, &jo.board_depth_loss.type))
    return UsageError("calibrate", "losses must be none, huber or cauchy");
  jo.corner_loss.scale = FLAGS_corner_loss_scale_px;
  jo.board_depth_loss.scale = FLAGS_depth_loss_scale_mm;
  jo.wall_depth_loss = jo.board_depth_loss;
  jo.corner_sigma_px = FLAGS_corner_sigma_px;
  jo.depth_sigma_mm = FLAGS_depth_sigma_mm;
  jo.depth_sigma_mm_at_1m = FLAGS_depth_sigma_mm_at_1m;
  jo.depth_step_px = FLAGS_depth_step_px;
  jo.d_cell_px = FLAGS_d_cell_px;
  jo.reject_frames = FLAGS_reject_frames;
  jo.estimate_d_without_walls = FLAGS_d_without_walls;
  jo.depth_only_distortion = FLAGS_depth_only_distortion;
  jo.consider_held = FLAGS_consider_held;
  for (std::stringstream ks(FLAGS_keep); ks.good();) {
    std::string stem;
    std::getline(ks, stem, ',');
    if (!stem.empty()) jo.keep_frames.insert(stem);
  }
  jo.max_iterations = FLAGS_max_iterations;
  jo.estimate_noise = FLAGS_estimate_noise;
  jo.d_regularisation = FLAGS_d_regularisation;
  jo.hold_undetermined = FLAGS_hold_undetermined;
  jo.covariance = FLAGS_covariance;
  jo.threads = FLAGS_threads;
  jo.hold = ParseHoldList(FLAGS_hold);
  const std::string problem = jo.Validate();
  if (!problem.empty()) return UsageError("calibrate", problem);

  InputOptions io;
  io.threads = FLAGS_threads;
  io.use_corner_cache = !FLAGS_redetect;
  if (FLAGS_start != "fast" && FLAGS_start != "staged") return UsageError("calibrate", "--start must be fast or staged");
  if (FLAGS_method != "joint" && FLAGS_method != "dcct") return UsageError("calibrate", "--method must be joint or dcct");
  if (!ParseDetector(FLAGS_detector, &io.detect.detector)) return UsageError("calibrate", "--detector must be sb or classic");
  const Dataset ds = LoadDataset(args[0]);
  {
    const std::string report = FLAGS_report.empty() ? FLAGS_out + ".report.md" : FLAGS_report;
    std::vector<std::string> inputs = DatasetFiles(ds);
    if (!FLAGS_initial.empty()) inputs.push_back(FLAGS_initial);
    for (const std::string& out : {FLAGS_out, report, FLAGS_out + ".log", FLAGS_out + ".report.html"}) RefuseToOverwrite(out, inputs);
    RefuseToOverwrite(report, {FLAGS_out});
    for (const std::string& out : {FLAGS_out, report, FLAGS_out + ".log", FLAGS_out + ".report.html"}) CheckOutputFile(out);
  }
  std::optional<LogRouting> routing;
  if (!FLAGS_detail) routing.emplace(FLAGS_out + ".log");
  const CalibrationInput in = InputFromDataset(ds, io);
  for (const auto& p : in.problems) LOG(WARNING) << p;
  for (const auto& n : in.notes) LOG(INFO) << n;
  if (FLAGS_method == "dcct") return CalibrateOnSphereFrames(in, false, &routing);
  if (in.corners.empty() && !in.sphere_depth.empty()) return CalibrateOnSphereFrames(in, true, &routing);
  if (!in.sphere_depth.empty())
    LOG(WARNING) << "calibrate: " << in.sphere_depth.size()
                 << " sphere frames are not used: the board joint does not take spheres yet (docs/spheres.md); --method dcct uses them alone";
  StagedOptions so;
  so.threads = FLAGS_threads;
  so.compare_models = FLAGS_table1_models;
  so.depth_model = FLAGS_depth_model;
  if (!FLAGS_depth_model.empty()) {
    const DepthModel* m = FindDepthModel(FLAGS_depth_model);
    if (!m) return UsageError("calibrate", "--depth_model must be polynomial, herrera or linear");
    if (in.spec.has_depth && !m->Supports(in.spec.depth.encoding))
      return UsageError("calibrate", "--depth_model " + FLAGS_depth_model + " does not work on " +
                                         DepthEncodingName(in.spec.depth.encoding) + " depth (herrera needs kinect_disparity)");
  }
  std::optional<StagedResult> staged;
  auto run_staged = [&] {
    LOG(INFO) << "calibrate: staged procedure";
    staged = RunStaged(in, so);
    for (const auto& l : staged->log) LOG(WARNING) << l;
  };
  if (FLAGS_start == "staged" || FLAGS_compare_staged) run_staged();
  StagedResult start;
  if (!FLAGS_initial.empty()) {
    LOG(INFO) << "calibrate: start from " << FLAGS_initial;
    start = StartFromCalibration(in, ReadCalibration(FLAGS_initial), FLAGS_initial, FLAGS_threads);
    for (const auto& l : start.log) LOG(WARNING) << l;
    if (start.depth && start.depth->provisional && !FLAGS_depth_model.empty()) {
      start.calib.depth->model = FLAGS_depth_model;
      start.calib.depth->params = start.calib.depth->Model().Identity(start.calib.depth->measurement.encoding);
    }
  } else if (FLAGS_start == "fast") {
    try {
      LOG(INFO) << "calibrate: fast start";
      start = FastStart(in, FLAGS_threads);
      for (const auto& l : start.log) LOG(WARNING) << l;
      if (start.calib.depth && !FLAGS_depth_model.empty()) {
        start.calib.depth->model = FLAGS_depth_model;
        start.calib.depth->params = start.calib.depth->Model().Identity(start.calib.depth->measurement.encoding);
      }
    } catch (const Error& e) {
      LOG(WARNING) << "calibrate: the fast start failed (" << e.what() << "); starting from the staged procedure";
      if (!staged) run_staged();
      start = *staged;
    }
  } else {
    start = *staged;
  }
  LOG(INFO) << "calibrate: joint refinement";
  const JointResult joint = RunJoint(in, start, jo);
  for (const auto& l : joint.log) LOG(WARNING) << l;
  if (FLAGS_full_report) LOG(INFO) << joint.full_report;
  LOG(INFO) << "calibrate: writing " << FLAGS_out << " and its report";
  WriteCalibration(FLAGS_out, joint.calib);
  const std::string report_path = FLAGS_report.empty() ? FLAGS_out + ".report.md" : FLAGS_report;
  const std::string joint_report = JointReport(joint, staged ? *staged : start, in);
  const std::string report =
      joint_report + "\n---\n\n" +
      (staged ? StagedReport(*staged, in)
              : "The staged OpenCV procedure was not run (the joint started from the fast start); `--compare_staged` or\n"
                "`rigcal staged` gives it.\n");
  WriteFileAtomically(report_path, report);
  const std::string html_path = FLAGS_out + ".report.html";
  std::optional<StagedAgainstJoint> versus;
  if (staged) {
    LOG(INFO) << "calibrate: the staged and the joint calibration judged on the same frames (the report's \"Staged against joint\")";
    versus = JudgeStagedAndJoint(in, staged->calib, joint.calib, jo.threads);
  }
  const std::string not_drawn = WriteJointHtmlReport(html_path, joint, report, versus ? &*versus : nullptr);
  if (!not_drawn.empty()) LOG(WARNING) << html_path << ": " << not_drawn;
  std::cout << "\n" << DescribeCalibration(joint.calib) << "\nwrote " << FLAGS_out << ", " << html_path << " (open it in a browser), "
            << report_path << "\n";
  if (routing) {
    routing->Commit();
    std::cout << "the whole log: " << FLAGS_out << ".log\n";
  }
  CommitCornerCache(in);  // the detection is cached only now that the command has succeeded
  const std::string verdict = joint.calib.provenance.count("verdict") ? joint.calib.provenance.at("verdict") : "";
  if (FLAGS_strict && verdict.rfind("passed", 0) != 0) {
    std::cerr << "rigcal calibrate: --strict: " << verdict << "\n";
    return 5;
  }
  return 0;
}

const CommandRegistrar kRegister({"calibrate", "detect, start (fast or staged), then the joint Ceres refinement",
                                  "usage: rigcal calibrate DATASET --out CALIB\n\n"
                                  "One Ceres problem refines both fisheye (or pinhole) stereo cameras, the IR camera,\n"
                                  "T_left_right, T_left_ir, every board pose and wall plane, the depth shift, W and the\n"
                                  "per-pixel D, from corner and depth residuals with robust losses. Writes CALIB with\n"
                                  "uncertainties, a report (CALIB.report.html: one page with the plots; CALIB.report.md) and\n"
                                  "its log (CALIB.log). It starts from a closed-form guess refined\n"
                                  "per camera (--start fast), from the staged OpenCV procedure (--start staged) or from a\n"
                                  "calibration made elsewhere (--initial CALIB, e.g. from rigcal import);\n"
                                  "--compare_staged puts the staged result beside the joint's in the report.\n"
                                  "On a dataset of sphere frames alone it refines the outline and depth points from\n"
                                  "DCCT's start; --method dcct runs the second seed's DCCT itself (docs/spheres.md).",
                                  {"corner_loss", "corner_loss_scale_px", "depth_loss", "depth_loss_scale_mm", "corner_sigma_px",
                                   "depth_sigma_mm", "depth_sigma_mm_at_1m", "depth_step_px", "d_cell_px", "hold", "estimate_noise", "d_regularisation", "hold_undetermined", "max_iterations",
                                   "covariance", "start", "initial", "compare_staged", "detail", "reject_frames", "keep", "d_without_walls", "strict", "consider_held", "depth_only_distortion", "table1_models", "full_report", "method", "depth_model", "out", "report", "detector", "redetect", "threads"},
                                  RunCalibrate});

}  // namespace
}  // namespace rigcal
