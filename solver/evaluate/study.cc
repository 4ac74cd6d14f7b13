#include "solver/evaluate/study.h"

#include <algorithm>
#include <chrono>
#include <thread>
#include <cmath>
#include <iomanip>
#include <set>
#include <sstream>

#include "io/calibration_input.h"
#include "io/error.h"
#include "io/simulate.h"
#include "residuals/rigid.h"
#include "solver/evaluate/compare.h"
#include "solver/sphere/dcct.h"
#include "solver/sphere/sphere_refine.h"

namespace rigcal {

namespace {

double ParseNumber(const std::string& name, const std::string& value, double lo, double hi) {
  char* end = nullptr;
  const double x = std::strtod(value.c_str(), &end);
  if (value.empty() || *end != '\0' || !std::isfinite(x)) throw Error(name + ": '" + value + "' is not a number");
  if (x < lo || x > hi) {
    std::ostringstream s;
    s << name << ": " << value << " is outside [" << lo << ", " << hi << "]";
    throw Error(s.str());
  }
  return x;
}

int ParseInt(const std::string& name, const std::string& value, int lo, int hi) {
  const double x = ParseNumber(name, value, lo, hi);
  if (x != std::floor(x)) throw Error(name + ": '" + value + "' is not a whole number");
  return static_cast<int>(x);
}

bool ParseBool(const std::string& name, const std::string& value) {
  if (value == "1" || value == "true" || value == "yes") return true;
  if (value == "0" || value == "false" || value == "no") return false;
  throw Error(name + ": '" + value + "' is not 0/1, true/false or yes/no");
}

LossType ParseLossOrThrow(const std::string& name, const std::string& value) {
  LossType t;
  if (!ParseLoss(value, &t)) throw Error(name + ": '" + value + "' is not none, huber or cauchy");
  return t;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> StudySettingHelp() {
  return {
      {"method", "staged, joint (joint starts from staged) or dcct (sphere frames: the second seed's DCCT, docs/spheres.md; joint on sphere frames alone is rigcal's sphere refinement)"},
      {"level", "observations (noisy corners, the default) or image (rendered images, detection)"},
      {"pixel_noise_px", "observation level: corner noise sigma, px"},
      {"image_noise_grey", "image level: sensor noise sigma, grey levels"},
      {"depth_noise_mm", "depth noise: constant part of sigma, mm"},
      {"depth_noise_mm_at_1m", "depth noise: sigma part growing as (Z / 1 m)^2, mm"},
      {"hole_fraction", "share of depth pixels without a measurement"},
      {"board_frames", "number of board frames (random layout)"},
      {"board_max_tilt_deg", "largest board tilt against the viewing ray (random layout)"},
      {"hemisphere_planes", "planes on the hemisphere (hemisphere layout)"},
      {"hemisphere_viewpoints", "rig viewpoints (hemisphere layout)"},
      {"wall_frames", "number of wall frames"},
      {"loss", "robust loss of every residual type: none, huber or cauchy"},
      {"corner_loss", "robust loss of corner residuals"},
      {"depth_loss", "robust loss of depth residuals (board and wall)"},
      {"corner_loss_scale_px", "corner loss scale, px"},
      {"depth_loss_scale_mm", "depth loss scale, mm"},
      {"hold", "blocks held constant, comma-separated (left,right,ir,T_left_right,T_left_ir,shift,shift_u,shift_v,W,D,board_poses,wall_planes), or none"},
      {"d_cell_px", "resolution of D: 1 = per depth pixel, n = grid nodes every n px"},
      {"depth_step_px", "every n-th depth pixel in rows and columns"},
      {"estimate_noise", "joint: estimate each residual type's noise and solve again (0/1)"},
      {"covariance", "joint: compute the covariance (needed for the efficiency check) (0/1)"},
      {"max_iterations", "joint: Ceres iterations at most per solve"},
      {"d_regularisation", "joint: D's smoothness prior, fraction of a typical node's data information (0 = off)"},
      {"hold_undetermined", "joint: hold what the data leave undetermined (shift, depth model shape, D modes) (0/1)"},
      {"depth_model", "polynomial, herrera (Kinect disparity) or linear (Zhang & Zhang); default by the depth's encoding"},
      {"ir_images", "0: the ir camera's corners are dropped, a depth-only sensor as the second seed's methods see it (0/1)"},
  };
}

void ApplyStudySetting(const std::string& name, const std::string& value, StudyRunConfig* c) {
  Scenario& sc = c->scenario;
  JointOptions& jo = c->joint;
  if (name == "method") {
    if (value != "staged" && value != "joint" && value != "dcct") throw Error(name + ": '" + value + "' is not staged, joint or dcct");
    c->method = value;
  } else if (name == "level") {
    if (value == "image") sc.level = SimulationLevel::kImage;
    else if (value == "observations") sc.level = SimulationLevel::kObservations;
    else throw Error(name + ": '" + value + "' is not image or observations");
  } else if (name == "pixel_noise_px") {
    sc.pixel_noise_px = ParseNumber(name, value, 0, 100);
  } else if (name == "image_noise_grey") {
    sc.image.noise_grey = ParseNumber(name, value, 0, 255);
  } else if (name == "depth_noise_mm") {
    sc.depth.noise_mm = ParseNumber(name, value, 0, 1000);
  } else if (name == "depth_noise_mm_at_1m") {
    sc.depth.noise_mm_at_1m = ParseNumber(name, value, 0, 1000);
  } else if (name == "hole_fraction") {
    sc.depth.hole_fraction = ParseNumber(name, value, 0, 0.9);
  } else if (name == "board_frames") {
    if (sc.board_frames.layout != "random") throw Error(name + ": the scenario's boards are laid out as '" + sc.board_frames.layout + "' (use hemisphere_planes / hemisphere_viewpoints)");
    sc.board_frames.count = ParseInt(name, value, 3, 10000);
  } else if (name == "board_max_tilt_deg") {
    sc.board_frames.max_tilt_deg = ParseNumber(name, value, 0, 80);
  } else if (name == "hemisphere_planes") {
    if (sc.board_frames.layout != "hemisphere") throw Error(name + ": the scenario's boards are not on a hemisphere");
    sc.board_frames.planes = ParseInt(name, value, 1, 1000);
  } else if (name == "hemisphere_viewpoints") {
    if (sc.board_frames.layout != "hemisphere") throw Error(name + ": the scenario's boards are not on a hemisphere");
    sc.board_frames.viewpoints = ParseInt(name, value, 1, 1000);
  } else if (name == "wall_frames") {
    sc.wall_frames.count = ParseInt(name, value, 0, 10000);
  } else if (name == "loss") {
    const LossType t = ParseLossOrThrow(name, value);
    jo.corner_loss.type = jo.board_depth_loss.type = jo.wall_depth_loss.type = t;
  } else if (name == "corner_loss") {
    jo.corner_loss.type = ParseLossOrThrow(name, value);
  } else if (name == "depth_loss") {
    jo.board_depth_loss.type = jo.wall_depth_loss.type = ParseLossOrThrow(name, value);
  } else if (name == "corner_loss_scale_px") {
    jo.corner_loss.scale = ParseNumber(name, value, 1e-6, 1e6);
  } else if (name == "depth_loss_scale_mm") {
    jo.board_depth_loss.scale = jo.wall_depth_loss.scale = ParseNumber(name, value, 1e-6, 1e6);
  } else if (name == "hold") {
    jo.hold = ParseHoldList(value);
  } else if (name == "d_cell_px") {
    jo.d_cell_px = ParseInt(name, value, 1, 640);
  } else if (name == "depth_step_px") {
    jo.depth_step_px = ParseInt(name, value, 1, 64);
  } else if (name == "estimate_noise") {
    jo.estimate_noise = ParseBool(name, value);
  } else if (name == "covariance") {
    jo.covariance = ParseBool(name, value);
  } else if (name == "max_iterations") {
    jo.max_iterations = ParseInt(name, value, 0, 10000);
  } else if (name == "d_regularisation") {
    jo.d_regularisation = ParseNumber(name, value, 0, 1);
  } else if (name == "depth_model") {
    const DepthModel* m = FindDepthModel(value);
    if (!m) throw Error(name + ": '" + value + "' is not polynomial, herrera or linear");
    if (sc.rig.depth && !m->Supports(sc.rig.depth->measurement.encoding))
      throw Error(name + ": " + value + " does not work on the scenario's " + DepthEncodingName(sc.rig.depth->measurement.encoding) + " depth");
    c->staged.depth_model = value;
  } else if (name == "ir_images") {
    sc.ir_images = ParseBool(name, value);
  } else if (name == "hold_undetermined") {
    jo.hold_undetermined = ParseBool(name, value);
  } else {
    throw Error("unknown setting '" + name + "' (rigcal study --help lists the settings)");
  }
  if (const std::string why = jo.Validate(); !why.empty()) throw Error(name + ": " + why);
}

StudyRunConfig MakeStudyRunConfig(const StudySpec& spec, const Settings& combination) {
  StudyRunConfig c;
  c.scenario = spec.scenario;
  c.scenario.level = SimulationLevel::kObservations;
  c.staged.compare_models = false;  // the Table 1 model comparison is not a study figure
  c.staged.threads = 1;
  c.joint.threads = 1;
  for (const Settings* s : {&spec.fixed, &combination})
    for (const auto& [name, value] : *s) ApplyStudySetting(name, value, &c);
  return c;
}

std::vector<Settings> StudyCombinations(const StudySpec& spec) {
  // The product is counted before it is built: a sweep of a few long lists can be astronomically big.
  double product = 1;
  for (const auto& [name, values] : spec.sweep) product *= static_cast<double>(values.size());
  if (product * spec.realizations > kMaxStudyRuns) {
    std::ostringstream s;
    s << "the sweep has " << product << " combinations x " << spec.realizations << " realizations, more than " << kMaxStudyRuns
      << " runs; split the study";
    throw Error(spec.path, s.str());
  }
  std::vector<Settings> out(1);
  for (const auto& [name, values] : spec.sweep) {
    std::vector<Settings> next;
    for (const Settings& s : out)
      for (const std::string& v : values) {
        Settings t = s;
        t.emplace_back(name, v);
        next.push_back(t);
      }
    out = next;
  }
  for (const Settings& s : out) {
    try {
      MakeStudyRunConfig(spec, s);
    } catch (const Error& e) {
      throw Error(spec.path, e.what());
    }
  }
  return out;
}

uint64_t RealizationSeed(const StudySpec& spec, int realization) {
  return spec.seed * 1000003ULL + static_cast<uint64_t>(realization) * 7919ULL + 1;
}

namespace {

// Signed rotation error (deg): the rotation vector of R_est R_true^T (the quaternion manifold's
// left perturbation, as the joint covariance's rx, ry, rz).
Eigen::Vector3d RotationErrorDeg(const Eigen::Matrix4d& truth, const Eigen::Matrix4d& est) {
  const Eigen::Matrix3d R = est.topLeftCorner<3, 3>() * truth.topLeftCorner<3, 3>().transpose();
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle() * 180.0 / M_PI;
}

const char* const kCameraFields[] = {"fx", "fy", "cx", "cy"};
const char* const kPoseFields[] = {"tx", "ty", "tz", "rx", "ry", "rz"};

std::vector<std::string> Transforms(const RigCalibration& rig) {
  std::vector<std::string> t;
  if (rig.T_left_right) t.push_back("T_left_right");
  if (rig.T_left_ir) t.push_back("T_left_ir");
  return t;
}

std::vector<std::string> SignedColumns(const RigCalibration& rig) {
  std::vector<std::string> c;
  for (const auto& [name, cam] : rig.cameras)
    for (const char* f : kCameraFields) c.push_back(name + "_" + f);
  for (const auto& t : Transforms(rig))
    for (const char* f : kPoseFields) c.push_back(t + "_" + f);
  if (rig.depth) c.push_back("shift_u"), c.push_back("shift_v");
  return c;
}

std::map<std::string, double> ErrorValues(const RigCalibration& truth, const RigCalibration& est) {
  std::map<std::string, double> v;
  for (const auto& [name, cam] : truth.cameras) {
    const Camera& e = est.cameras.at(name);
    for (int i = 0; i < 4; ++i) v[name + "_" + kCameraFields[i]] = e.params[i] - cam.params[i];
    v[name + "_proj_rms"] = CompareCamera(cam, e).aligned_rms_px;
  }
  for (const auto& t : Transforms(truth)) {
    const Eigen::Matrix4d& T_true = t == "T_left_right" ? *truth.T_left_right : *truth.T_left_ir;
    const Eigen::Matrix4d& T_est = t == "T_left_right" ? *est.T_left_right : *est.T_left_ir;
    const TransformError te = CompareTransform(T_true, T_est);
    v[t + "_t_mm"] = te.translation_mm;
    v[t + "_rot_deg"] = te.rotation_deg;
    v[t + "_roll"] = te.rpy_deg.x(), v[t + "_pitch"] = te.rpy_deg.y(), v[t + "_yaw"] = te.rpy_deg.z();
    // Signed, in the solved direction T_cam_left (the covariance's parameterisation).
    const Eigen::Matrix4d Ti_true = InverseTransform(T_true), Ti_est = InverseTransform(T_est);
    const Eigen::Vector3d dt = Ti_est.topRightCorner<3, 1>() - Ti_true.topRightCorner<3, 1>();
    const Eigen::Vector3d dr = RotationErrorDeg(Ti_true, Ti_est);
    for (int i = 0; i < 3; ++i) v[t + "_" + kPoseFields[i]] = dt(i), v[t + "_" + kPoseFields[3 + i]] = dr(i);
  }
  if (truth.depth && est.depth) {
    v["shift_u"] = est.depth->shift_u_px - truth.depth->shift_u_px;
    v["shift_v"] = est.depth->shift_v_px - truth.depth->shift_v_px;
    for (int m = 1; m <= 3; ++m) v["fD_" + std::to_string(m) + "m"] = DepthCorrectionRms(*truth.depth, *est.depth, m * 1000.0);
  }
  return v;
}

// sigma_<column> from the joint covariance (only determined blocks).
void PredictedSigmas(const RigCalibration& est, std::map<std::string, double>* v) {
  // Parameters the data do not determine have a NaN sigma, held ones 0: neither is a prediction.
  auto put = [&](const std::string& block, const std::string& prefix, const std::vector<std::string>& fields) {
    auto it = est.uncertainty.find(block);
    if (it == est.uncertainty.end()) return;
    const Uncertainty& u = it->second;
    for (size_t i = 0; i < u.names.size() && i < u.stddev.size(); ++i)
      if (std::find(fields.begin(), fields.end(), u.names[i]) != fields.end() && u.stddev[i] > 0)
        (*v)["sigma_" + prefix + "_" + u.names[i]] = u.stddev[i];
  };
  for (const auto& [name, cam] : est.cameras) put(name, name, {"fx", "fy", "cx", "cy"});
  for (const auto& t : Transforms(est)) put(t, t, {"tx", "ty", "tz", "rx", "ry", "rz"});
  auto it = est.uncertainty.find("depth");
  if (it != est.uncertainty.end())
    for (size_t i = 0; i < it->second.stddev.size() && i < 2; ++i)
      if (it->second.stddev[i] > 0) (*v)[i == 0 ? "sigma_shift_u" : "sigma_shift_v"] = it->second.stddev[i];
}

}  // namespace

std::vector<std::string> StudyValueColumns(const RigCalibration& rig) {
  std::vector<std::string> c;
  for (const auto& [name, cam] : rig.cameras) {
    for (const char* f : kCameraFields) c.push_back(name + "_" + f);
    c.push_back(name + "_proj_rms");
  }
  for (const auto& t : Transforms(rig)) {
    for (const char* f : {"t_mm", "rot_deg", "roll", "pitch", "yaw"}) c.push_back(t + "_" + f);
    for (const char* f : kPoseFields) c.push_back(t + "_" + f);
  }
  if (rig.depth) {
    c.push_back("shift_u");
    c.push_back("shift_v");
    for (const char* f : {"fD_1m", "fD_2m", "fD_3m"}) c.push_back(f);
  }
  for (const auto& s : SignedColumns(rig)) c.push_back("sigma_" + s);
  return c;
}

namespace {

StudyOutcome RunOnThisThread(const StudySpec& spec, const Settings& combination, int realization) {
  StudyOutcome out;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    const StudyRunConfig c = MakeStudyRunConfig(spec, combination);
    SimulateOptions so;
    so.threads = 1;
    const SimulatedDataset sim = Simulate(c.scenario, RealizationSeed(spec, realization), so);
    InputOptions io;
    io.threads = 1;
    io.use_corner_cache = io.write_corner_cache = false;
    const CalibrationInput in = InputFromSimulation(sim, io);
    RigCalibration est;
    if (c.method == "dcct") {
      const DcctResult d = RunDcct(in);
      est = d.calib;
      out.iterations = d.iterations;
    } else if (in.corners.empty() && !in.sphere_depth.empty()) {
      // Sphere frames alone: rigcal's joint is the sphere refinement from DCCT's start.
      const SphereRefineResult r = CalibrateOnSpheres(in);
      est = r.calib;
      out.iterations = r.iterations;
    } else {
      const StagedResult staged = RunStaged(in, c.staged);
      est = staged.calib;
      if (c.method == "joint") {
        const JointResult j = RunJoint(in, staged, c.joint);
        est = j.calib;
        out.iterations = j.iterations;
      }
    }
    out.values = ErrorValues(sim.truth, est);
    PredictedSigmas(est, &out.values);
    for (const auto& [k, x] : out.values)
      if (!std::isfinite(x)) throw Error("the result has a non-finite " + k);
    out.ok = true;
  } catch (const std::exception& e) {
    out.ok = false;
    out.reason = e.what();
    out.values.clear();
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace

// Each run on a fresh thread: the last digits of OpenCV's calibration depend on the alignment of its
// stack buffers, and a new thread's stack starts at the same place in every process, whatever the
// command line and environment above the main thread's stack (docs/studies.md, "Shards").
StudyOutcome RunStudyRealization(const StudySpec& spec, const Settings& combination, int realization) {
  StudyOutcome out;
  std::thread run([&] { out = RunOnThisThread(spec, combination, realization); });
  run.join();
  return out;
}

namespace {

struct Moments {
  int n = 0;
  double mean = NAN, sd = NAN;
};

Moments Of(const std::vector<double>& x, bool absolute) {
  Moments m;
  m.n = static_cast<int>(x.size());
  if (m.n == 0) return m;
  double s = 0, s2 = 0;
  for (double v : x) s += absolute ? std::abs(v) : v;
  m.mean = s / m.n;
  for (double v : x) s2 += std::pow((absolute ? std::abs(v) : v) - m.mean, 2);
  m.sd = m.n > 1 ? std::sqrt(s2 / (m.n - 1)) : 0.0;
  return m;
}

std::vector<double> Column(const std::vector<const StudyRecord*>& rs, const std::string& col) {
  std::vector<double> x;
  for (const StudyRecord* r : rs) {
    auto it = r->values.find(col);
    if (it != r->values.end() && std::isfinite(it->second)) x.push_back(it->second);
  }
  return x;
}

std::string Fmt(double x) {
  if (!std::isfinite(x)) return "-";
  std::ostringstream s;
  const double a = std::abs(x);
  if (a != 0 && (a < 1e-3 || a >= 1e5)) s << std::scientific << std::setprecision(2) << x;
  else s << std::setprecision(a < 1 ? 3 : 4) << x;
  return s.str();
}

std::string Label(const Settings& s) {
  if (s.empty()) return "(all runs)";
  std::string l;
  for (const auto& [k, v] : s) l += (l.empty() ? "" : ", ") + k + " " + v;
  return l;
}

// The unit of an error column, for plot axes.
std::string Unit(const std::string& col) {
  auto ends = [&](const std::string& s) { return col.size() >= s.size() && col.compare(col.size() - s.size(), s.size(), s) == 0; };
  if (ends("_mm") || col.rfind("fD_", 0) == 0 || ends("_tx") || ends("_ty") || ends("_tz")) return "mm";
  if (ends("_deg") || ends("_roll") || ends("_pitch") || ends("_yaw") || ends("_rx") || ends("_ry") || ends("_rz")) return "deg";
  return "px";
}

struct Group {
  std::string title;
  std::vector<std::pair<std::string, std::string>> cols;  // column, header
};

std::vector<Group> SummaryGroups(const std::vector<std::string>& columns) {
  auto has = [&](const std::string& c) { return std::find(columns.begin(), columns.end(), c) != columns.end(); };
  std::vector<Group> g;
  if (has("T_left_ir_t_mm") && has("ir_fx")) {
    g.push_back({"In the form of the second paper's Table 1 (left = the colour camera, ir = the depth camera): T_left_ir "
                 "translation [mm], roll / pitch / yaw [deg]; ir intrinsics [px]",
                 {{"T_left_ir_t_mm", "t [mm]"}, {"T_left_ir_roll", "roll"}, {"T_left_ir_pitch", "pitch"}, {"T_left_ir_yaw", "yaw"},
                  {"ir_fx", "fu"}, {"ir_fy", "fv"}, {"ir_cx", "u0"}, {"ir_cy", "v0"}}});
  }
  Group other{"Other groups: stereo extrinsics, left camera, projection differences after the best rotation [px], depth", {}};
  const std::pair<const char*, const char*> more[] = {
      {"T_left_right_t_mm", "LR t [mm]"}, {"T_left_right_rot_deg", "LR rot [deg]"}, {"left_fx", "left fx"}, {"left_cx", "left cx"},
      {"left_proj_rms", "left proj"},     {"right_proj_rms", "right proj"},         {"ir_proj_rms", "ir proj"}, {"shift_u", "shift [px]"},
      {"fD_1m", "fD 1 m [mm]"},           {"fD_2m", "fD 2 m"},                      {"fD_3m", "fD 3 m"}};
  for (const auto& [c, h] : more)
    if (has(c)) other.cols.emplace_back(c, h);
  if (!other.cols.empty()) g.push_back(other);
  return g;
}

}  // namespace

std::vector<EfficiencyRow> StudyEfficiency(const std::vector<StudyRecord>& records, int combination,
                                           const std::vector<std::string>& columns) {
  std::vector<const StudyRecord*> ok;
  for (const StudyRecord& r : records)
    if (r.ok && r.combination == combination) ok.push_back(&r);
  std::vector<EfficiencyRow> rows;
  for (const auto& c : columns) {
    if (c.rfind("sigma_", 0) != 0) continue;
    const std::string p = c.substr(6);
    // Runs that have both the error and its sigma (a run whose covariance failed has no sigma).
    std::vector<double> e, s;
    for (const StudyRecord* r : ok) {
      auto ie = r->values.find(p), is = r->values.find(c);
      if (ie == r->values.end() || is == r->values.end() || !std::isfinite(ie->second) || !std::isfinite(is->second)) continue;
      e.push_back(ie->second), s.push_back(is->second);
    }
    if (e.size() < 3) continue;
    const Moments m = Of(e, false);
    double q = 0;
    for (double x : s) q += x * x;
    EfficiencyRow row{p, m.n, m.mean, m.sd, std::sqrt(q / s.size()), NAN};
    row.ratio = row.sd_error / row.rms_sigma;
    rows.push_back(row);
  }
  return rows;
}

std::string StudySummary(const StudySpec& spec, const std::vector<Settings>& combinations, const std::vector<StudyRecord>& records,
                         const std::vector<std::string>& columns) {
  std::vector<std::vector<const StudyRecord*>> ok(combinations.size()), all(combinations.size());
  double seconds = 0;
  for (const StudyRecord& r : records) {
    if (r.combination < 0 || r.combination >= static_cast<int>(combinations.size())) continue;
    all[r.combination].push_back(&r);
    if (r.ok) ok[r.combination].push_back(&r);
    seconds += r.seconds;
  }
  std::ostringstream md;
  md << "# Study: " << spec.name << "\n\n";
  md << "Spec `" << spec.path << "`, base scenario `" << spec.scenario_path << "`, " << spec.realizations
     << " realizations per combination, seed " << spec.seed << ".";
  if (!spec.fixed.empty()) md << " Fixed: " << Label(spec.fixed) << ".";
  md << " " << records.size() << " runs, " << Fmt(seconds / 60.0) << " CPU-minutes in the runs.\n\n";
  md << "Each cell: mean and 3 sigma (three standard deviations over the realizations) of the absolute error against the "
        "simulation's truth, as `mean ± 3σ`.\n";
  for (const Group& g : SummaryGroups(columns)) {
    md << "\n## " << g.title << "\n\n| combination | ok/runs |";
    for (const auto& [c, h] : g.cols) md << " " << h << " |";
    md << "\n|---|---|";
    for (size_t i = 0; i < g.cols.size(); ++i) md << "---|";
    md << "\n";
    for (size_t k = 0; k < combinations.size(); ++k) {
      md << "| " << Label(combinations[k]) << " | " << ok[k].size() << "/" << all[k].size() << " |";
      for (const auto& [c, h] : g.cols) {
        const Moments m = Of(Column(ok[k], c), true);
        md << " " << (m.n ? Fmt(m.mean) + " ± " + Fmt(3 * m.sd) : "-") << " |";
      }
      md << "\n";
    }
  }
  // Run time and failures.
  md << "\n## Runs\n\n| combination | ok/runs | mean time [s] | mean iterations | failures |\n|---|---|---|---|---|\n";
  for (size_t k = 0; k < combinations.size(); ++k) {
    double t = 0, it = 0;
    std::map<std::string, int> why;
    for (const StudyRecord* r : all[k]) {
      t += r->seconds, it += r->iterations;
      if (!r->ok) ++why[r->reason.substr(0, 120)];
    }
    std::string f;
    for (const auto& [w, n] : why) f += (f.empty() ? "" : "; ") + std::to_string(n) + "x " + w;
    const double n = std::max<size_t>(1, all[k].size());
    md << "| " << Label(combinations[k]) << " | " << ok[k].size() << "/" << all[k].size() << " | " << Fmt(t / n) << " | " << Fmt(it / n)
       << " | " << (f.empty() ? "-" : f) << " |\n";
  }
  // Efficiency: spread of the signed errors against the predicted sigma (joint runs with covariance).
  bool header = false;
  for (size_t k = 0; k < combinations.size(); ++k) {
    for (const EfficiencyRow& e : StudyEfficiency(records, static_cast<int>(k), columns)) {
      if (!header) {
        md << "\n## Efficiency check: spread over the realizations against the joint covariance\n\n"
              "ratio = standard deviation of the signed error over the realizations / RMS of the predicted sigma. 1 means the "
              "covariance predicts the scatter; with n realizations the ratio itself is uncertain by about 1/sqrt(2 n) "
              "(relative). Transforms in the solved direction T_cam_left (translation mm, rotation deg); mean error shows bias.\n\n"
              "| combination | parameter | n | mean error | std of error | RMS predicted sigma | ratio |\n|---|---|---|---|---|---|---|\n";
        header = true;
      }
      md << "| " << Label(combinations[k]) << " | " << e.parameter << " | " << e.n << " | " << Fmt(e.mean_error) << " | "
         << Fmt(e.sd_error) << " | " << Fmt(e.rms_sigma) << " | " << Fmt(e.ratio) << " |\n";
    }
  }
  return md.str();
}

std::vector<Plot> StudyPlots(const StudySpec& spec, const std::vector<Settings>& combinations, const std::vector<StudyRecord>& records,
                                  const std::vector<std::string>& columns) {
  std::vector<std::vector<const StudyRecord*>> ok(combinations.size());
  for (const StudyRecord& r : records)
    if (r.ok && r.combination >= 0 && r.combination < static_cast<int>(combinations.size())) ok[r.combination].push_back(&r);
  std::vector<std::pair<std::string, std::string>> keys;  // column, axis label
  for (const Group& g : SummaryGroups(columns))
    for (const auto& [c, h] : g.cols) keys.emplace_back(c, h);
  std::vector<Plot> plots;
  for (size_t axis = 0; axis < spec.sweep.size(); ++axis) {
    const auto& [xname, xvalues] = spec.sweep[axis];
    if (xvalues.size() < 2) continue;
    bool numeric = true;
    for (const auto& v : xvalues) {
      char* end = nullptr;
      std::strtod(v.c_str(), &end);
      numeric = numeric && !v.empty() && *end == '\0';
    }
    if (!numeric) continue;
    for (const auto& [col, label] : keys) {
      Plot p;
      p.file_stem = col + "_vs_" + xname;
      p.title = spec.name + ": " + label + " against " + xname + " (mean, bars 3 sigma)";
      p.xlabel = xname;
      p.ylabel = "|error| of " + col + " [" + Unit(col) + "]";
      std::map<std::string, size_t> series_of;
      for (size_t k = 0; k < combinations.size(); ++k) {
        Settings others;
        double x = NAN;
        for (const auto& [n, v] : combinations[k]) {
          if (n == xname) x = std::strtod(v.c_str(), nullptr);
          else others.emplace_back(n, v);
        }
        const Moments m = Of(Column(ok[k], col), true);
        if (m.n == 0) continue;
        const std::string lab = others.empty() ? "all" : Label(others);
        if (!series_of.count(lab)) series_of[lab] = p.series.size(), p.series.push_back({lab, {}, {}, {}});
        Plot::Series& s = p.series[series_of[lab]];
        s.x.push_back(x), s.mean.push_back(m.mean), s.three_sigma.push_back(3 * m.sd);
      }
      if (!p.series.empty()) plots.push_back(p);
    }
  }
  // No numeric axis (methods, models): each key error per combination side by side, mean and 3 sigma
  // of the absolute error over the realizations (the paper's Fig. 2 compares its methods so).
  if (plots.empty() && combinations.size() >= 2) {
    for (const auto& [col, label] : keys) {
      Plot p;
      p.file_stem = col + "_by_combination";
      p.title = spec.name + ": " + label + " per combination (mean, bars 3 sigma)";
      p.xlabel = "";
      p.ylabel = "|error| of " + col + " [" + Unit(col) + "]";
      Plot::Series s{"mean of the absolute error over the realizations", {}, {}, {}};
      for (size_t k = 0; k < combinations.size(); ++k) {
        const Moments m = Of(Column(ok[k], col), true);
        p.xticks.push_back(Label(combinations[k]));
        if (m.n == 0) continue;
        s.x.push_back(static_cast<double>(k + 1)), s.mean.push_back(m.mean), s.three_sigma.push_back(3 * m.sd);
      }
      if (s.x.empty()) continue;
      p.series.push_back(s);
      plots.push_back(p);
    }
  }
  return plots;
}

}  // namespace rigcal
