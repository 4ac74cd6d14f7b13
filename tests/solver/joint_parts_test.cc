// The joint refinement's parts on their own: the blocks and the gauge in and out, the choice of depth
// samples, holds that really hold, and the noise re-estimation.
#include <gtest/gtest.h>

#include "io/calibration_input.h"
#include "io/simulate.h"
#include "residuals/rigid.h"
#include "solver/compare.h"
#include "solver/depth_samples.h"
#include "solver/joint.h"
#include "solver/joint_blocks.h"
#include "solver/joint_noise.h"
#include "solver/joint_problem.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

using test::ScenarioPath;
using test::TruthAsStart;

SimulatedDataset SmallDefault(int boards, int walls, double pixel_noise, uint64_t seed) {
  Scenario sc = ReadScenario(ScenarioPath("default"));
  sc.level = SimulationLevel::kObservations;
  sc.board_frames.count = boards;
  sc.wall_frames.count = walls;
  sc.pixel_noise_px = pixel_noise;
  return Simulate(sc, seed);
}

// Into the solve's gauge and back: the same calibration, the depth correction f(Z) D unchanged
// although D is renormalised (the grid at every 16th pixel carries the map's values there).
TEST(JointBlocks, GaugeInAndOutKeepsTheCalibration) {
  const SimulatedDataset sim = SmallDefault(6, 2, 0.1, 2);
  const CalibrationInput in = InputFromSimulation(sim);
  std::vector<std::string> log;
  JointOptions o;
  o.d_cell_px = 16;
  JointBlocks b = BlocksFromStart(in, TruthAsStart(sim), o, &log);
  EXPECT_EQ(b.stems.size(), sim.board_stems.size());
  EXPECT_DOUBLE_EQ(b.shift[0], sim.truth.depth->shift_u_px);
  // At a node the grid holds k D there: k = f(2 m) = 1.5e-3 * 2000 + 6e-7 * 2000^2 = 5.4 mm.
  EXPECT_NEAR(b.dmap.nodes[3 * b.dmap.nx + 5], 5.4 * sim.truth.depth->D(5 * 16, 3 * 16), 1e-5);
  const cv::Mat1b all(480, 640, uchar(1));
  const RigCalibration back = CalibrationFromBlocks(b, sim.truth, all);
  for (const auto& [name, cam] : sim.truth.cameras)
    for (size_t i = 0; i < cam.params.size(); ++i) EXPECT_DOUBLE_EQ(back.cameras.at(name).params[i], cam.params[i]) << name;
  EXPECT_LT((*back.T_left_ir - *sim.truth.T_left_ir).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((*back.T_left_right - *sim.truth.T_left_right).cwiseAbs().maxCoeff(), 1e-12);
  // The bilinear grid reproduces the smooth pattern to a fraction of a millimetre at 3 m.
  EXPECT_LT(DepthCorrectionRms(*sim.truth.depth, *back.depth, 3000.0), 0.2);
  EXPECT_GT(DepthCorrectionRms(*sim.truth.depth, *back.depth, 3000.0), 0.0);
  // And the written D has RMS 1 and a non-negative mean.
  const cv::Mat1f& D = back.depth->distortion_map;
  EXPECT_NEAR(std::sqrt(cv::mean(D.mul(D))[0]), 1.0, 1e-6);
  EXPECT_GE(cv::mean(D)[0], 0.0);
}

// Board samples lie on the board (its true depth is the board's at 99.5% of them), inside the outline
// by the inset, and every wall frame gets a starting plane within a few mm of the truth.
TEST(DepthSamples, BoardSamplesSeeTheBoardAndWallsStartNearTheirPlanes) {
  const SimulatedDataset sim = SmallDefault(8, 3, 0.1, 3);
  const CalibrationInput in = InputFromSimulation(sim);
  std::vector<std::string> log;
  JointOptions o;
  o.depth_step_px = 4;
  JointBlocks b = BlocksFromStart(in, TruthAsStart(sim), o, &log);
  const std::vector<DepthSample> samples = ChooseDepthSamples(in, TruthAsStart(sim), o, &b, &log);
  ASSERT_EQ(b.wall_stems.size(), 3u);
  int board = 0, on_board = 0;
  for (size_t f = 0; f < sim.board_stems.size(); ++f) {
    const Eigen::Matrix4d T_ir_board = sim.truth.CameraFromLeft("ir") * sim.board_poses[f];
    cv::Mat1b id;
    TrueDepthMap(sim.truth, sim.scenario.depth, sim.scenario.board, &T_ir_board, nullptr, &id);
    for (const auto& s : samples) {
      if (s.wall || b.stems[s.frame] != sim.board_stems[f]) continue;
      ++board;
      on_board += id(s.v, s.u) == 1;
      EXPECT_EQ(s.u % 4, 0);
      EXPECT_EQ(s.v % 4, 0);
    }
  }
  ASSERT_GT(board, 1000);
  EXPECT_GT(on_board, 0.995 * board);
  for (size_t w = 0; w < b.wall_stems.size(); ++w) {
    const Eigen::Vector4d& truth = sim.wall_planes[w];
    const Eigen::Vector3d m = b.wall_m.at(b.wall_stems[w]);
    // The start plane's depth on the ir axis against the true one: the start's correction is the truth.
    EXPECT_NEAR(1.0 / m.z(), truth(3) / truth(2), 3.0) << b.wall_stems[w];
  }
}

// A held block does not move; the shift's components hold one at a time; D held stays.
TEST(JointProblem, HoldsHold) {
  const SimulatedDataset sim = SmallDefault(8, 3, 0.3, 4);
  const CalibrationInput in = InputFromSimulation(sim);
  StagedResult start = TruthAsStart(sim);
  start.calib.cameras.at("left").params[0] += 2.0;  // a start off the truth, so that a free block would move
  start.calib.cameras.at("ir").params[2] -= 1.5;
  start.calib.depth->shift_u_px += 0.4;
  start.calib.depth->shift_v_px -= 0.3;
  JointOptions o;
  o.depth_step_px = 8;
  o.covariance = false;
  o.hold = {"left", "shift_v", "D"};
  const JointResult r = RunJoint(in, start, o);
  EXPECT_EQ(r.calib.cameras.at("left").params, start.calib.cameras.at("left").params);
  EXPECT_DOUBLE_EQ(r.calib.depth->shift_v_px, start.calib.depth->shift_v_px);
  EXPECT_NE(r.calib.depth->shift_u_px, start.calib.depth->shift_u_px);
  EXPECT_NE(r.calib.cameras.at("ir").params[2], start.calib.cameras.at("ir").params[2]);
  // D held: the correction's shape is the start's (the truth's) to the grid's resolution.
  EXPECT_LT(DepthCorrectionRms(*sim.truth.depth, *r.calib.depth, 2000.0), 0.15);
  o.hold = {"T_left_ir", "shift"};
  const JointResult t = RunJoint(in, start, o);
  EXPECT_LT((*t.calib.T_left_ir - *start.calib.T_left_ir).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_DOUBLE_EQ(t.calib.depth->shift_u_px, start.calib.depth->shift_u_px);
  EXPECT_NE(t.calib.cameras.at("left").params[0], start.calib.cameras.at("left").params[0]);
}

// The estimated noise of each residual type against the simulated one: corners 0.3 px per
// coordinate, depth the scenario's sigma(Z) against the noise model's (0.3 + 1.0 (Z/1 m)^2 mm).
TEST(JointNoise, EstimatesTheSimulatedNoise) {
  const SimulatedDataset sim = SmallDefault(10, 3, 0.3, 5);
  const CalibrationInput in = InputFromSimulation(sim);
  JointOptions o;
  o.depth_step_px = 8;
  std::vector<std::string> log;
  const StagedResult start = TruthAsStart(sim);
  JointBlocks b = BlocksFromStart(in, start, o, &log);
  JointProblem p(in, o, &b, ChooseDepthSamples(in, start, o, &b, &log));
  p.BuildProblem();
  p.SetHolds({});
  const std::vector<std::string> lines = EstimateNoise(&p, o.corner_sigma_px);
  ASSERT_EQ(lines.size(), 5u);
  for (ResidualKind k : {ResidualKind::kLeft, ResidualKind::kRight, ResidualKind::kIr}) {
    EXPECT_GT(o.corner_sigma_px * p.NoiseScale(k), 0.27) << ResidualKindName(k);
    EXPECT_LT(o.corner_sigma_px * p.NoiseScale(k), 0.33) << ResidualKindName(k);
  }
  // Simulated sigma 0.8 (Z / 1 m)^2 against the model's 0.3 + 1.0 (Z / 1 m)^2: between 0.5 and 0.8
  // of it over 1-3 m (0.5 at 1 m, 0.76 at 3 m).
  for (ResidualKind k : {ResidualKind::kBoardDepth, ResidualKind::kWallDepth}) {
    EXPECT_GT(p.NoiseScale(k), 0.5) << ResidualKindName(k);
    EXPECT_LT(p.NoiseScale(k), 0.8) << ResidualKindName(k);
  }
}

}  // namespace
}  // namespace rigcal
