// The paper's staged procedure with OpenCV (Rzeszotarski & Strumillo, Sections 4 and 5): mono
// calibrations, stereo extrinsics and rectification, the IR camera against the rectified left
// camera, then the depth shift, W and D. It is the baseline of every comparison and the joint
// refinement's starting point.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "io/calibration.h"
#include "io/calibration_input.h"
#include "io/rectification.h"
#include "solver/staged/rig_geometry.h"

namespace rigcal {

struct StagedOptions {
  // Model of the stereo pair: "" keeps the dataset's models; "fisheye" or "pinhole" forces one
  // (the paper's Table 1 compares both).
  std::string stereo_model;
  bool compare_models = true;       // also run the other stereo model for the Table 1 comparison
  double rectify_balance = 0.0;     // cv::fisheye::stereoRectify balance (0 = crop to valid pixels)
  double rectify_fov_scale = 1.0;
  int min_views = 4;                // per camera, and for each pair
  double outlier_view_factor = 4.0; // a view whose RMS exceeds this times the median (and 1 px) is dropped
  double shift_search_px = 8.0;     // depth shift searched in [-x, x]
  double shift_step_px = 0.1;       // the paper's step
  double board_margin_mm = -1;      // white border around the squares; < 0: estimated with the shift
  int wall_grid_px = 5;             // the paper's grid for wall plane fits
  // Depth model (residuals/depth_model.h): "" = herrera for Kinect disparity, polynomial for mm.
  std::string depth_model;
  int threads = 0;

  std::string Validate() const;     // empty when valid
};

struct WallDepthStat {
  std::string stem;
  double distance_mm = 0;   // plane depth on the ir axis
  int points = 0;
  double std_before_mm = 0; // plane-fit residual std, raw depth
  double std_after_mm = 0;  // after the estimated correction (D estimated with this wall: in-sample)
  double std_held_out_mm = NAN;  // after a correction whose D was estimated without this wall
};

struct BoardDepthCheck {
  std::string stem;
  double z_board_mm = 0;             // Z_B: from the board pose (left corners) and T_left_ir
  double z_depth_raw_mm = NAN;       // Z_D: from a plane fitted to raw depth at the corners
  double z_depth_corrected_mm = NAN; // Z'_D: the same after correction
  int points = 0;
};

struct StagedDepth {
  bool shift_estimated = false;
  double shift_u_px = 0;
  double shift_plateau_lo_px = 0, shift_plateau_hi_px = 0;  // shifts that align equally well
  int shift_frames = 0;
  double board_margin_mm = NAN;     // the board's white border used for its outline
  std::vector<WallDepthStat> walls;
  bool distortion_estimated = false;
  double d_coverage = 0;  // share of depth pixels with a D estimate
  std::vector<BoardDepthCheck> boards;
  double board_rms_raw_mm = NAN, board_rms_corrected_mm = NAN;  // RMS of Z_D - Z_B
  double fit_slope = NAN, fit_intercept_mm = NAN;                // Z_B ~ slope Z'_D + intercept
  // A start whose depth model is still to be estimated (solver/start/fast_start.h): the joint runs the
  // depth steps on its refined cameras.
  bool provisional = false;
  std::vector<std::string> frames_left_out;  // board frames whose depth contradicts their corners
};

struct StagedResult {
  RigCalibration calib;
  std::optional<Rectification> rect;
  std::map<std::string, Eigen::Matrix4d> T_left_board;  // per stem with left corners (solvePnP)
  std::vector<Table1Row> table1;                        // first row: the model of `calib`
  std::map<std::string, double> mono_rms_px;            // cv calibrate RMS per camera
  std::map<std::string, std::vector<std::string>> views; // views each step kept
  std::optional<StagedDepth> depth;
  std::vector<std::string> log;                          // dropped views, skipped steps, notes
  // A depth-only sensor's board frames whose depth plane the start found at odds with the others
  // (DepthOnlyStart): the joint leaves their board depth out.
  std::vector<std::string> depth_disagreeing;
  // Every board frame of that start, by its plane's misfit at the start's transform, worst first.
  std::vector<std::string> depth_worst_first;
};

// Throws rigcal::Error when the data cannot support a step that the rig needs (too few views).
StagedResult RunStaged(const CalibrationInput& in, const StagedOptions& options = {});

// The depth steps alone (Section 5), on a calibration that has the ir camera and T_left_ir.
StagedDepth EstimateDepthModel(const CalibrationInput& in, const RigCalibration& calib,
                               const std::map<std::string, Eigen::Matrix4d>& T_left_board,
                               const StagedOptions& options, DepthCalibration* depth, std::vector<std::string>* log);

// Human-readable report of every figure (Table 1, intrinsics, extrinsics, depth tables).
std::string StagedReport(const StagedResult& result, const CalibrationInput& in);

}  // namespace rigcal
