// Whole frames that contradict the rest (docs/joint.md, "Frames left out"): after a solve, each
// frame's residuals of each type are judged against the estimated noise, and a frame / type whose
// figures lie beyond the thresholds below is left out of that residual type. Robust figures, so that
// the few outliers a robust loss already handles (a flying depth pixel, a mislocated corner) do not
// condemn a frame:
//  corners of a camera in a frame: the median of the corners' normalised residual lengths (|r| /
//    sigma, 2-D; 1.18 for pure noise); left out above max(3, 3 x that camera's median over frames);
//  depth of a board frame at the pose its corners alone give (thousands of depth values would
//    otherwise pull the pose onto a moved board and hide it): the median residual, in units of the
//    depth that pose predicts at the board's centre, uncertain from the corners' noise (a board moved
//    along its normal); out above 6 of those sigmas and above max(1.5, 5 x the median over frames) of
//    the depth noise. At the solution's pose: the share of residuals more than 5 sigma in front of the
//    board (a foreground object) and the share beyond 5 sigma either way (a board moved in its plane,
//    whose edges then show the background); out above max(3%, 4 x the median share) and max(15%,
//    4 x the median share).
// Per round at most one residual type per frame, depth first (depth that pulled the pose makes the
// corners look wrong too; a stereo pair not from the same moment shows in both cameras until one of
// them is left out), and no more once a residual type has lost `max_share` of its frames.
#pragma once

#include <cmath>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "solver/joint/joint_problem.h"
#include "solver/joint/joint_residuals.h"

namespace rigcal {

struct FrameRejection {
  std::string type;    // ResidualKindName: "left corners", ..., "board depth", "wall depth"
  std::string stem;
  int count = 0;       // residual values of this frame and type
  double median = 0;   // corners: median |r| / sigma; depth: median r / sigma (signed, at the corners-only pose)
  double pose_sigmas = 0;    // depth: the median residual in sigmas of the corners-only pose's depth
  double outlier_share = 0;  // depth: share beyond 5 sigma
  double front_share = 0;    // depth: share more than 5 sigma in front of the board
  double mean_physical = 0;  // depth: mean residual in the measurement's unit; corners: RMS in px
  double z_m = 0;            // depth: median measured depth of the frame's residuals, m
  std::string Describe(const std::string& depth_unit) const;  // one line for the log and the report
};

struct FrameRejectionOptions {
  std::set<std::string> keep;  // stems never left out (--keep)
  double max_share = 0.3;      // of a residual type's frames
};

// The frames / types to leave out next, worst first, given those already out (`excluded`: type,
// stem). Frames with fewer than 8 corners or 50 depth values are not judged. Evaluates the problem at
// its current parameters, and its board depth at the corners-only poses (the blocks are restored).
std::vector<FrameRejection> JudgeFrames(JointProblem* problem, const std::set<std::pair<std::string, std::string>>& excluded,
                                        const FrameRejectionOptions& options);

// Each board frame's pose from its corners alone (all cameras' corners not excluded, the cameras and
// rig transforms held at their current values), starting from the current pose, and the 1-sigma of
// the depth of the board's centre in the ir frame that this pose predicts (`corner_sigma_px` per
// corner coordinate), in mm.
struct CornerOnlyPose {
  PoseBlocks pose;
  double centre_depth_sigma_mm = NAN;
};
std::map<std::string, CornerOnlyPose> CornerOnlyPoses(const JointProblem& problem,
                                                      const std::set<std::pair<std::string, std::string>>& excluded,
                                                      double corner_sigma_px);

}  // namespace rigcal
