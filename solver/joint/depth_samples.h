// Which depth pixels enter the joint problem (docs/joint.md, "Residuals"): every depth_step-th pixel
// with a measurement whose ray, at the start, meets the board inside its outline (kept
// board_edge_inset_px inside, so that the edge's dropout and mixed pixels stay out), and every such
// pixel of a wall frame, whose starting plane is a fit to the start's corrected depth.
#pragma once

#include <string>
#include <vector>

#include "io/calibration_input.h"
#include "solver/joint/joint_blocks.h"
#include "solver/staged/staged.h"

namespace rigcal {

struct DepthSample {
  int u = 0, v = 0;
  double measured = 0;  // the measurement (mm, or disparity units)
  int frame = 0;        // board: index into JointBlocks::stems; wall: into JointBlocks::wall_stems
  bool wall = false;
};

// Fills blocks->wall_stems and wall_m with the walls that have a starting plane; frames left out are
// named in `log`.
std::vector<DepthSample> ChooseDepthSamples(const CalibrationInput& in, const StagedResult& start, const JointOptions& o,
                                            JointBlocks* blocks, std::vector<std::string>* log);

// The board frames' samples again, with the IR camera and poses of `current` and the blocks (after
// the joint's first solve); the walls' samples of `previous` kept as they are. Returns false, and
// leaves `previous` alone, when at most `max_changed` of its board samples would change (docs/joint.md,
// "Residuals": a depth-only start tens of mm off puts background pixels among the board's).
bool ChooseBoardSamplesAgain(const CalibrationInput& in, const StagedResult& current, const JointOptions& o,
                             const JointBlocks& blocks, double max_changed, std::vector<DepthSample>* previous, int* changed);

}  // namespace rigcal
