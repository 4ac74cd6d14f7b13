// rigcal check: a calibration judged on captures it was not made from, without refitting it
// (docs/check.md). Three groups of figures, each against what the data themselves say the noise is:
// - corners carried across cameras: each board pose from one camera alone (PnP, refined in pixels),
//   its corners predicted in another camera through the calibration's transforms, against the
//   prediction's own spread (that camera's corner noise plus the pose's uncertainty);
// - depth on boards: per frame the mean of corrected depth minus the board plane (from the colour
//   camera's corners), against the plane's uncertainty and the depth noise;
// - depth on walls: per frame the spread of corrected depth about its own fitted plane, against the
//   depth noise (from neighbouring pixels' differences).
// A group is consistent when its pooled ratio (RMS over frames of measured / predicted; 1 when the
// calibration is exact) is at most 1 + min(1, max(tolerance, 4 standard errors of the frames' ratios));
// frames beyond 3 times their prediction are named.
#pragma once

#include <string>
#include <vector>

#include "io/calibration.h"
#include "io/calibration_input.h"
#include "io/plot.h"
#include "solver/staged/rig_geometry.h"

namespace rigcal {

struct CheckOptions {
  // Allowed excess of the pooled ratio over 1. The ratio's own spread is about 0.01 on the default
  // rig's 36 views at 0.3 px; 2 mm in T_left_ir along z or 1 px in ir fx raise it by 0.10 there
  // (docs/check.md has the measured table).
  double tolerance = 0.05;
  int depth_step_px = 2;   // every n-th depth pixel in rows and columns
  int threads = 0;
};

struct CornerTransfer {
  std::string stem, from, to;
  int corners = 0;
  double rms_px = NAN;        // measured: predicted against observed corners in `to`
  double predicted_px = NAN;  // expected RMS if the calibration were exact
};

struct DepthFrameCheck {
  std::string stem, kind;  // kind: "board" or "wall"
  int points = 0;
  double z_mm = NAN;                     // mean depth of the frame's points
  double raw_mean_mm = NAN, raw_rms_mm = NAN;  // without the spatial correction: board: about the board
  double mean_mm = NAN, rms_mm = NAN;          // plane; wall: about its own fitted plane (mean 0)
  double noise_mm = NAN;                       // from the differences of residuals 8 px apart
  double calibration_mm = 0;                   // board: what the calibration's sigmas move the mean by (1 sigma)
  double predicted_mm = NAN;                   // board: sigma of the mean (with calibration_mm); wall: the noise
};

struct CheckVerdict {
  std::string group;  // "corners left->ir", "depth boards", "depth walls", ...
  int frames = 0;
  double ratio = NAN;  // pooled measured / predicted
  double limit = NAN;  // 1 + max(tolerance, 4 standard errors)
  bool consistent = true;
  std::string worst;   // the frame with the largest ratio and its figure
  std::vector<std::string> far_frames;  // frames beyond 3 times their prediction, with their ratios
};

struct CheckResult {
  std::vector<CornerTransfer> corners;
  std::vector<DepthFrameCheck> depth;
  std::vector<CheckVerdict> verdicts;
  Table1Row table1;  // the paper's Delta_LRI and Delta_||y on this data
  std::vector<std::string> log;  // frames that could not be judged, and why
  bool Consistent() const;
};

// Throws rigcal::Error when the calibration does not fit the dataset (a camera missing or of another
// size, depth maps without a depth model) or nothing at all can be judged.
CheckResult CheckCalibration(const CalibrationInput& in, const RigCalibration& calib, const CheckOptions& options = {});

// Markdown: verdicts first, then the per-frame tables.
std::string CheckReport(const CheckResult& result, const std::string& calib_path, const std::string& dataset);

// Depth error against distance, one point per frame, raw and corrected, boards and walls apart
// (file stem depth_vs_distance, SVG): what `rigcal check --out` and the calibration's HTML report draw.
Plot DepthAgainstDistancePlot(const std::vector<DepthFrameCheck>& frames, const std::string& title);

}  // namespace rigcal
