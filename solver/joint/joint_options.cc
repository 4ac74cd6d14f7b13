#include "solver/joint/joint_options.h"

#include <cmath>
#include <sstream>

namespace rigcal {

bool ParseLoss(const std::string& name, LossType* type) {
  if (name == "none") *type = LossType::kNone;
  else if (name == "huber") *type = LossType::kHuber;
  else if (name == "cauchy") *type = LossType::kCauchy;
  else return false;
  return true;
}

const char* LossName(LossType type) {
  return type == LossType::kNone ? "none" : type == LossType::kHuber ? "huber" : "cauchy";
}

const std::set<std::string>& HoldableBlocks() {
  static const std::set<std::string> names = {"left", "right", "ir", "left_distortion", "right_distortion", "ir_distortion",
                                              "T_left_right", "T_left_ir", "shift", "shift_u", "shift_v", "W", "D",
                                              "board_poses", "wall_planes"};
  return names;
}

std::set<std::string> ParseHoldList(const std::string& list) {
  std::set<std::string> hold;
  std::stringstream s(list);
  std::string item;
  while (std::getline(s, item, ','))
    if (!item.empty() && item != "none") hold.insert(item);
  return hold;
}

std::string JointOptions::Validate() const {
  if (!(guard_sigmas > 0)) return "the camera guard's limit (guard_sigmas) must be positive";
  for (const LossOptions* l : {&corner_loss, &board_depth_loss, &wall_depth_loss})
    if (!(l->scale > 0)) return "loss scales must be positive";
  if (!(corner_sigma_px > 0) || !(depth_sigma_mm >= 0) || !(depth_sigma_mm_at_1m >= 0) ||
      !(depth_sigma_mm + depth_sigma_mm_at_1m > 0) || !(disparity_sigma > 0))
    return "noise sigmas must be positive";
  if (depth_step_px < 1 || depth_step_px > 64) return "depth_step_px must be in 1..64";
  if (d_cell_px < 1 || d_cell_px > 640) return "d_cell_px must be in 1..640";
  if (!(board_edge_inset_px >= 0)) return "board_edge_inset_px must be >= 0";
  if (!(d_regularisation >= 0 && d_regularisation <= 1)) return "d_regularisation must be in [0, 1] (0 = off)";
  if (!(undetermined_shift_px > 0) || !(undetermined_shape > 0) || !(undetermined_d_mode > 0))
    return "undetermined thresholds must be positive";
  for (double v : {consider_shift_px, consider_shape, consider_d_mode_mm, consider_d_mode_disparity, consider_d_step_mm,
                   consider_d_step_disparity, consider_distortion_px, consider_d_structure_mm})
    if (!(v > 0) || !std::isfinite(v)) return "the spreads of held parameters (consider_*) must be positive and finite";
  if (max_iterations < 0 || max_iterations > 100000) return "max_iterations must be in 0..100000";
  for (const auto& h : hold)
    if (!HoldableBlocks().count(h)) return "unknown block to hold: '" + h + "'";
  return "";
}

}  // namespace rigcal
