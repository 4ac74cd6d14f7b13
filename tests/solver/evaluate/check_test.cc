// rigcal check (solver/evaluate/check.h) on fresh simulated captures: the true calibration is consistent in
// every group, and each of the small errors (2 mm or 0.2 deg in T_left_ir, 1 px in the IR
// focal length) and a depth model without its pattern D is flagged in the group it belongs to.
#include "solver/evaluate/check.h"

#include <algorithm>
#include <functional>
#include <iostream>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "io/calibration_input.h"
#include "io/error.h"
#include "io/scenario.h"
#include "io/simulate.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

// The default rig at observation level (0.3 px corner noise, the scenario's depth noise), seed 7:
// not the data any calibration of these tests was made from.
const SimulatedDataset& Sim() {
  static const SimulatedDataset sim = [] {
    Scenario sc = ReadScenario(test::ScenarioPath("default"));
    sc.level = SimulationLevel::kObservations;
    return Simulate(sc, 7);
  }();
  return sim;
}

const CheckVerdict& Group(const CheckResult& r, const std::string& prefix) {
  for (const auto& v : r.verdicts)
    if (v.group.rfind(prefix, 0) == 0) return v;
  static const CheckVerdict none;
  ADD_FAILURE() << "no group " << prefix;
  return none;
}

Eigen::Matrix4d Rotated(const Eigen::Matrix4d& T, double deg) {
  Eigen::Matrix4d R = Eigen::Matrix4d::Identity();
  R.block<3, 3>(0, 0) = Eigen::AngleAxisd(deg * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  return T * R;
}

TEST(Check, TheTrueCalibrationIsConsistentInEveryGroup) {
  const CheckResult r = CheckCalibration(InputFromSimulation(Sim()), Sim().truth);
  ASSERT_EQ(r.verdicts.size(), 5u);  // three camera pairs, board depth, wall depth
  for (const auto& v : r.verdicts) {
    // Two-sided: a prediction far too large (a ratio well below 1) hides errors as surely as one
    // too small raises false alarms. Below: 0.9, or two of the group's standard errors below 1 where
    // it is that uncertain (the limit is 1 + 4 of them): the board depth's ratio rests on the means of
    // 20 frames, its standard error 0.13; measured 0.93 here, 0.90 in the clang ASan build (the same
    // data through other floating-point code). Corners and walls: 1.00-1.02.
    std::cout << v.group << ": ratio " << v.ratio << ", limit " << v.limit << "\n";
    EXPECT_GT(v.ratio, std::min(0.9, 1.0 - (v.limit - 1.0) / 2)) << v.group;
    EXPECT_LT(v.ratio, 1.1) << v.group;
    EXPECT_TRUE(v.consistent) << v.group;
    EXPECT_GE(v.frames, 8) << v.group;
  }
  EXPECT_TRUE(r.Consistent());
  // Frames whose board is outside the depth view are named, not judged.
  EXPECT_FALSE(r.log.empty());
}

// The calibration's own sigmas enter the board depth's prediction: T_ir_left's tz with a sigma of
// 5 mm and nothing else uncertain moves a board's mean depth by 5 mm x n_z / (n . ray) over its pixels
// (n the board's normal in the IR frame, ray = (x, y, 1)), 5 mm for a board facing the sensor; a calibration without
// sigmas (the truth) adds nothing, and the prediction is the two in quadrature.
TEST(Check, TheCalibrationsSigmasEnterTheBoardDepthsPrediction) {
  const CalibrationInput in = InputFromSimulation(Sim());
  RigCalibration c = Sim().truth;
  Uncertainty u;
  u.names = {"tx", "ty", "tz", "rx", "ry", "rz"};
  u.stddev = {0, 0, 5, 0, 0, 0};
  c.uncertainty["T_left_ir"] = u;
  const CheckResult plain = CheckCalibration(in, Sim().truth), with = CheckCalibration(in, c);
  ASSERT_EQ(plain.depth.size(), with.depth.size());
  std::vector<double> moved;
  for (size_t i = 0; i < with.depth.size(); ++i) {
    const DepthFrameCheck &a = plain.depth[i], &b = with.depth[i];
    ASSERT_EQ(a.stem, b.stem);
    EXPECT_EQ(a.calibration_mm, 0.0) << a.stem;
    if (b.kind != "board") {
      EXPECT_EQ(b.calibration_mm, 0.0) << b.stem;  // a wall's spread about its own plane: no pose
      continue;
    }
    moved.push_back(b.calibration_mm);
    // cos(tilt) / (x sin(tilt) + cos(tilt)) over the board: 0.53-1.4 for the scenario's tilts and places.
    EXPECT_GT(b.calibration_mm, 2.5) << b.stem;
    EXPECT_LT(b.calibration_mm, 10.0) << b.stem;
    EXPECT_NEAR(b.predicted_mm * b.predicted_mm, a.predicted_mm * a.predicted_mm + b.calibration_mm * b.calibration_mm, 1e-6) << b.stem;
  }
  ASSERT_GE(moved.size(), 8u);
  std::nth_element(moved.begin(), moved.begin() + moved.size() / 2, moved.end());
  std::cout << "boards' means moved by 5 mm of tz: median " << moved[moved.size() / 2] << " mm\n";
  EXPECT_GT(moved[moved.size() / 2], 4.0);  // measured 4.65
  EXPECT_LT(moved[moved.size() / 2], 5.5);
  EXPECT_LT(Group(with, "depth boards").ratio, 0.5 * Group(plain, "depth boards").ratio);
}

// The depth model's sigma moves the boards' means too: w0 (f's slope per metre, f(Z_ref = 2 m) held at
// 1, residuals/depth_model_polynomial.h) by 0.5 changes a pixel's correction by f_file(Z_ref) D (Z - Z_ref)
// / 1 m x 0.5; with D = 1 over the map, a board's mean by that at its mean depth (f is linear in Z).
TEST(Check, TheDepthModelsSigmaEntersTheBoardDepthsPrediction) {
  const CalibrationInput in = InputFromSimulation(Sim());
  RigCalibration c = Sim().truth;
  c.depth->distortion_map.setTo(1.0f);
  const std::vector<double>& W = c.depth->params;
  const double k = W[0] + 2000.0 * W[1] + 2000.0 * 2000.0 * W[2];
  c.uncertainty["depth_model"] = {{"w0", "w1"}, {0.5, 0.0}, true, ""};
  c.uncertainty["T_left_ir"] = {{"tx", "ty", "tz", "rx", "ry", "rz"}, {0, 0, 0, 0, 0, 0}, true, ""};
  const CheckResult r = CheckCalibration(in, c);
  int boards = 0;
  for (const DepthFrameCheck& d : r.depth) {
    if (d.kind != "board") continue;
    ++boards;
    // 2% and 0.02 mm for f taken at the measured depth where z_mm is the corrected one's mean.
    const double expected = std::abs(k * (d.z_mm - 2000.0) / 1000.0 * 0.5);
    EXPECT_NEAR(d.calibration_mm, expected, 0.02 * expected + 0.02) << d.stem << " at " << d.z_mm << " mm";
  }
  EXPECT_GE(boards, 8);
}

struct Perturbation {
  std::string name, group;
  std::function<void(RigCalibration*)> apply;
};

TEST(Check, SmallErrorsAreFlaggedInTheirGroup) {
  const CalibrationInput in = InputFromSimulation(Sim());
  const std::vector<Perturbation> cases = {
      {"T_left_ir +2 mm along x", "corners ir-left", [](RigCalibration* c) { (*c->T_left_ir)(0, 3) += 2; }},
      {"T_left_ir +2 mm along z", "corners ir-left", [](RigCalibration* c) { (*c->T_left_ir)(2, 3) += 2; }},
      {"T_left_ir 0.2 deg about y", "corners ir-left", [](RigCalibration* c) { *c->T_left_ir = Rotated(*c->T_left_ir, 0.2); }},
      {"ir fx +1 px", "corners ir-left", [](RigCalibration* c) { c->cameras.at("ir").params[0] += 1; }},
      {"no D", "depth walls", [](RigCalibration* c) { c->depth->distortion_map.release(); }},
  };
  for (const auto& p : cases) {
    RigCalibration c = Sim().truth;
    p.apply(&c);
    const CheckResult r = CheckCalibration(in, c);
    EXPECT_FALSE(r.Consistent()) << p.name;
    const CheckVerdict& v = Group(r, p.group);
    EXPECT_FALSE(v.consistent) << p.name << ": " << v.group << " ratio " << v.ratio << ", limit " << v.limit;
    // What the error does not touch stays consistent: the check does not flag everything at once.
    EXPECT_TRUE(Group(r, "corners left-right").consistent) << p.name;
    std::cout << p.name << ":";
    for (const auto& w : r.verdicts) std::cout << " [" << w.group.substr(0, 18) << " " << w.ratio << " / " << w.limit << "]";
    std::cout << "\n";
  }
}

TEST(Check, ACalibrationOfAnotherRigIsAnError) {
  const CalibrationInput in = InputFromSimulation(Sim());
  RigCalibration c = Sim().truth;
  c.cameras.at("right").width = 640;
  try {
    CheckCalibration(in, c);
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("right is 640x800 px"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rigcal
