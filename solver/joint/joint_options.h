// Options of the joint refinement: plain structs with defaults, validated once (the library never
// reads flags; tools/ and studies fill them).
#pragma once

#include <set>
#include <string>
#include <utility>

namespace rigcal {

enum class LossType { kNone, kHuber, kCauchy };
bool ParseLoss(const std::string& name, LossType* type);
const char* LossName(LossType type);

struct LossOptions {
  LossType type = LossType::kCauchy;
  double scale = 1.0;  // in the residual's own unit: px for corners, mm (or disparity) for depth
};

// The blocks a user can hold constant (JointOptions::hold).
const std::set<std::string>& HoldableBlocks();
// "a,b,c" (or "none") -> the set of block names to hold; names are checked by JointOptions::Validate.
std::set<std::string> ParseHoldList(const std::string& list);

struct JointOptions {
  // Cauchy by default: with 5% of corners off by 5-20 px and 1% flying depth pixels, Huber's
  // constant influence still moved every group (T_left_ir 2x, f D 140x of its clean error) while
  // Cauchy stayed within 1.35x (tests/solver/calibrate_test.cc, RobustLossesResistOutliers).
  LossOptions corner_loss{LossType::kCauchy, 1.0};        // px
  LossOptions board_depth_loss{LossType::kCauchy, 15.0};  // mm (disparity input: disparity units / 10 mm)
  LossOptions wall_depth_loss{LossType::kCauchy, 15.0};
  // Noise model (the starting weights; estimate_noise rescales each residual type from its residuals).
  double corner_sigma_px = 0.1;
  double depth_sigma_mm = 0.3;          // sigma(Z) = depth_sigma_mm + depth_sigma_mm_at_1m (Z / 1 m)^2
  double depth_sigma_mm_at_1m = 1.0;
  double disparity_sigma = 0.5;         // Kinect-style disparity input: sigma in disparity units
  bool estimate_noise = true;
  int depth_step_px = 2;                // every n-th depth pixel in rows and columns (1 = all)
  // Resolution of D: nodes every n px, bilinear in between; 1 = a value per depth pixel, as a
  // per-pixel detail on top of a 16 px grid (docs/joint.md, "D resolution").
  int d_cell_px = 16;
  double board_edge_inset_px = 4.0;     // board depth pixels keep this far inside the board's outline
  // Regularisation of D (docs/joint.md, "Priors"): second differences between neighbouring nodes, and
  // D's mean and low-order shape, each weighted at this fraction of a typical node's information from
  // the data, so that they decide only where the data leave D free. 0 switches both off.
  double d_regularisation = 0.01;
  // Parameters the data may not determine (the depth shift, the shape of the depth model's magnitude
  // f(Z), D's low-order modes) are tested after the first solve and held when the data leave them
  // free or their data-only sigma exceeds these (docs/joint.md, "What the data determine"). A weakly
  // determined parameter stays free: held at a wrong start it would bias the others unseen.
  // hold_undetermined = false estimates them regardless.
  bool hold_undetermined = true;
  double undetermined_shift_px = 2.0;
  double undetermined_shape = 2.0;      // f(Z)'s relative slope (w0) or curvature (w1), per metre
  double undetermined_distortion_px = 0.5;  // a depth-only camera's distortion: its displacement at the image corners
  // D's modes, in units of one measurement's noise at Z_ref (held where they are: no bias, but
  // reported as undetermined).
  double undetermined_d_mode = 1.0;
  // Held is not known (docs/joint.md, "Held is not known"): in the covariance, what the data could
  // not determine and was held (the shift, f(Z)'s shape, D's modes, D flat without walls, a
  // depth-only camera's distortion) is given back the spread that sensors of the kind show, so its
  // doubt reaches the sigmas of everything it trades with. Measured spreads (docs/joint.md): the
  // first seed's sensor shifts by 3 px; the paper's W gives f(Z) a relative slope of 0.72 per m and
  // a curvature of 0.22; the paper's D (default-no-walls' truth) has modes of 4.4 mm (mean) and
  // 3.0 mm (saddle) at 2 m and 0.75 mm between points 16 px apart; the Kinect of kinect-v1-xw1120
  // (its published dc_beta) modes up to 0.34 disparity units and 0.36 between points 16 px apart;
  // a depth camera's distortion coefficients, each alone, move its worst image corner by 9.4 (k1),
  // 10.6 (k2) and 3.3 px (k3) in kinect-v1, 5.6 and 5.3 px in kinect-v1-real.
  // User holds (--hold) are taken as known. consider_held = false: held is exact, as before.
  bool consider_held = true;
  // rigcal check on the calibration's own board frames after the solve (docs/joint.md, "Checked on
  // its own frames"): board depth beyond the check's limit widens the sigmas and fails the verdict.
  bool check_own_frames = true;
  double consider_shift_px = 3.0;
  double consider_shape = 1.0;           // per metre, as undetermined_shape
  double consider_d_mode_mm = 5.0;       // each mode of D at Z_ref, for depth in mm
  double consider_d_mode_disparity = 0.5;
  double consider_d_step_mm = 0.75;      // D between points 16 px apart (scaled with d_cell_px)
  double consider_d_step_disparity = 0.4;
  double consider_distortion_px = 12.0;  // each coefficient's displacement at the worst image corner
  // The board depth's structure (ModelCheck::structure, depth in mm) that the paper's D leaves when held
  // flat: default-no-walls seeds 1-8 leave 0-0.27 mm. A larger structure is a larger D than the spreads
  // above were measured on, and D's spreads grow by structure / this (solver/uncertainty/consider.h).
  double consider_d_structure_mm = 0.3;
  // Before the whole problem: the cameras from their corners alone, then the staged depth steps again
  // on those cameras (a poor staged start, e.g. 12 boards at 0.3 px, otherwise leads the whole problem
  // into a local minimum with D absorbing the cameras' errors).
  bool refine_start = true;
  // D (the depth model's pattern) is held at the start when there are no wall frames, unless this is set.
  bool estimate_d_without_walls = false;
  // A depth sensor without IR images (docs/joint.md, "Depth-only sensors"): planes alone tell its
  // camera's distortion from D's pattern only weakly, so it starts held at zero and is freed when the
  // data determine it (undetermined_distortion_px); this estimates it regardless.
  bool depth_only_distortion = false;
  // The staged release and its guard (docs/joint.md, "Staged release and the camera guard"): the
  // cameras from their corners, the depth with those cameras held, then everything; an intrinsic of a
  // camera with corners, or a transform between such cameras, that the last solve moves by more than
  // guard_sigmas of its corners-only sigma is not handed out: the result is the depth stage's, with
  // the cameras from their corners, and the report says which parameters moved and where the depth
  // disagrees.
  bool guard_cameras = true;
  double guard_sigmas = 3.0;
  // Blocks held constant: left, right, ir, T_left_right, T_left_ir, shift, shift_u, shift_v, W (the
  // depth model's parameters), D, board_poses, wall_planes.
  std::set<std::string> hold;
  // Whole frames that contradict the rest are left out of a residual type after the first solve
  // (solver/joint/frame_rejection.h, docs/joint.md "Frames left out"); `keep_frames` (stems) never are.
  bool reject_frames = true;
  std::set<std::string> keep_frames;
  // Residual types of frames left out of the problem: (ResidualKindName, stem), e.g. ("board depth", "014").
  std::set<std::pair<std::string, std::string>> exclude;
  int max_iterations = 50;
  int threads = 0;
  bool covariance = true;
  std::string Validate() const;  // empty when valid
};

}  // namespace rigcal
