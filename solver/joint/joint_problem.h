// Building the joint Ceres problem (docs/joint.md, "Residuals", "Solver"): corner and depth residuals
// with their robust losses and noise scales, the regularisation of D, the holds and manifolds, the
// linear solver's ordering, and the residuals' evaluation for statistics and noise estimation.
// The shape follows Ceres' bundle_adjuster.cc: BuildProblem, SetHolds, SolverOptions.
#pragma once

#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <ceres/ceres.h>
#include <Eigen/Core>

#include "io/calibration_input.h"
#include "solver/joint/depth_geometry_cache.h"
#include "solver/joint/depth_samples.h"
#include "solver/joint/joint_blocks.h"
#include "solver/joint/joint_options.h"

namespace rigcal {

enum class ResidualKind { kLeft = 0, kRight = 1, kIr = 2, kBoardDepth = 3, kWallDepth = 4 };
constexpr int kNumResidualKinds = 5;
const char* ResidualKindName(ResidualKind kind);  // "left corners", ..., "wall depth"
inline bool IsDepthKind(ResidualKind k) { return k == ResidualKind::kBoardDepth || k == ResidualKind::kWallDepth; }

struct ResidualInfo {
  ceres::ResidualBlockId id = nullptr;
  ResidualKind kind = ResidualKind::kLeft;
  int frame = 0;      // corners and board depth: index into JointBlocks::stems; wall depth: into wall_stems
  double sigma = 1;   // the noise model's sigma (px, or the depth measurement's unit) before the noise scale
  Eigen::Vector2d where = Eigen::Vector2d::Zero();  // corners: the observed pixel; depth: the depth pixel (u, v)
  double z_mm = 0;    // depth: the measured depth in mm at the start (for reports)
  // A depth block holds many rows (one info each, consecutive); a corner block one info of two.
};

// What the data, rather than a model choice, leave free: held or regularised parameters.
struct Holds {
  std::set<std::string> blocks;  // JointOptions::hold names
  bool shift_u = false, shift_v = false;
  std::set<int> depth_params;    // solve parameters of the depth model
  std::vector<int> d_modes;      // D's low-order modes held by a prior (0 mean, 1 x, 2 y, 3 xy)
  bool d_flat = false;           // D's shape held flat by strong first differences, its mean free
};

class JointProblem {
 public:
  JointProblem(const CalibrationInput& in, const JointOptions& options, JointBlocks* blocks,
               std::vector<DepthSample> samples);
  ~JointProblem();
  JointProblem(const JointProblem&) = delete;
  JointProblem& operator=(const JointProblem&) = delete;

  // Corner residuals of every camera and board pose; depth residuals of the samples whose prediction
  // exists at the start; D's regularisation. Throws rigcal::Error when nothing is left to solve.
  void BuildProblem();
  // Manifolds and constant blocks for `holds` (replacing earlier holds), D mode priors included.
  void SetHolds(const Holds& holds);
  const Holds& holds() const { return holds_; }
  // Levenberg-Marquardt with a Schur solver: per-pixel D detail eliminated first when present.
  ceres::Solver::Options SolverOptions() const;

  ceres::Problem& problem() { return *problem_; }
  const JointBlocks& blocks() const { return *b_; }
  JointBlocks& mutable_blocks() { return *b_; }  // holds reset values in place
  const std::vector<ResidualInfo>& infos() const { return infos_; }
  std::vector<ceres::ResidualBlockId> DataResidualIds() const;     // corners and depth
  std::vector<ceres::ResidualBlockId> RegulariserIds() const;      // D smoothness and mode priors
  // D's smoothness and, with Holds::d_flat, its flatness (counted in the covariance: what they hold is
  // held); RegulariserIds adds the mode priors (which the covariance does not count).
  std::vector<ceres::ResidualBlockId> SmoothnessIds() const;
  DepthGeometryCache* cache() { return cache_.get(); }
  const DepthMeasurement& measurement() const { return in_.spec.depth; }
  const CalibrationInput& input() const { return in_; }
  const JointOptions& options() const { return o_; }  // with the frames left out (exclude) of this problem

  // Weighted residuals of every info, in order, without the loss (caches refreshed first); NaN rows
  // for the blocks that have no value at the current parameters (said in the log).
  std::vector<double> Residuals();
  // Whether every residual block has a value at the current parameters (a solve needs it at its start).
  bool Evaluable();
  // While one lives, the depth blocks return their rows without the robust loss (as Ceres'
  // apply_loss_function = false does for the others): for statistics and the covariance.
  class RawResiduals {
   public:
    explicit RawResiduals(JointProblem* p) : p_(p) { p_->apply_row_losses_ = false; }
    ~RawResiduals() { p_->apply_row_losses_ = true; }

   private:
    JointProblem* p_;
  };
  // Each type's noise scale: residuals are divided by sigma * scale; losses follow.
  double NoiseScale(ResidualKind k) const { return noise_scale_[static_cast<int>(k)]; }
  void SetNoiseScale(ResidualKind k, double scale);
  // Residual blocks per kind (for reports).
  int Count(ResidualKind k) const;
  // Pixels of the depth image whose D is estimated (a D block of theirs is in the problem).
  cv::Mat1b EstimatedDPixels() const;
  int NumDParameters() const;  // grid nodes in the problem, plus the pixels a per-pixel detail may have
  int NumDetailPixels() const { return detail_pixels_; }
  // The nodes of D touched by data, and each node's information from the data at the start.
  const std::vector<int>& DataNodes() const { return data_nodes_; }
  // The priors that hold D's modes (Holds::d_modes) and D flat (Holds::d_flat), with the sigma each
  // stands for in D's unit (one mode coefficient; one difference of neighbouring nodes):
  // solver/uncertainty/consider.h widens them to a physical spread for the covariance.
  struct DHoldPriors {
    std::vector<ceres::ResidualBlockId> modes, flat;
    double mode_sigma = 0, flat_sigma = 0;
  };
  DHoldPriors DPriors() const;

 private:
  class LossBank;
  void AddCornerResiduals();
  void AddDepthResiduals();
  void AddDRegularisation();
  void SetModePriors(const std::vector<int>& modes);
  void SetFlatD(bool flat);

  const CalibrationInput& in_;
  JointOptions o_;
  JointBlocks* b_;
  std::vector<DepthSample> samples_;
  std::unique_ptr<DepthGeometryCache> cache_;
  std::unique_ptr<ceres::Problem> problem_;
  std::vector<std::unique_ptr<LossBank>> losses_;  // one per residual kind
  double noise_scale_[kNumResidualKinds] = {1, 1, 1, 1, 1};
  double inv_noise_scale_[kNumResidualKinds] = {1, 1, 1, 1, 1};
  double reg_inv_scale_ = 1.0;  // D's regularisers follow the depth residuals' noise scale
  int detail_pixels_ = 0;       // pixels with wall rows (their detail is estimated between solves)
  std::vector<ResidualInfo> infos_;
  std::vector<ceres::ResidualBlockId> blocks_;  // data residual blocks in infos_ order (a depth block has many rows)
  bool apply_row_losses_ = true;                // depth blocks apply their rows' losses themselves
  std::vector<ceres::ResidualBlockId> regularisers_, mode_priors_, flat_priors_;
  std::vector<int> data_nodes_;
  double node_information_ = 0;  // a typical data node's information (per D_solve unit^2)
  Holds holds_;
};

}  // namespace rigcal
