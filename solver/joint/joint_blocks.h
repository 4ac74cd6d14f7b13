// The parameter blocks of the joint problem and its gauge, in and out (docs/joint.md, "Parameter
// blocks" and "Gauge"): intrinsics per camera, T_right_left and T_ir_left (the solved directions), a
// pose per board frame, a plane per wall frame, the depth shift, the depth model's solve parameters
// and D (grid nodes, optionally with a per-pixel detail). The blocks own their memory, so that the
// pointers a ceres::Problem holds stay put.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "io/calibration.h"
#include "io/calibration_input.h"
#include "residuals/depth_model.h"
#include "residuals/rigid.h"
#include "solver/joint/joint_options.h"
#include "solver/staged/staged.h"

namespace rigcal {

// D in the solve's units (residuals/depth_model.h, D_solve): nodes every `cell` px, bilinear in
// between, plus (detail) one value per depth pixel added on top.
struct DepthMapBlocks {
  int width = 0, height = 0;  // the depth image
  int cell = 16, nx = 0, ny = 0;
  std::vector<double> nodes;  // node (i, j) at pixel (i cell, j cell), row major
  bool detail = false;
  std::vector<double> fine;   // per pixel, row major (detail only)

  // The D blocks a pixel uses and their weights (the grid nodes with a non-zero bilinear weight, 1 to
  // 4, then the pixel's detail); returns how many. D(u, v) = sum weights[k] * blocks[k][0].
  int Blocks(int u, int v, double** blocks, double* weights);
  double At(int u, int v) const;
  // Node coordinates in [-1, 1] over the depth image (for the low-order modes of D).
  Eigen::Vector2d NodePosition(int index) const;
};

// Removes from `values` (one per pixel of the map, row major) their weighted least-squares fit by the
// map's bilinear grid (weight per pixel; pixels of weight 0 are set to 0). With the data's information
// per pixel as the weight, the result is the closest map, in the data's own metric, that the grid
// cannot express (solver/joint/joint_detail.h).
void RemoveGridPart(const DepthMapBlocks& map, const std::vector<double>& weight, std::vector<double>* values);

// The board poses in one array ordered by stem. Ceres orders the blocks of an elimination group by
// their address (ParameterBlockOrdering holds a std::set<double*>), and the order decides the order
// of the sums in the Schur complement: storage whose address order is the stem order makes the
// solve's arithmetic the same in every process, whatever the heap did before (docs/studies.md,
// "Shards": merged shards equal the one-process study to the last digit).
class BoardPoses {
 public:
  using Entry = std::pair<std::string, PoseBlocks>;
  PoseBlocks& at(const std::string& stem);
  const PoseBlocks& at(const std::string& stem) const;
  size_t count(const std::string& stem) const;
  size_t size() const { return entries_.size(); }
  // Adds or replaces; moves the other entries, so only before a problem holds their addresses.
  void Set(const std::string& stem, const PoseBlocks& pose);
  std::vector<Entry>::iterator begin() { return entries_.begin(); }
  std::vector<Entry>::iterator end() { return entries_.end(); }
  std::vector<Entry>::const_iterator begin() const { return entries_.begin(); }
  std::vector<Entry>::const_iterator end() const { return entries_.end(); }

 private:
  std::vector<Entry>::const_iterator Find(const std::string& stem) const;
  std::vector<Entry> entries_;  // sorted by stem
};

struct JointBlocks {
  std::map<std::string, std::vector<double>> intr;   // per camera, in its model's layout
  std::map<std::string, CameraModelType> models;
  PoseBlocks right_left, ir_left;                    // T_right_left, T_ir_left
  std::vector<std::string> stems;                    // board frames with a pose, sorted
  BoardPoses left_board;                             // T_left_board per stem
  std::vector<std::string> wall_stems;               // wall frames with a starting plane
  std::map<std::string, Eigen::Vector3d> wall_m;     // m = n / d per wall stem (m . p = 1, ir frame)
  bool has_depth = false;
  double shift[2] = {0, 0};
  const DepthModel* depth_model = nullptr;
  DepthGauge gauge;
  std::vector<double> depth_params;  // the model's solve parameters
  DepthMapBlocks dmap;

  int StemIndex(const std::string& stem) const;  // -1 when the stem has no pose
};

// The blocks at the start: the staged result's calibration and board poses (a frame whose left
// corners gave no pose takes one from right's or ir's corners through the staged extrinsics), the
// depth model in its solve form with D sampled on the grid. Wall planes come with the depth samples
// (solver/joint/depth_samples.h). Frames without any pose are named in `log`.
JointBlocks BlocksFromStart(const CalibrationInput& in, const StagedResult& start, const JointOptions& options,
                            std::vector<std::string>* log);

// The values of `from` copied into `to` in place (the addresses a ceres::Problem holds stay put): both
// must have the same blocks (a copy of `to` made before).
void CopyBlockValues(const JointBlocks& from, JointBlocks* to);

// The cameras' values only (intrinsics, both transforms, the board poses `to` has) of `from`.
void CopyCameraValues(const JointBlocks& from, JointBlocks* to);

// The depth blocks (shift, model, D) from a depth calibration, replacing what the blocks held.
void SetDepthStart(const CalibrationInput& in, const DepthCalibration& depth, const JointOptions& options, JointBlocks* blocks);

// The calibration the blocks hold: intrinsics, T_left_right and T_left_ir (inverses of the solved
// directions), shift, and the depth model's file parameters with D renormalised to RMS 1 over the
// pixels whose D was estimated (`estimated`, depth image size) and mean >= 0 where the model allows
// the sign (docs/conventions.md, "Depth"). Everything else is copied from `start`.
RigCalibration CalibrationFromBlocks(const JointBlocks& blocks, const RigCalibration& start, const cv::Mat1b& estimated);

}  // namespace rigcal
