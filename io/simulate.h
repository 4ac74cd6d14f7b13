// The simulator: from a scenario and a seed, board and wall frames with ground truth, rendered images
// (image level) or noisy corner observations (observation level), and depth maps in both levels.
// Everything projects through residuals/ (the same models the solver uses). Same scenario and seed
// give identical data regardless of the number of threads.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "io/corners_file.h"
#include "io/dataset.h"
#include "io/rectification.h"
#include "io/scenario.h"
#include "io/spheres_file.h"

namespace rigcal {

// The true depth a camera of the rig sees in a depth or wall frame (ground truth for registration).
struct ViewDepthTruth {
  cv::Mat1f depth_mm;       // z in the view's frame, mm; 0 where no surface is hit
  cv::Mat1b surface_id;     // 1 board, 2 background or wall, 0 nothing
  cv::Mat1b seen_by_depth;  // 1 where the depth sensor sees the same point (in its view and range, not occluded)
};

struct SimulatedDataset {
  Scenario scenario;
  uint64_t seed = 0;
  DatasetSpec spec;     // what dataset.yaml says
  RigCalibration truth; // the true calibration (D normalised as in MakeDepthPattern)
  std::vector<std::string> board_stems;
  std::vector<Eigen::Matrix4d> board_poses;  // T_left_board of each board stem
  std::vector<std::string> wall_stems;
  std::vector<Eigen::Vector4d> wall_planes;  // [n, d] with n.p = d in the ir frame, |n| = 1, mm
  // sensor ("left", "right", "ir", "depth", "wall") -> stem -> image
  std::map<std::string, std::map<std::string, cv::Mat>> images;
  std::vector<CornerObservation> true_corners;  // exact projections of every fully visible board
  std::vector<CornerObservation> corners;       // observation level: noisy observations (else empty)
  // SimulateOptions::view_truth: "left" and "rectified_left" -> depth or wall stem -> truth, with the
  // true calibration's rectification (default balance and fov_scale).
  std::map<std::string, std::map<std::string, ViewDepthTruth>> view_truth;
  std::optional<Rectification> truth_rectification;
  // Scenario::sphere_frames: stems "s000"..., the ball's centre in the left frame (mm), outline points
  // (observation level; at image level each camera's image of the ball is images[camera][stem]);
  // each frame's depth map is images["depth"][stem].
  std::vector<std::string> sphere_stems;
  std::vector<std::string> scene_stems;  // Scenario::scene_frames: "v000"...
  std::vector<Eigen::Vector3d> sphere_centres;
  std::vector<SphereObservation> spheres;
  // Scenario::inconsistent: board stem -> how it was made inconsistent (moved_depth, right_pose, foreground).
  std::map<std::string, std::string> inconsistent;
};

struct SimulateOptions {
  int threads = 0;  // 0 = all cores
  bool view_truth = false;  // also the true depth seen by the left and rectified left cameras
  // Called as frames are finished (done, total); may be empty.
  std::function<void(int, int)> progress;
};

// Throws rigcal::Error when the scenario cannot produce data (e.g. no board pose fits the view).
SimulatedDataset Simulate(const Scenario& scenario, uint64_t seed, const SimulateOptions& options = {});

// Writes the dataset folder of CONTRACT.md: dataset.yaml, images, corners.yaml (observation level),
// ground_truth.yaml. `dir` must not exist or be empty unless `overwrite`, which replaces the
// dataset's own files and folders. Each file is written atomically.
void WriteSimulatedDataset(const SimulatedDataset& sim, const std::string& dir, bool overwrite = false);

// Writes ground_truth.yaml (the calibration plus board_stems, board_poses, wall_stems, wall_planes, noise).
void WriteGroundTruth(const SimulatedDataset& sim, const std::string& path);

// Ground truth as read back from a ground_truth.yaml (the calibration and the frame keys).
struct GroundTruth {
  RigCalibration calib;
  std::vector<std::string> board_stems;
  std::vector<Eigen::Matrix4d> board_poses;
  std::vector<std::string> wall_stems;
  std::vector<Eigen::Vector4d> wall_planes;
};
GroundTruth ReadGroundTruth(const std::string& path);

// --- pieces, exposed for tests and for later steps ---

// Adds the scenario's sphere frames (io/simulate_sphere.cc); throws rigcal::Error when a ball cannot
// be placed inside both views.
void SimulateSphereFrames(const Scenario& scenario, uint64_t seed, SimulatedDataset* sim);
// Adds the scenario's scene frames (io/simulate_scene.cc): textured surfaces rendered into the left
// and right images, their depth measured as the board frames' is, and (options.view_truth) the true
// depth in the left and rectified left views.
void SimulateSceneFrames(const Scenario& scenario, uint64_t seed, const SimulateOptions& options, SimulatedDataset* sim);
// The ray (camera frame, as Camera::Unproject gives it; NaN where none) through every pixel corner
// (u - 0.5, v - 0.5), (width + 1) x (height + 1): a renderer's samples interpolate between them.
cv::Mat3d PixelCornerRays(const Camera& cam);
// The views whose true depth options.view_truth asks for: "left" and (with a right camera)
// "rectified_left" (the truth rectification, computed into sim), each its rays (z = 1) and T_ir_view.
using TruthViews = std::map<std::string, std::pair<cv::Mat3d, Eigen::Matrix4d>>;
TruthViews MakeTruthViews(const Scenario& scenario, const SimulateOptions& options, SimulatedDataset* sim);
// Where the depth sensor sees the point a view's pixel sees: the view's rays (z = 1) and true depth
// `z` (mm, 0 = nothing), T_ir_view, the depth pixels' rays and the depth map's true depth (ir frame).
cv::Mat1b SeenByDepth(const RigCalibration& rig, const cv::Mat3d& view_rays, const Eigen::Matrix4d& T_ir_view, const cv::Mat1f& z,
                      const cv::Mat3d& depth_rays, const cv::Mat1d& depth_truth);
// A rendering's last steps: ImageSettings' blur and grey-level noise, then 8 bits (rounded, saturated).
cv::Mat FinishImage(cv::Mat1f img, const ImageSettings& settings, uint64_t noise_seed);

// A ball of radius r at `c` (camera frame) as `cam` sees it (8-bit grey): evenly lit, ImageSettings'
// white on its background; supersampled, blurred, noisy.
cv::Mat RenderBallImage(const Camera& cam, const Eigen::Vector3d& c, double r, const ImageSettings& settings, uint64_t noise_seed);

// Renders the board as `cam` sees it with the board at T_cam_board (8-bit grey).
cv::Mat RenderBoardImage(const Camera& cam, const Eigen::Matrix4d& T_cam_board, const BoardSpec& board,
                         const ImageSettings& settings, uint64_t noise_seed);

// The true depth (mm, z in the ir frame; 0 where nothing is in range) that each depth pixel sees:
// board frames (T_ir_board given) hit the board's physical extent, else the background; wall frames
// (plane given) hit the plane. `surface_id` (optional) gets 1 for board, 2 for background or wall.
cv::Mat1d TrueDepthMap(const RigCalibration& rig, const DepthSimulation& sim, const BoardSpec& board,
                       const Eigen::Matrix4d* T_ir_board, const Eigen::Vector4d* wall_plane,
                       cv::Mat1b* surface_id = nullptr);

// From true depth to a raw depth map: un-correction (so that the contract's correction gives back
// the true depth), noise growing with Z^2, quantisation to the unit, holes and edge dropout.
cv::Mat1w MeasureDepth(const cv::Mat1d& true_mm, const cv::Mat1b& surface_id, const DepthCalibration& model,
                       const DepthSimulation& sim, uint64_t noise_seed);

}  // namespace rigcal
