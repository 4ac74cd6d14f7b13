// Per-group errors of a calibration against the truth (the groups the issues name), for the joint
// and staged tests.
#pragma once

#include <cmath>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "io/calibration.h"
#include "solver/evaluate/compare.h"

namespace rigcal::test {

struct GroupErrors {
  std::map<std::string, double> intrinsics_px;  // RMS of |dfx|, |dfy|, |dcx|, |dcy| per camera
  std::map<std::string, double> distortion_px;  // projection difference after the best rotation
  double lr_rot_deg = 0, lr_t_mm = 0, li_rot_deg = 0, li_t_mm = 0, shift_px = 0, depth_mm = 0;
};

inline GroupErrors Errors(const RigCalibration& truth, const RigCalibration& est) {
  GroupErrors g;
  for (const auto& [name, cam] : truth.cameras) {
    const CameraError e = CompareCamera(cam, est.cameras.at(name));
    g.intrinsics_px[name] = std::sqrt((e.fx_px * e.fx_px + e.fy_px * e.fy_px + e.cx_px * e.cx_px + e.cy_px * e.cy_px) / 4);
    g.distortion_px[name] = e.aligned_rms_px;
  }
  if (truth.T_left_right) {
    const TransformError e = CompareTransform(*truth.T_left_right, *est.T_left_right);
    g.lr_rot_deg = e.rotation_deg, g.lr_t_mm = e.translation_mm;
  }
  if (truth.T_left_ir) {
    const TransformError e = CompareTransform(*truth.T_left_ir, *est.T_left_ir);
    g.li_rot_deg = e.rotation_deg, g.li_t_mm = e.translation_mm;
  }
  if (truth.depth && est.depth) {
    g.shift_px = std::hypot(truth.depth->shift_u_px - est.depth->shift_u_px, truth.depth->shift_v_px - est.depth->shift_v_px);
    for (double z : {1000.0, 2000.0, 3000.0}) g.depth_mm += DepthCorrectionRms(*truth.depth, *est.depth, z) / 3;
  }
  return g;
}

// Strictly better in every group the rig has (a joint result equal to its start fails).
inline void ExpectBetterInEveryGroup(const GroupErrors& joint, const GroupErrors& staged, const RigCalibration& truth) {
  for (const auto& [name, e] : joint.intrinsics_px) {
    EXPECT_LT(e, staged.intrinsics_px.at(name)) << name << " focal length and principal point";
    EXPECT_LT(joint.distortion_px.at(name), staged.distortion_px.at(name)) << name << " distortion";
  }
  if (truth.T_left_right) {
    EXPECT_LT(joint.lr_rot_deg, staged.lr_rot_deg);
    EXPECT_LT(joint.lr_t_mm, staged.lr_t_mm);
  }
  if (truth.T_left_ir) {
    EXPECT_LT(joint.li_rot_deg, staged.li_rot_deg);
    EXPECT_LT(joint.li_t_mm, staged.li_t_mm);
  }
  if (truth.depth) {
    EXPECT_LT(joint.shift_px, staged.shift_px);
    EXPECT_LT(joint.depth_mm, staged.depth_mm);
  }
}

}  // namespace rigcal::test
