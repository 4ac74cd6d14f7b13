// The steps of the paper's Section 5 on depth in millimetres (solver/staged/staged_depth.cc, docs/staged.md),
// in the order EstimateDepthModel runs them: the depth image's horizontal shift, the wall plane fits,
// W (Eq. 10) and D (Eq. 11), and the board-frame check (Fig. 5). Each fills its part of a StagedDepth.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "io/calibration.h"
#include "io/calibration_input.h"
#include "residuals/geometry.h"
#include "solver/staged/staged.h"

namespace rigcal {

// The widest white border around the board's squares that the shift search tries, in squares.
constexpr double kMaxBoardMarginSquares = 2.0;

// A wall's plane fit on the wall grid and the std of its residuals along Z (Eq. 8).
struct WallFit {
  Plane plane;
  double std_mm = 0;
  int points = 0;
  bool ok = false;
};

// 1. The shift: the board outline from the left camera's pose, moved by -shift into the depth image,
// against where the depth map shows the board; the middle of the plateau of equally good shifts, and
// the board's white margin found the same way unless given. Board frames whose depth disagrees with
// their corners are named in out->frames_left_out. A depth-only sensor's shift is its principal
// point's: not estimated. Fills shift_*, board_margin_mm.
void EstimateDepthShift(const CalibrationInput& in, const Camera& ir, const Eigen::Matrix4d& T_ir_left,
                        const std::map<std::string, Eigen::Matrix4d>& T_left_board, cv::Size size, const StagedOptions& o,
                        StagedDepth* out, std::vector<std::string>* log);

// 2. Each wall's plane fit through the depth pixels' rays (`rays`: DepthRayMap with the shift), in
// in.wall_depth's order (a wall that could not be fitted has ok = false). Fills out->walls.
std::vector<WallFit> FitWalls(const CalibrationInput& in, const cv::Mat3d& rays, const StagedOptions& o, StagedDepth* out,
                              std::vector<std::string>* log);

// 3. W from the walls' std over distance (Eq. 10), then D per pixel by least squares (Eq. 11) with
// Delta Z = Z_p - Z_D, each wall's std after correction with all walls' D and with the others' D
// (held out); D normalised to RMS 1 and mean >= 0 (docs/conventions.md). Fewer than 3 walls: no
// correction (W = 0, D = 0), named in the log.
void EstimateDistortion(const CalibrationInput& in, const std::vector<WallFit>& fits, const cv::Mat3d& rays, const StagedOptions& o,
                        DepthCalibration* depth, StagedDepth* out, std::vector<std::string>* log);

// 4. Board frames (Fig. 5): Z_B from the board pose against Z_D from a plane through the depth at the
// corners, raw and corrected, and the linear fit Z_B ~ Z'_D. Fills out->boards and the figures.
void CheckBoardDepth(const CalibrationInput& in, const Camera& ir, const Eigen::Matrix4d& T_ir_left,
                     const std::map<std::string, Eigen::Matrix4d>& T_left_board, const cv::Mat3d& rays, const DepthCalibration& depth,
                     StagedDepth* out);

}  // namespace rigcal
