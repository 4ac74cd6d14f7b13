// The joint refinement (RunJoint): one Ceres problem over the whole rig (fisheye stereo and IR
// intrinsics, T_left_right, T_left_ir, a pose per board frame, a plane per wall frame, the depth shift,
// the depth model and its pattern D), started from a start's result, with robust losses per residual
// type. RunJoint is a sequence of named steps (solver/calibrate.cc; docs/joint.md has the whole story)
// over the joint's parts in solver/joint/ (blocks and gauge, depth samples, the problem, noise, frames
// left out, model check) and solver/uncertainty/ (what the data determine, covariance, projection
// uncertainty).
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "io/calibration.h"
#include "io/calibration_input.h"
#include "solver/evaluate/check.h"
#include "solver/joint/frame_rejection.h"
#include "solver/joint/joint_options.h"
#include "solver/joint/joint_residuals.h"
#include "solver/joint/model_check.h"
#include "solver/staged/rig_geometry.h"
#include "solver/staged/staged.h"
#include "solver/uncertainty/projection_uncertainty.h"

namespace rigcal {

struct JointResult {
  RigCalibration calib;  // with uncertainty blocks and the covariance when computed
  std::map<std::string, Eigen::Matrix4d> T_left_board;
  std::map<std::string, Eigen::Vector4d> wall_planes;  // [n, d] in the ir frame
  std::vector<ResidualStats> before, after;
  std::map<std::string, std::map<std::string, double>> frame_rms;   // residual type -> stem -> RMS (px or depth unit)
  std::map<std::string, std::map<std::string, double>> frame_mean;  // depth types: stem -> mean residual
  std::map<std::string, std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>> corner_residuals;
  std::vector<Table1Row> table1;
  std::string brief_report, full_report;
  std::string linear_solver;  // what Ceres actually used, with the Schur structure
  int iterations = 0;
  double solve_seconds = 0, setup_seconds = 0, covariance_seconds = 0;
  bool converged = false;
  int depth_residuals = 0, d_parameters = 0, d_cell_px = 1;
  bool d_detail_kept = false;  // d_cell_px 1: the per-pixel detail was estimated (not below its noise)
  std::vector<std::string> noise;  // estimated noise per residual type (when estimate_noise)
  std::vector<std::string> held;   // parameters held because the data do not determine them, with the figures
  std::vector<std::string> considered;  // held ones whose spread the sigmas carry (solver/uncertainty/consider.h)
  ModelCheck model_check;
  std::string covariance_method;
  std::vector<std::string> null_directions;  // what the data leave free, after the holds
  std::vector<CameraProjectionUncertainty> projection;
  RegisteredDepthUncertainty registered_depth;
  // The camera guard (JointOptions::guard_cameras): every guarded parameter's move from its
  // corners-only value, largest first, and whether one moved beyond the limit (then the calibration is
  // the depth stage's, cameras from their corners).
  std::vector<std::string> guard_moves;
  bool guard_tripped = false;
  std::vector<std::string> warnings;     // what a user must read before using the result (report's top)
  bool frames_judged = false;            // JointOptions::reject_frames
  std::vector<FrameRejection> rejected;  // frames / residual types left out, in the order they were
  std::vector<std::string> log;
  // rigcal check on the calibration's own board frames and walls (CheckOwnFrames): per frame, depth
  // against the board plane raw and corrected, at its distance (the HTML report's depth plot).
  std::vector<DepthFrameCheck> own_depth;
};

// Throws rigcal::Error when options are invalid or the problem cannot be set up.
JointResult RunJoint(const CalibrationInput& in, const StagedResult& initial, const JointOptions& options = {});

// Report of a joint result next to the staged one (Table 1, residual statistics, uncertainties, what
// was held and why, the model check).
std::string JointReport(const JointResult& joint, const StagedResult& staged, const CalibrationInput& in);

}  // namespace rigcal
