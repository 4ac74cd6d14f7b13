// The joint result as Markdown: what the solver did, the residuals, Table 1 beside the staged
// result, what was held and why, the model check, and the uncertainties a user can act on.
#include <cmath>
#include <iomanip>
#include <sstream>

#include "io/calibration_file.h"
#include "solver/calibrate.h"

namespace rigcal {

namespace {

void ProjectionTable(std::ostringstream& s, const JointResult& j) {
  if (j.projection.empty()) return;
  s << "## Projection uncertainty (1 sigma, worst direction, px)\n\n"
       "A point at 1 m, 3 m or infinitely far along a pixel's ray, fixed in the rig's (left camera's) frame,\n"
       "projected through the calibration's uncertain intrinsics and transform (docs/joint.md).\n\n"
       "| camera | where | 1 m | 3 m | infinity |\n|---|---|---|---|---|\n";
  for (const auto& p : j.projection) {
    if (!p.ok) {
      s << "| " << p.camera << " | | " << p.problem << " | | |\n";
      continue;
    }
    for (const auto& [label, v] : p.at) {
      s << "| " << p.camera << " | " << label;
      for (double x : v) s << " | " << x;
      s << " |\n";
    }
  }
  s << "\n";
  const RegisteredDepthUncertainty& r = j.registered_depth;
  if (r.ok) {
    s << "Registered depth in the rectified left view against the left image (1 sigma, rectified px):\n\n"
         "| depth pixel | 1 m | 2 m | 3 m |\n|---|---|---|---|\n";
    for (const auto& [label, v] : r.at) {
      s << "| " << label;
      for (double x : v) s << " | " << x;
      s << " |\n";
    }
    s << "\n";
  } else if (!r.problem.empty()) {
    s << "Registered depth uncertainty: " << r.problem << "\n\n";
  }
}

// What a user must read before using the result, first: warnings (no convergence, the camera guard),
// the model check, and what is held.
void Verdict(std::ostringstream& s, const JointResult& j) {
  const int flags = static_cast<int>(j.model_check.flags.size());
  s << "## Verdict\n\n";
  for (const auto& w : j.warnings) s << "- **" << w << "**\n";
  if (j.warnings.empty()) s << "- converged" << (j.guard_moves.empty() ? "" : "; the depth kept every camera within the guard") << "\n";
  if (flags == 0) s << "- the model check found no structure beyond the noise\n";
  if (flags > 0)
    s << "- **the model check failed: " << flags << " of " << j.model_check.pools
      << " pools of residuals show structure the noise does not explain (section \"Model check\")**\n";
  for (const auto& n : j.noise)
    if (n.find("model check") != std::string::npos) s << "- " << n << "\n";
  if (!j.held.empty()) s << "- " << j.held.size() << " parameters held (section \"What the data do not determine\")\n";
  s << "\n";
  if (!j.guard_moves.empty()) {
    s << "The camera guard: the largest moves from the corners-only values, in corners-only sigmas";
    s << (j.guard_tripped ? " (beyond the limit: the cameras are the corners-only ones)" : "") << ":\n\n";
    for (size_t i = 0; i < j.guard_moves.size() && i < 4; ++i) s << "- " << j.guard_moves[i] << "\n";
    s << "\n";
  }
}

}  // namespace

std::string JointReport(const JointResult& j, const StagedResult& staged, const CalibrationInput& in) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(3);
  s << "# rigcal joint calibration\n\nsource: " << in.source << "\n\n";
  Verdict(s, j);
  s << "## Solver\n\n" << j.brief_report << "\n\nlinear solver: " << j.linear_solver << "\n\n" << j.iterations
    << " iterations (two solves: the second with the estimated noise and the held parameters), setup " << j.setup_seconds
    << " s, solve " << j.solve_seconds << " s, covariance " << j.covariance_seconds << " s; " << j.depth_residuals
    << " depth residuals, " << j.d_parameters << " D values ("
    << (j.d_cell_px != 1  ? "grid of " + std::to_string(j.d_cell_px) + " px cells, bilinear"
        : j.d_detail_kept ? std::string("a 16 px grid with a per-pixel detail")
                          : std::string("a 16 px grid; the per-pixel detail was left out, below its own noise"))
    << ")\n\n";
  if (!j.covariance_method.empty()) s << "covariance: " << j.covariance_method << "\n\n";
  if (!j.noise.empty()) {
    s << "Estimated noise (sets the weights and the uncertainties):\n\n";
    for (const auto& n : j.noise) s << "- " << n << "\n";
    s << "\n";
  }
  s << "## Frames the joint left out (contradicting the rest)\n\n";
  if (!j.frames_judged) {
    s << "Not judged (`--reject_frames=false`).\n\n";
  } else if (j.rejected.empty()) {
    s << "None: every frame's corners and depth agree with the rest within the thresholds (docs/joint.md, \"Frames left out\").\n\n";
  } else {
    for (const auto& r : j.rejected) s << "- " << r.Describe(in.spec.depth.Unit()) << "\n";
    s << "\n(`--keep STEMS` keeps frames in, `--reject_frames=false` turns this off.)\n\n";
  }
  if (!j.held.empty() || !j.null_directions.empty()) {
    s << "## What the data do not determine\n\n";
    for (const auto& h : j.held) s << "- held: " << h << "\n";
    for (const auto& c : j.considered) s << "- " << c << " (docs/joint.md, \"Held is not known\")\n";
    for (const auto& d : j.null_directions) s << "- free direction after the solve: " << d << "\n";
    s << "\n";
  }
  s << "## Residuals (px for corners, the depth unit for depth; without the robust loss)\n\n"
    << "| residuals | count | RMS before | RMS after | median after | max after |\n|---|---|---|---|---|---|\n";
  for (const auto& a : j.after) {
    double before = NAN;
    for (const auto& b : j.before)
      if (b.name == a.name) before = b.rms;
    s << "| " << a.name << " [" << a.unit << "] | " << a.count << " | " << before << " | " << a.rms << " | " << a.median_abs
      << " | " << a.max_abs << " |\n";
  }
  s << "\n## Model check\n\n";
  if (j.model_check.flags.empty()) {
    s << "No residual structure beyond the estimated noise (" << j.model_check.pools
      << " pools of residuals by image region and frame, each within 5 standard errors or 10% of the noise).\n\n";
  } else {
    s << j.model_check.flags.size() << " of " << j.model_check.pools
      << " pools of residuals show structure the estimated noise does not explain (a held parameter that should be\n"
         "free, too coarse a D, a wrong camera model, or a frame that disagrees with the others):\n\n";
    const std::string depth_unit = in.spec.depth.Unit();
    for (size_t i = 0; i < j.model_check.flags.size() && i < 30; ++i) {
      const ModelCheckFlag& f = j.model_check.flags[i];
      s << "- " << f.Describe(f.type.find("depth") != std::string::npos ? depth_unit : "px") << "\n";
    }
    if (j.model_check.flags.size() > 30) s << "- ... and " << j.model_check.flags.size() - 30 << " more\n";
    s << "\n";
  }
  s << "## Table 1 (pixels), staged against joint\n\n| method | stereo model | Delta_LR | Delta_LI | Delta_LRI | Delta_||y |\n|---|---|---|---|---|---|\n";
  for (const auto& r : staged.table1)
    if (r.ok) s << "| staged | " << r.model << " | " << r.delta_lr << " | " << r.delta_li << " | " << r.delta_lri << " | " << r.delta_y << " |\n";
  for (const auto& r : j.table1)
    s << "| joint | " << r.model << " | " << r.delta_lr << " | " << r.delta_li << " | " << r.delta_lri << " | " << r.delta_y << " |\n";
  s << "\nJoint Delta_LR and Delta_LI are the RMS corner residuals of left/right and of ir; staged ones are OpenCV's\n"
       "stereoCalibrate RMS. Delta_LRI and Delta_||y are computed the same way for both.\n\n";
  ProjectionTable(s, j);
  s << "## Calibration\n\n```\n" << DescribeCalibration(j.calib) << "```\n";
  if (!j.log.empty() || !in.notes.empty()) {
    s << "\n## Notes\n\n";
    for (const auto& l : in.notes) s << "- " << l << "\n";  // what detection did to the images
    for (const auto& l : j.log) s << "- " << l << "\n";
  }
  return s.str();
}

}  // namespace rigcal
