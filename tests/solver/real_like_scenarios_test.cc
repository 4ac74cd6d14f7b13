// The scenarios that teach the simulator what real RGB-D sensors do (issue 27): kinect-v1-real (colour
// at 1280x1024 against 640x480 raw disparity, the dead right columns, a board on a larger panel, a tenth
// of the frames with colour and depth from different moments) and kinect-v2 (1920x1080 colour, dark
// 16-bit IR with saturated speckles, ToF depth in mm with a distance-dependent offset, a small
// 180-degree-symmetric 5x7 board printed with white corner squares, no walls). Over 5 seeds at the
// observation level every intrinsic lies within 3 of its reported sigmas, and no run lets the depth move
// a camera beyond the guard without saying so; one seed at the image level goes through detection.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "io/calibration_input.h"
#include "io/scenario.h"
#include "io/simulate.h"
#include "solver/calibrate.h"
#include "solver/evaluate/compare.h"
#include "solver/start/fast_start.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

// Every intrinsic with a sigma within `k` of it from the truth; returns the largest error in sigmas.
double WorstIntrinsic(const RigCalibration& truth, const RigCalibration& c, double k, const std::string& what) {
  double worst = 0;
  for (const auto& [cam, e] : c.cameras) {
    const Camera& t = truth.cameras.at(cam);
    const Uncertainty& u = c.uncertainty.at(cam);
    for (size_t i = 0; i < e.params.size(); ++i) {
      if (!(u.stddev[i] > 0) || !std::isfinite(u.stddev[i])) continue;  // held
      const double z = std::abs(e.params[i] - t.params[i]) / u.stddev[i];
      worst = std::max(worst, z);
      EXPECT_LT(z, k) << what << ": " << cam << "." << u.names[i] << " " << e.params[i] << " against " << t.params[i] << " +- "
                      << u.stddev[i];
    }
  }
  return worst;
}

// The guard's moves as the result reports them: beyond the limit only with the fall-back said.
void ExpectGuardHonest(const JointResult& r, const std::string& what) {
  ASSERT_FALSE(r.guard_moves.empty()) << what << ": no camera guarded";
  if (r.guard_tripped) {
    bool said = false;
    for (const auto& w : r.warnings) said |= w.find("beyond 3 of its corners-only sigmas") != std::string::npos;
    EXPECT_TRUE(said) << what;
  }
}

void Seeds(const std::string& scenario, uint64_t first, uint64_t last, double k) {
  Scenario sc = ReadScenario(test::ScenarioPath(scenario));
  sc.level = SimulationLevel::kObservations;
  double worst = 0;
  for (uint64_t seed = first; seed <= last; ++seed) {
    const SimulatedDataset sim = Simulate(sc, seed);
    const CalibrationInput in = InputFromSimulation(sim);
    JointOptions o;
    o.depth_step_px = 4;
    const JointResult r = RunJoint(in, FastStart(in), o);
    const std::string what = scenario + " seed " + std::to_string(seed);
    worst = std::max(worst, WorstIntrinsic(sim.truth, r.calib, k, what));
    ExpectGuardHonest(r, what);
    std::cout << what << ": largest intrinsic error " << worst << " sigmas, guard " << r.guard_moves.front()
              << (r.guard_tripped ? " (tripped)" : "") << "\n";
  }
}

TEST(RealLikeScenarios, KinectV1RealFiveSeeds) { Seeds("kinect-v1-real", 11, 15, 3.0); }
TEST(RealLikeScenarios, KinectV2FiveSeeds) { Seeds("kinect-v2", 11, 15, 3.0); }

// A rig like the paper's without walls (issue 31: held-out rigs of this kind must have every intrinsic
// within 3.5 of its sigmas). D's shape held flat where the truth's is not lets the board depth pull the
// cameras; where the guard trips the cameras are the corners' and so are their sigmas. Seeds 2 and 3
// were 22.5 and 10.5 sigmas off with the holds taken as exact, 8.5 and 6.8 with their spread
// considered, 1.2 and 2.5 with the corners' sigmas after the guard (seeds 1-8: at most 2.98).
TEST(RealLikeScenarios, DefaultNoWallsThreeSeeds) { Seeds("default-no-walls", 1, 3, 3.5); }

// The depth shift on the same rig, seeds of coverage-default-no-walls (docs/studies.md): within 3.5 of
// its sigma, and that sigma below the 3 px that a held shift carries (a shift the data determine is
// not less known than one held). 11031710 and 11087143 were 7.0 and 5.3 px off at sigmas of 0.3-0.7
// while the guard's fall-back put f(Z)'s shape back at its start; 11063386's sigma was 167 px for an
// error of 1.4 while D's spreads were taken at Z_ref where its f passes near zero. Measured now:
// 0.26 / 0.20 (v 0.64 / 0.21), 0.77 / 0.32, 1.41 / 0.96 px (error / sigma, u).
TEST(RealLikeScenarios, DefaultNoWallsShiftWithinItsSigmas) {
  Scenario sc = ReadScenario(test::ScenarioPath("default-no-walls"));
  sc.level = SimulationLevel::kObservations;
  for (uint64_t seed : {11031710u, 11087143u, 11063386u}) {
    const SimulatedDataset sim = Simulate(sc, seed);
    const CalibrationInput in = InputFromSimulation(sim);
    JointOptions o;
    o.depth_step_px = 4;
    const JointResult r = RunJoint(in, FastStart(in), o);
    const DepthCalibration &d = *r.calib.depth, &t = *sim.truth.depth;
    const Uncertainty& u = r.calib.uncertainty.at("depth");  // shift_u, shift_v first
    ASSERT_GE(u.stddev.size(), 2u);
    const double got[2] = {d.shift_u_px, d.shift_v_px}, want[2] = {t.shift_u_px, t.shift_v_px}, sigma[2] = {u.stddev[0], u.stddev[1]};
    for (int i = 0; i < 2; ++i) {
      const std::string what = "seed " + std::to_string(seed) + (i ? " shift_v " : " shift_u ") + std::to_string(got[i]) + " against " +
                               std::to_string(want[i]) + " +- " + std::to_string(sigma[i]);
      ASSERT_TRUE(sigma[i] > 0 && std::isfinite(sigma[i])) << what;
      EXPECT_LT(std::abs(got[i] - want[i]), 3.5 * sigma[i]) << what;
      EXPECT_LT(sigma[i], o.consider_shift_px) << what;
    }
  }
}

// Held-out rigs of issue 31's kind: the paper's rig without walls, 15 boards out to 3 m, and a sensor
// whose D is larger than the paper's: 1.4 times (W = 0, 1.9e-3, 1e-6: f(Z) D of 2.9 / 7.8 / 14.7 mm at
// 1 / 2 / 3 m where default-no-walls has 2.1 / 5.4 / 9.9) and 2 times (W = 0, 3e-3, 1.2e-6). Seed 2's
// IR cx was 6.1 px off at a sigma of 1.16 px (5.2 sigmas) and 7.6 px at 2.1 (3.6) while the board
// depth showed structure beyond its noise (pools scattering 2.8 times, and 0.72 / 0.83 mm of it at the
// solution against the paper's D's 0-0.27 mm); the spreads of the held-flat D now grow with it:
// 2.5 and 2.6 sigmas (seeds 1-8 / 1-6: at most 2.52 / 2.60).
TEST(RealLikeScenarios, NoWallsDLargerThanThePapersWithinItsSigmas) {
  for (const std::vector<double>& W : {std::vector<double>{0.0, 1.9e-3, 1.0e-6}, std::vector<double>{0.0, 3.0e-3, 1.2e-6}}) {
    Scenario sc = ReadScenario(test::ScenarioPath("default-no-walls"));
    sc.level = SimulationLevel::kObservations;
    sc.board_frames.count = 15;
    sc.board_frames.max_mm = 3000.0;
    sc.rig.depth->params = W;
    const SimulatedDataset sim = Simulate(sc, 2);
    const CalibrationInput in = InputFromSimulation(sim);
    JointOptions o;
    o.depth_step_px = 4;
    const JointResult r = RunJoint(in, FastStart(in), o);
    const std::string what = "no walls, W1 " + std::to_string(W[1]) + ", seed 2";
    EXPECT_LT(WorstIntrinsic(sim.truth, r.calib, 3.5, what), 3.5) << what;
    bool widened = false;
    for (const std::string& l : r.considered) widened |= l.find("times the structure of the paper's D") != std::string::npos;
    EXPECT_TRUE(widened) << what << ": the board depth's structure widens D's spreads: " << ::testing::PrintToString(r.considered);
  }
}

// The guard's fall-back where the final problem has no value at the depth stage's depth part: IR
// corners in a quarter of 30 frames, no walls, D 1.4 times the paper's with W0 = 1, seed 1. The joint
// dragged T_left_ir 61.9 mm and 2.1 deg off (the guard saw 204 corners-only sigmas) and the fall-back
// gave up; now it keeps the final depth part with the corners' cameras, chooses the board pixels
// again, and lands 0.30 mm and 0.19 deg from the truth, every intrinsic within 1.7 of its sigmas.
TEST(RealLikeScenarios, GuardFallsBackToTheCornersWhenTheDepthStageNoLongerFits) {
  Scenario sc = ReadScenario(test::ScenarioPath("default-no-walls"));
  sc.level = SimulationLevel::kObservations;
  sc.board_frames.ir_fraction = 0.25;
  sc.rig.depth->params = {1.0, 1.0e-3, 1.2e-6};
  const SimulatedDataset sim = Simulate(sc, 1);
  const CalibrationInput in = InputFromSimulation(sim);
  JointOptions o;
  o.depth_step_px = 4;
  const JointResult r = RunJoint(in, FastStart(in), o);
  ASSERT_TRUE(r.guard_tripped);
  for (const std::string& w : r.warnings) EXPECT_EQ(w.find("could not fall back"), std::string::npos) << w;
  const TransformError e = CompareTransform(*sim.truth.T_left_ir, *r.calib.T_left_ir);
  EXPECT_LT(e.translation_mm, 1.5);
  EXPECT_LT(e.rotation_deg, 0.5);
  EXPECT_LT(WorstIntrinsic(sim.truth, r.calib, 3.5, "ir in a quarter of the frames, seed 1"), 3.5);
}

// kinect-v1-real at the image level, seed 3: frame 015's depth is from a board moved 30-120 mm (one
// of the scenario's inconsistent frames, sim.inconsistent). The depth-only start finds its plane at
// odds with the others'; the joint holds its board depth back from the first solves, then judges it
// with the rest and leaves it out, and only it. Before (2026-12-25), the depth stage fitted it:
// T_left_ir 141 mm and the depth camera's f 50 px off, an honest frame (021) rejected instead and the
// result flagged by its own check (ratio 14.7). Measured now: 2.05 mm, ir fx 0.41 px.
TEST(RealLikeScenarios, KinectV1RealMovedFrameHeldBackFromTheFirstSolves) {
  const SimulatedDataset sim = Simulate(ReadScenario(test::ScenarioPath("kinect-v1-real")), 3);
  ASSERT_EQ(sim.inconsistent.count("015"), 1u) << "the scenario's moved frame is not where this test expects it";
  const CalibrationInput in = InputFromSimulation(sim);
  const StagedResult start = FastStart(in);
  EXPECT_NE(std::find(start.depth_disagreeing.begin(), start.depth_disagreeing.end(), "015"), start.depth_disagreeing.end());
  const JointResult r = RunJoint(in, start);
  std::set<std::string> depth_out;
  for (const FrameRejection& f : r.rejected)
    if (f.type == "board depth") depth_out.insert(f.stem);
  EXPECT_EQ(depth_out, std::set<std::string>{"015"});
  for (const auto& w : r.warnings) EXPECT_EQ(w.find("the depth model does not explain the board depth"), std::string::npos) << w;
  const TransformError e = CompareTransform(*sim.truth.T_left_ir, *r.calib.T_left_ir);
  std::cout << "kinect-v1-real image level seed 3: T_left_ir " << e.translation_mm << " mm, " << e.rotation_deg << " deg\n";
  EXPECT_LT(e.translation_mm, 4.0);
  EXPECT_LT(e.rotation_deg, 0.3);
  EXPECT_LT(std::abs(r.calib.cameras.at("ir").fx() - sim.truth.cameras.at("ir").fx()), 3.0);
}

// kinect-v1-handheld at the image level, every 4th depth pixel, without the covariance: each board
// frame whose depth the joint leaves out must be a moved one (sim.inconsistent); the count of those
// out, and T_left_ir's error.
TransformError HandheldMovedFramesLeftOut(int seed, int* moved_out) {
  const SimulatedDataset sim = Simulate(ReadScenario(test::ScenarioPath("kinect-v1-handheld")), seed);
  EXPECT_EQ(sim.inconsistent.size(), 5u);
  const CalibrationInput in = InputFromSimulation(sim);
  JointOptions o;
  o.depth_step_px = 4;
  o.covariance = false;
  const JointResult r = RunJoint(in, FastStart(in), o);
  *moved_out = 0;
  for (const FrameRejection& f : r.rejected) {
    if (f.type != "board depth") continue;
    EXPECT_EQ(sim.inconsistent.count(f.stem), 1u) << "an honest frame's depth left out: " << f.Describe("disparity");
    *moved_out += sim.inconsistent.count(f.stem) > 0;
  }
  const TransformError e = CompareTransform(*sim.truth.T_left_ir, *r.calib.T_left_ir);
  std::cout << "kinect-v1-handheld image level seed " << seed << ": " << *moved_out << " of 5 moved frames' depth left out, T_left_ir "
            << e.translation_mm << " mm, " << e.rotation_deg << " deg\n";
  return e;
}

// kinect-v1-handheld, seeds 22 and 24: 5 of their 24 board frames have their depth from a board moved
// 30-120 mm. Seed 22: the first solve fits them in part, so honest frames' depth medians grow too;
// frame 000's was 1.33 sigmas of the depth noise (12.2 of its pose) after three others had gone, under
// the judge's former floor of 1.5, and T_left_ir ended 24.1 mm off (30.9 mm at every depth pixel);
// with the floor at 1.0, 1.49 mm. Seed 24: the depth-only start's bar (10 mm or 1 deg off the planes'
// consensus) names 4 of the 5 moved frames and one honest; the fifth (023) ranks 7th of 24 and is held
// back with them. Before (2026-12-25), with the planes fitted by total least squares, the bar named 8
// (4 moved), over 10% of the frames, and all went in: the depth stage fitted them and T_left_ir ended
// 19.0 mm off (every depth pixel, `rigcal calibrate`), flagged by the guard. Measured now: seed 22 5 of
// 5 out, 1.46 mm; seed 24 5 of 5, 1.50 mm.
TEST(RealLikeScenarios, KinectV1HandheldFifthOfTheFramesMoved) {
  for (int seed : {22, 24}) {
    int moved_out = 0;
    const TransformError e = HandheldMovedFramesLeftOut(seed, &moved_out);
    EXPECT_GE(moved_out, 4) << "seed " << seed;
    EXPECT_LT(e.translation_mm, 4.0) << "seed " << seed;
    EXPECT_LT(e.rotation_deg, 0.3) << "seed " << seed;
  }
}

// Image level, seed 1: the 16-bit IR images are stretched and said to be; the symmetric, white-cornered
// board is found in every camera; the depth offset by distance (24 mm at 1 m) is taken by D's free
// mean; the cameras within 3 of their sigmas. Measured: left within 0.2 px, IR 0.08 px, T_left_ir
// 0.015 mm, f(Z) D 0.10 mm at 1 m.
TEST(RealLikeScenarios, KinectV2ImageLevel) {
  const SimulatedDataset sim = Simulate(ReadScenario(test::ScenarioPath("kinect-v2")), 1);
  const CalibrationInput in = InputFromSimulation(sim);
  bool stretched = false;
  for (const auto& n : in.notes) stretched |= n.find("ir: 30 of 30 images: 16-bit values stretched") != std::string::npos;
  EXPECT_TRUE(stretched) << ::testing::PrintToString(in.notes);
  int left = 0, ir = 0;
  for (const auto& ob : in.corners) left += ob.camera == "left", ir += ob.camera == "ir";
  EXPECT_GE(left, 27);  // of 30
  EXPECT_GE(ir, 20);
  JointOptions o;
  o.depth_step_px = 4;
  const JointResult r = RunJoint(in, FastStart(in), o);
  WorstIntrinsic(sim.truth, r.calib, 3.0, "kinect-v2 image level");
  ExpectGuardHonest(r, "kinect-v2 image level");
  EXPECT_FALSE(r.guard_tripped);
  EXPECT_LT(DepthCorrectionRms(*sim.truth.depth, *r.calib.depth, 1000.0), 1.0);
  EXPECT_LT(CompareTransform(*sim.truth.T_left_ir, *r.calib.T_left_ir).translation_mm, 0.5);
}

}  // namespace
}  // namespace rigcal
