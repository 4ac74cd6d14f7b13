// The joint refinement: residuals at the truth are noise, and it beats the staged result.
#include "solver/joint.h"

#include <gtest/gtest.h>

#include "io/simulate.h"
#include "residuals/rigid.h"
#include "solver/compare.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

std::string ScenarioPath(const std::string& name) {
  return std::string(RIGCAL_SOURCE_DIR) + "/datasets/scenarios/" + name + ".yaml";
}

// A start at the truth: the calibration, the board poses and the board margin of the simulation.
StagedResult TruthAsStart(const SimulatedDataset& sim) {
  StagedResult s;
  s.calib = sim.truth;
  for (size_t i = 0; i < sim.board_stems.size(); ++i) s.T_left_board[sim.board_stems[i]] = sim.board_poses[i];
  StagedDepth d;
  d.board_margin_mm = sim.scenario.board.margin_mm;
  s.depth = d;
  return s;
}

// At the true parameters the depth residuals are the simulated noise: zero mean per frame, RMS at
// the noise level. A model that disagreed with the simulator anywhere would show here first.
TEST(Joint, ResidualsAtTheTruthAreNoise) {
  Scenario sc = ReadScenario(ScenarioPath("default"));
  sc.level = SimulationLevel::kObservations;
  sc.board_frames.count = 10;
  sc.wall_frames.count = 3;
  const SimulatedDataset sim = Simulate(sc, 3);
  const CalibrationInput in = InputFromSimulation(sim);
  JointOptions o;
  o.max_iterations = 0;
  o.covariance = false;
  o.depth_step_px = 2;
  const JointResult r = RunJoint(in, TruthAsStart(sim), o);
  for (const auto& s : r.before) {
    if (s.unit == "px") {
      EXPECT_NEAR(s.rms, sc.pixel_noise_px * std::sqrt(2.0), 0.1 * sc.pixel_noise_px) << s.name;
    } else {
      EXPECT_LT(s.rms, 6.0) << s.name;  // noise of 0.8 mm (Z / 1 m)^2 at 0.5-3 m
    }
  }
  for (const auto& [kind, frames] : r.frame_rms)
    for (const auto& [stem, rms] : frames) EXPECT_TRUE(std::isfinite(rms)) << kind << " " << stem;
  for (const auto& [stem, mean] : r.frame_mean.at("board depth")) EXPECT_LT(std::abs(mean), 0.3) << "board " << stem << " mean residual [mm]";
  for (const auto& [stem, mean] : r.frame_mean.at("wall depth")) EXPECT_LT(std::abs(mean), 0.3) << "wall " << stem << " mean residual [mm]";
}

}  // namespace
}  // namespace rigcal

namespace rigcal {
namespace {

TEST(Joint, FromTheTruthStaysNearTheTruth) {
  Scenario sc = ReadScenario(ScenarioPath("default"));
  sc.level = SimulationLevel::kObservations;
  sc.pixel_noise_px = 0.06;  // the detector's accuracy on rendered images
  const SimulatedDataset sim = Simulate(sc, 3);
  const CalibrationInput in = InputFromSimulation(sim);
  JointOptions o;
  o.covariance = false;
  o.depth_step_px = 4;
  o.max_iterations = 30;
  const JointResult r = RunJoint(in, TruthAsStart(sim), o);
  // Measured (seed 3): focal errors <= 0.14 px, f(Z) D within 1.3 mm at 3 m. Correcting the measured
  // depth instead of predicting it (the biased residual) moved the focal lengths by 7-20 px here.
  for (const char* name : {"left", "right", "ir"}) {
    const CameraError e = CompareCamera(sim.truth.cameras.at(name), r.calib.cameras.at(name));
    EXPECT_LT(e.fx_px, 0.5) << name;
    EXPECT_LT(e.aligned_rms_px, 0.3) << name;
  }
  EXPECT_LT(CompareTransform(*sim.truth.T_left_ir, *r.calib.T_left_ir).translation_mm, 0.5);
  EXPECT_LT(DepthCorrectionRms(*sim.truth.depth, *r.calib.depth, 3000.0), 2.5);
}

}  // namespace
}  // namespace rigcal
