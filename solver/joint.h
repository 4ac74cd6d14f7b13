// The joint refinement: one Ceres problem over the whole rig (fisheye stereo and IR intrinsics,
// T_left_right, T_left_ir, a pose per board frame, a plane per wall frame, the depth shift, W and
// the per-pixel D), started from the staged result, with robust losses per residual type.
//
// Gauge (docs/joint.md): the left camera is the rig's frame; only f(Z) D is determined, so during
// the solve f(Z_ref = 2 m) is held at 1 mm (D carries millimetres at 2 m) and the written D is
// renormalised to RMS 1 with mean >= 0, W taking the inverse scale. The affine part of D that wall
// planes could absorb is pinned by board frames, whose planes come from the corners.
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "io/calibration.h"
#include "io/calibration_input.h"
#include "solver/staged.h"

namespace rigcal {

enum class LossType { kNone, kHuber, kCauchy };
bool ParseLoss(const std::string& name, LossType* type);
const char* LossName(LossType type);

struct LossOptions {
  LossType type = LossType::kCauchy;
  double scale = 1.0;  // in the residual's own unit: px for corners, mm for depth
};

// "a,b,c" (or "none") -> the set of block names to hold; names are checked by JointOptions::Validate.
std::set<std::string> ParseHoldList(const std::string& list);

struct JointOptions {
  // Cauchy by default: with 5% of corners off by 5-20 px and 1% flying depth pixels, Huber's
  // constant influence still moved every group (T_left_ir 2x, f D 140x of its clean error) while
  // Cauchy stayed within 1.35x (tests/solver/joint_test.cc, RobustLossesResistOutliers).
  LossOptions corner_loss{LossType::kCauchy, 1.0};        // px
  LossOptions board_depth_loss{LossType::kCauchy, 15.0};  // mm
  LossOptions wall_depth_loss{LossType::kCauchy, 15.0};   // mm
  double corner_sigma_px = 0.1;         // noise model: weights of the residual types
  double depth_sigma_mm = 0.3;          // sigma(Z) = depth_sigma_mm + depth_sigma_mm_at_1m (Z / 1 m)^2
  double depth_sigma_mm_at_1m = 1.0;
  // Estimate each residual type's noise scale from the first solution and solve again with it.
  bool estimate_noise = true;
  int depth_step_px = 2;                // every n-th depth pixel in rows and columns (1 = all)
  // Resolution of D: 1 = a value per depth pixel; n > 1 = nodes every n px, bilinear in between.
  // A per-pixel D has few observations per value, which biases the shared parameters through the
  // noise (incidental parameters; docs/joint.md has the measurement); a grid avoids it.
  int d_cell_px = 16;
  double board_edge_inset_px = 4.0;     // board depth pixels keep this far inside the board's outline
  // Weak priors that decide only where the data leave a direction free (docs/joint.md): D nodes
  // towards their start (mm of f(2 m) D), and f(Z)'s shape towards a depth-independent f (per metre).
  // 0 switches a prior off.
  double d_prior_mm = 20.0;
  double w_prior = 1.0;
  // Blocks held constant: left, right, ir, T_left_right, T_left_ir, shift, shift_v, W, D, board_poses, wall_planes.
  std::set<std::string> hold = {"shift_v"};
  int max_iterations = 50;
  int threads = 0;
  bool covariance = true;
  std::string Validate() const;  // empty when valid
};

struct ResidualStats {
  std::string name;  // "left corners", "board depth", ...
  std::string unit;  // px or mm
  int count = 0;
  double rms = NAN, median_abs = NAN, max_abs = NAN;
};

struct JointResult {
  RigCalibration calib;  // with uncertainty blocks when covariance was computed
  std::map<std::string, Eigen::Matrix4d> T_left_board;
  std::map<std::string, Eigen::Vector4d> wall_planes;  // [n, d] in the ir frame
  std::vector<ResidualStats> before, after;
  std::map<std::string, std::map<std::string, double>> frame_rms;   // residual type -> stem -> RMS (px or mm)
  std::map<std::string, std::map<std::string, double>> frame_mean;  // depth types: stem -> mean residual (mm)
  // After the solve, per camera: each corner's observed pixel and its residual (projection - observed, px).
  std::map<std::string, std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>> corner_residuals;
  std::vector<Table1Row> table1;
  std::string brief_report, full_report;
  std::string linear_solver;  // what Ceres actually used, with the Schur structure
  int iterations = 0;
  double solve_seconds = 0, setup_seconds = 0, covariance_seconds = 0;
  bool converged = false;
  int depth_residuals = 0, d_parameters = 0, d_cell_px = 1;
  std::vector<std::string> noise;  // estimated noise per residual type (when estimate_noise)
  std::vector<std::string> log;
};

// Throws rigcal::Error when options are invalid or the problem cannot be set up.
JointResult RunJoint(const CalibrationInput& in, const StagedResult& initial, const JointOptions& options = {});

// Report of a joint result next to the staged one (Table 1, residual statistics, uncertainties).
std::string JointReport(const JointResult& joint, const StagedResult& staged, const CalibrationInput& in);

// Table 1 figures (Delta_LRI, Delta_||y) of any calibration against the corners, with its own
// rectification (fisheye or pinhole stereoRectify). Delta_LR / Delta_LI are left to the caller.
void Table1Geometry(const RigCalibration& calib, const CalibrationInput& in, Table1Row* row);

}  // namespace rigcal
