// Frames that contradict the rest (solver/joint/frame_rejection.h): made inconsistent by the simulator in
// each of its three ways, they must all be left out and named, no good frame with them, and the result
// as good as on the same data without them; on clean data nothing is left out.
#include "solver/joint/frame_rejection.h"

#include <algorithm>
#include <iostream>
#include <set>

#include <gtest/gtest.h>

#include "io/calibration_input.h"
#include "io/scenario.h"
#include "io/simulate.h"
#include "solver/calibrate.h"
#include "solver/staged/depth_only_start.h"
#include "solver/start/fast_start.h"
#include "tests/solver/group_errors.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

JointOptions Fast() {
  JointOptions o;
  o.depth_step_px = 4;
  o.covariance = false;
  return o;
}

Scenario DefaultObservations(double inconsistent_share) {
  Scenario sc = ReadScenario(test::ScenarioPath("default"));
  sc.level = SimulationLevel::kObservations;
  sc.inconsistent.share = inconsistent_share;
  return sc;
}

// The residual types a kind of inconsistency must lose (right_pose: either camera of the pair).
bool Explains(const std::string& kind, const std::string& type) {
  if (kind == "moved_depth" || kind == "foreground") return type == "board depth";
  return type == "right corners" || type == "left corners";
}

// The input without every inconsistent frame (corners of every camera and its depth map).
CalibrationInput WithoutFrames(CalibrationInput in, const std::map<std::string, std::string>& bad) {
  in.corners.erase(std::remove_if(in.corners.begin(), in.corners.end(), [&](const CornerObservation& c) { return bad.count(c.stem) > 0; }),
                   in.corners.end());
  in.board_depth.erase(std::remove_if(in.board_depth.begin(), in.board_depth.end(), [&](const auto& d) { return bad.count(d.first) > 0; }),
                       in.board_depth.end());
  return in;
}

// 10% of the 30 board frames in each way (9 frames; seed 1: 3 moved depth, 3 right poses, 3
// foregrounds). Measured on seed 1: all 9 left out in one round, nothing else; every group within
// 1.00-1.1x of the run without them (docs/joint.md, "Frames left out").
void ExpectEveryInconsistentFrameAndOnlyThoseLeftOut(const Scenario& sc, uint64_t seed, size_t min_bad) {
  const SimulatedDataset sim = Simulate(sc, seed);
  ASSERT_GE(sim.inconsistent.size(), min_bad);
  const CalibrationInput in = InputFromSimulation(sim);
  const JointResult j = RunJoint(in, FastStart(in), Fast());
  EXPECT_TRUE(j.frames_judged);
  std::set<std::string> named;
  for (const FrameRejection& r : j.rejected) {
    const auto it = sim.inconsistent.find(r.stem);
    ASSERT_NE(it, sim.inconsistent.end()) << "a good frame left out: " << r.Describe(in.spec.depth.Unit());
    EXPECT_TRUE(Explains(it->second, r.type)) << it->second << " frame " << r.stem << " lost its " << r.type;
    named.insert(r.stem);
  }
  for (const auto& [stem, kind] : sim.inconsistent) EXPECT_TRUE(named.count(stem)) << kind << " frame " << stem << " kept";
  // Named in the report with its figures.
  const std::string report = JointReport(j, StagedResult(), in);
  for (const FrameRejection& r : j.rejected) EXPECT_NE(report.find(r.Describe(in.spec.depth.Unit())), std::string::npos) << r.stem;

  // As good as without the bad frames: each group within 1.2x of that run's error (plus a floor of a
  // few percent of the errors' own size, for the groups whose errors are near zero in both).
  const CalibrationInput clean = WithoutFrames(in, sim.inconsistent);
  JointOptions off = Fast();
  off.reject_frames = false;
  const JointResult ref = RunJoint(clean, FastStart(clean), off);
  const test::GroupErrors e = test::Errors(sim.truth, j.calib), r = test::Errors(sim.truth, ref.calib);
  auto within = [](double got, double want, double floor, const std::string& what) {
    EXPECT_LE(got, 1.2 * want + floor) << what << ": " << got << " against " << want << " without the bad frames";
  };
  for (const auto& [cam, v] : r.intrinsics_px) {
    within(e.intrinsics_px.at(cam), v, 0.02, cam + " intrinsics [px]");
    within(e.distortion_px.at(cam), r.distortion_px.at(cam), 0.01, cam + " distortion [px]");
  }
  if (sim.truth.Has("right")) {
    within(e.lr_t_mm, r.lr_t_mm, 0.01, "T_left_right t [mm]");
    within(e.lr_rot_deg, r.lr_rot_deg, 0.001, "T_left_right rotation [deg]");
  }
  within(e.li_t_mm, r.li_t_mm, 0.01, "T_left_ir t [mm]");
  within(e.li_rot_deg, r.li_rot_deg, 0.001, "T_left_ir rotation [deg]");
  if (!IsDepthOnly(in)) within(e.shift_px, r.shift_px, 0.005, "shift [px]");
  within(e.depth_mm, r.depth_mm, 0.05, "f(Z) D [mm]");
  std::cout << "with rejection / without the frames: T_left_ir " << e.li_t_mm << " / " << r.li_t_mm << " mm, f D " << e.depth_mm
            << " / " << r.depth_mm << " mm, ir " << e.intrinsics_px.at("ir") << " / " << r.intrinsics_px.at("ir") << " px\n";

  // Without the rejection the bad frames reach the joint and the answer is worse (what the rejection
  // above guards), unless the camera guard sees them move the cameras and says so. Seed 1, T_left_ir
  // + f D error: default rig 2.70 mm with the rejection; kept, 1.45 mm with the guard (it trips and
  // falls back to the cameras from their corners and the depth stage's depth part), 5.90 mm without
  // it. kinect-v1: the bad frames touch only depth rows and the guard stays quiet.
  auto error = [&](const JointResult& run) {
    const test::GroupErrors k = test::Errors(sim.truth, run.calib);
    return k.li_t_mm + k.depth_mm;
  };
  const double rejected = e.li_t_mm + e.depth_mm;
  const JointResult kept = RunJoint(in, FastStart(in), off);
  EXPECT_FALSE(kept.frames_judged);
  EXPECT_TRUE(kept.rejected.empty());
  if (!kept.guard_tripped) {
    EXPECT_GT(error(kept), 1.5 * rejected) << "the bad frames did not matter, and the guard was quiet";
  }
  JointOptions unguarded = off;
  unguarded.guard_cameras = false;
  EXPECT_GT(error(RunJoint(in, FastStart(in), unguarded)), 1.5 * rejected) << "the bad frames did not matter";
}

TEST(FrameRejection, DefaultRigLeavesOutEveryInconsistentFrameAndOnlyThose) {
  ExpectEveryInconsistentFrameAndOnlyThoseLeftOut(DefaultObservations(0.1), 1, 6);
}

// kinect-v1 (depth only, raw disparity, corners at observation level), 10% of the 26 board frames
// with the board moved between colour and depth and 10% with a foreground object (no right camera).
TEST(FrameRejection, KinectV1LeavesOutEveryInconsistentFrameAndOnlyThose) {
  Scenario sc = ReadScenario(test::ScenarioPath("kinect-v1"));
  sc.level = SimulationLevel::kObservations;
  sc.inconsistent.share = 0.1;
  sc.inconsistent.kinds = {"moved_depth", "foreground"};
  ExpectEveryInconsistentFrameAndOnlyThoseLeftOut(sc, 1, 4);
}

// --keep keeps a frame in whatever it shows.
TEST(FrameRejection, KeptFramesStayIn) {
  const SimulatedDataset sim = Simulate(DefaultObservations(0.05), 2);
  ASSERT_FALSE(sim.inconsistent.empty());
  const CalibrationInput in = InputFromSimulation(sim);
  JointOptions o = Fast();
  const std::string kept = sim.inconsistent.begin()->first;
  o.keep_frames = {kept};
  const JointResult j = RunJoint(in, FastStart(in), o);
  EXPECT_FALSE(j.rejected.empty());
  for (const auto& r : j.rejected) EXPECT_NE(r.stem, kept);
}

// Clean data, 5 seeds: nothing is left out.
TEST(FrameRejection, CleanDataLosesNothing) {
  for (uint64_t seed : {11, 12, 13, 14, 15}) {
    const CalibrationInput in = InputFromSimulation(Simulate(DefaultObservations(0.0), seed));
    const JointResult j = RunJoint(in, FastStart(in), Fast());
    for (const auto& r : j.rejected) ADD_FAILURE() << "seed " << seed << ": " << r.Describe("mm");
  }
}

}  // namespace
}  // namespace rigcal
