// The start from a calibration made elsewhere (solver/start/initial_start.h): the calibration kept as it is,
// board poses through its left camera against the simulation's true poses, what it lacks from the
// fast start, and calibrations that cannot describe the dataset refused by name. The joint from such
// a start is checked end to end in tests/tools/cli_test.cc (Cli.CalibrateFromAnImportedCalibration).
#include "solver/start/initial_start.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "io/calibration_input.h"
#include "io/error.h"
#include "io/scenario.h"
#include "io/simulate.h"
#include "residuals/rigid.h"
#include "solver/evaluate/compare.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

SimulatedDataset Sim() {
  Scenario sc = ReadScenario(test::ScenarioPath("default"));
  sc.level = SimulationLevel::kObservations;
  sc.pixel_noise_px = 0.1;
  return Simulate(sc, 3);
}

bool Logged(const StagedResult& r, const std::string& a) {
  return std::any_of(r.log.begin(), r.log.end(), [&](const std::string& l) { return l.find(a) != std::string::npos; });
}

TEST(InitialStart, KeepsTheCalibrationAndFindsTheBoardPoses) {
  const SimulatedDataset sim = Sim();
  CalibrationInput in = InputFromSimulation(sim);
  in.corners = sim.true_corners;  // exact projections: the poses must come out exact
  const StagedResult s = StartFromCalibration(in, sim.truth, "truth.yaml");
  for (const auto& [name, cam] : sim.truth.cameras) EXPECT_EQ(s.calib.cameras.at(name).params, cam.params) << name;
  EXPECT_EQ(*s.calib.T_left_ir, *sim.truth.T_left_ir);
  ASSERT_TRUE(s.calib.depth && s.depth);
  EXPECT_FALSE(s.depth->provisional) << "its own depth model is the start";
  EXPECT_EQ(s.calib.depth->params, sim.truth.depth->params);
  EXPECT_EQ(cv::norm(s.calib.depth->distortion_map, sim.truth.depth->distortion_map, cv::NORM_INF), 0.0);
  ASSERT_TRUE(s.rect);
  // PnP through the true left camera on exact corners: every pose within 1e-3 mm and 1e-4 deg of the
  // truth (a pose in the wrong direction or another camera's is millimetres to metres off).
  int checked = 0;
  for (size_t i = 0; i < sim.board_stems.size(); ++i) {
    if (!s.T_left_board.count(sim.board_stems[i])) continue;
    const TransformError e = CompareTransform(sim.board_poses[i], s.T_left_board.at(sim.board_stems[i]));
    EXPECT_LT(e.translation_mm, 1e-3) << sim.board_stems[i];
    EXPECT_LT(e.rotation_deg, 1e-4) << sim.board_stems[i];
    ++checked;
  }
  EXPECT_GE(checked, static_cast<int>(in.StemsWith({"left"}).size()));
  EXPECT_GT(checked, 20);
}

// ROS camera_info has no ir transform and no depth model: the ir camera comes from the fast start,
// the depth model is left to the joint, and the log names both.
TEST(InitialStart, WhatTheCalibrationLacksComesFromTheFastStart) {
  const SimulatedDataset sim = Sim();
  const CalibrationInput in = InputFromSimulation(sim);
  RigCalibration stereo = sim.truth;
  stereo.cameras.erase("ir");
  stereo.T_left_ir.reset();
  stereo.depth.reset();
  const StagedResult s = StartFromCalibration(in, stereo, "ros/left.yaml");
  EXPECT_EQ(s.calib.cameras.at("left").params, sim.truth.cameras.at("left").params);
  ASSERT_TRUE(s.calib.Has("ir") && s.calib.T_left_ir);
  // A start, not a result: measured 2.2 px (gcc Release) and 3.9 px (clang with sanitizers) over the
  // whole image, most of it the distortion's extrapolation to the corners; a camera left at the
  // depth-only default (f = 0.9 w) or missing would be tens of px off.
  EXPECT_LT(CompareCamera(sim.truth.cameras.at("ir"), s.calib.cameras.at("ir")).projection_rms_px, 6.0);
  EXPECT_LT(CompareCamera(sim.truth.cameras.at("ir"), s.calib.cameras.at("ir")).fx_px, 5.0);
  EXPECT_LT(CompareTransform(*sim.truth.T_left_ir, *s.calib.T_left_ir).translation_mm, 10.0);
  ASSERT_TRUE(s.depth);
  EXPECT_TRUE(s.depth->provisional);
  EXPECT_TRUE(Logged(s, "ir from the fast start")) << "no log line for the ir camera";
  EXPECT_TRUE(Logged(s, "has no depth model")) << "no log line for the depth model";
}

TEST(InitialStart, CalibrationsOfAnotherRigAreRefusedByName) {
  const SimulatedDataset sim = Sim();
  const CalibrationInput in = InputFromSimulation(sim);
  auto expect_error = [&](const RigCalibration& c, const std::string& words) {
    try {
      StartFromCalibration(in, c, "other.yaml");
      ADD_FAILURE() << words << ": accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("other.yaml"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  RigCalibration c = sim.truth;
  c.cameras.at("right").width /= 2;
  expect_error(c, "the dataset's right images are");
  c = sim.truth;
  Camera& ir = c.cameras.at("ir");
  ir = Camera::Make(CameraModelType::kFisheye, ir.width, ir.height, ir.fx(), ir.fy(), ir.cx(), ir.cy(), {0, 0, 0, 0});
  expect_error(c, "is a fisheye camera");
  c = sim.truth;
  c.depth->measurement.encoding = DepthEncoding::kKinectDisparity;
  c.depth->model = "herrera";
  c.depth->params = c.depth->Model().Identity(DepthEncoding::kKinectDisparity);
  expect_error(c, "kinect_disparity");
  c = sim.truth;
  c.cameras.erase("left");
  expect_error(c, "no left camera");
}

}  // namespace
}  // namespace rigcal
