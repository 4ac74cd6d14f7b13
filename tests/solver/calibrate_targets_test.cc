// The joint refinement's targets on rigs its defaults were not tuned to: the vertical-shift scenario
// (narrow fisheye pair, 180-degree-symmetric board, a shift with a vertical part), a corners-only
// pinhole pair, and Monte Carlo checks that the covariance predicts the scatter without bias.
#include "solver/calibrate.h"

#include <cmath>
#include <iostream>

#include <gtest/gtest.h>

#include "io/scenario.h"
#include "io/simulate.h"
#include "solver/evaluate/compare.h"
#include "solver/evaluate/study.h"
#include "tests/solver/group_errors.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

using test::Errors;
using test::GroupErrors;
using test::ScenarioPath;

class VerticalShift : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    sim_ = new SimulatedDataset(Simulate(ReadScenario(ScenarioPath("vertical-shift")), 1));
    in_ = new CalibrationInput(InputFromSimulation(*sim_));
    StagedOptions so;
    so.compare_models = false;
    staged_ = new StagedResult(RunStaged(*in_, so));
    joint_ = new JointResult(RunJoint(*in_, *staged_));
  }
  static void TearDownTestSuite() {
    delete joint_;
    delete staged_;
    delete in_;
    delete sim_;
  }
  static SimulatedDataset* sim_;
  static CalibrationInput* in_;
  static StagedResult* staged_;
  static JointResult* joint_;
};
SimulatedDataset* VerticalShift::sim_ = nullptr;
CalibrationInput* VerticalShift::in_ = nullptr;
StagedResult* VerticalShift::staged_ = nullptr;
JointResult* VerticalShift::joint_ = nullptr;

// shift_v is estimated (not held), within 0.05 px of -0.4; every focal length and principal point
// within 3 of its reported sigmas; the joint better than staged where its errors are not at the
// noise floor of both, and within absolute bounds of about twice the measured errors (seed 1:
// shift (0.049, 0.028) px, T_left_right 0.08 mm / 0.011 deg, T_left_ir 0.075 mm / 0.018 deg).
TEST_F(VerticalShift, EstimatesTheVerticalShiftAndCoversTheErrors) {
  const RigCalibration& c = joint_->calib;
  EXPECT_TRUE(joint_->held.empty()) << joint_->held.front();
  EXPECT_NEAR(c.depth->shift_v_px, -0.4, 0.05);
  EXPECT_NEAR(c.depth->shift_u_px, 3.2, 0.1);
  EXPECT_GT(c.uncertainty.at("depth").stddev[1], 0.0);
  for (const char* cam : {"left", "right", "ir"}) {
    const Uncertainty& u = c.uncertainty.at(cam);
    for (int i = 0; i < 4; ++i)
      EXPECT_LT(std::abs(c.cameras.at(cam).params[i] - sim_->truth.cameras.at(cam).params[i]), 3 * u.stddev[i]) << cam << " " << u.names[i];
  }
  const GroupErrors j = Errors(sim_->truth, c), s = Errors(sim_->truth, staged_->calib);
  EXPECT_LT(j.lr_t_mm, s.lr_t_mm);
  EXPECT_LT(j.lr_rot_deg, s.lr_rot_deg);
  EXPECT_LT(j.li_t_mm, s.li_t_mm);
  EXPECT_LT(j.li_rot_deg, s.li_rot_deg);
  EXPECT_LT(j.shift_px, s.shift_px);
  EXPECT_LT(j.depth_mm, s.depth_mm);
  for (const char* cam : {"left", "right", "ir"}) EXPECT_LT(j.distortion_px.at(cam), s.distortion_px.at(cam)) << cam;
  for (const char* cam : {"left", "right"}) EXPECT_LT(j.intrinsics_px.at(cam), s.intrinsics_px.at(cam)) << cam;
  EXPECT_LT(j.lr_t_mm, 0.2);
  EXPECT_LT(j.li_t_mm, 0.2);
  EXPECT_LT(j.li_rot_deg, 0.04);
  EXPECT_LT(j.shift_px, 0.12);
  EXPECT_LT(DepthCorrectionRms(*sim_->truth.depth, *c.depth, 3000.0), 1.5);
}

// A wrong held parameter shows itself: D held at the staged start (which misses f(Z) D by 1.8 / 4.6 /
// 8.6 mm at 1 / 2 / 3 m) leaves depth residual structure that the model check flags by region, where
// the free D leaves none. (Holding shift_v at 0 instead of -0.4 px is absorbed by T_left_ir and the IR
// principal point within 2 of their sigmas here and leaves no structure above the check's threshold.)
TEST_F(VerticalShift, AWrongHeldParameterShowsInTheModelCheck) {
  JointOptions o;
  o.hold = {"D"};
  o.covariance = false;
  const JointResult held = RunJoint(*in_, *staged_, o);
  int depth_regions = 0;
  for (const auto& f : held.model_check.flags) depth_regions += f.type == "depth" && f.where.rfind("region", 0) == 0;
  EXPECT_GE(depth_regions, 5) << held.model_check.flags.size() << " flags";
  EXPECT_TRUE(joint_->model_check.flags.empty()) << joint_->model_check.flags.front().Describe("");
}

// Corners only (no IR, no depth): both methods are near the noise floor here, so one realization
// can go either way; the mean over three seeds is compared.
TEST(Joint, BeatsStagedOnThePinholeStereoScenario) {
  GroupErrors joint_mean, staged_mean;
  const int seeds = 3;
  auto accumulate = [&](GroupErrors* acc, const GroupErrors& e) {
    for (const auto& [n, v] : e.intrinsics_px) acc->intrinsics_px[n] += v / seeds, acc->distortion_px[n] += e.distortion_px.at(n) / seeds;
    acc->lr_rot_deg += e.lr_rot_deg / seeds;
    acc->lr_t_mm += e.lr_t_mm / seeds;
  };
  RigCalibration truth;
  for (int seed = 2; seed < 2 + seeds; ++seed) {
    const SimulatedDataset sim = Simulate(ReadScenario(ScenarioPath("pinhole-stereo")), seed);
    truth = sim.truth;
    const CalibrationInput in = InputFromSimulation(sim);
    StagedOptions so;
    so.compare_models = false;
    const StagedResult staged = RunStaged(in, so);
    const JointResult joint = RunJoint(in, staged);
    accumulate(&joint_mean, Errors(sim.truth, joint.calib));
    accumulate(&staged_mean, Errors(sim.truth, staged.calib));
  }
  test::ExpectBetterInEveryGroup(joint_mean, staged_mean, truth);
}

// Monte Carlo through the study runner: per parameter the spread of the signed errors against the
// RMS predicted sigma, and the mean error against its standard error.
struct Coverage {
  std::vector<EfficiencyRow> rows;
  int failed = 0;
};
Coverage RunCoverage(const std::string& scenario, const Settings& set, int realizations) {
  StudySpec spec;
  spec.name = "coverage";
  spec.scenario = ReadScenario(ScenarioPath(scenario));
  spec.realizations = realizations;
  spec.seed = 7;
  spec.fixed = set;
  std::vector<StudyRecord> records;
  std::vector<std::string> columns;
  Coverage c;
  for (int r = 0; r < realizations; ++r) {
    const StudyOutcome o = RunStudyRealization(spec, {}, r);
    if (!o.ok) {
      ++c.failed;
      continue;
    }
    records.push_back({0, r, true, "", o.seconds, o.iterations, o.values});
    if (columns.empty()) {
      for (const auto& [k, v] : o.values)
        if (k.rfind("sigma_", 0) == 0) columns.push_back(k);
    }
  }
  c.rows = StudyEfficiency(records, 0, columns);
  return c;
}

// Per parameter the ratio's own spread with n = 20 realizations is 1/sqrt(2 n) = 16%, so a band of
// 0.8-1.2 per parameter would fail a perfect covariance for a fifth of the parameters. The test
// bounds the pooled ratio (the RMS over parameters) within 0.85-1.15 and each parameter within its
// 99.9% range for 20 realizations, 0.55-1.5; the mean signed error of each within 3.5 standard errors.
void ExpectCoverage(const Coverage& c, const std::string& what) {
  EXPECT_EQ(c.failed, 0) << what;
  ASSERT_GT(c.rows.size(), 10u) << what;
  double sq = 0;
  for (const auto& r : c.rows) {
    sq += r.ratio * r.ratio;
    EXPECT_GT(r.ratio, 0.55) << what << " " << r.parameter;
    EXPECT_LT(r.ratio, 1.5) << what << " " << r.parameter;
    EXPECT_LT(std::abs(r.mean_error) / (r.sd_error / std::sqrt(r.n)), 3.5) << what << " " << r.parameter << " mean error " << r.mean_error;
  }
  const double pooled = std::sqrt(sq / c.rows.size());
  std::cout << what << ": pooled ratio " << pooled << " over " << c.rows.size() << " parameters\n";
  EXPECT_GT(pooled, 0.85) << what;
  EXPECT_LT(pooled, 1.15) << what;
}

// The corners-only pinhole pair at 1 px: the covariance used to fail as rank-deficient in 10 of 10
// runs, and then predicted 1.6x the scatter of the principal points with a Cauchy loss at 1 sigma.
TEST(JointCoverage, PinholeStereoAtOnePixel) {
  ExpectCoverage(RunCoverage("pinhole-stereo", {{"method", "joint"}, {"pixel_noise_px", "1.0"}}, 20), "pinhole-stereo 1 px");
}

// The default rig at 0.3 px with 20 boards and every 8th depth pixel, to stay fast (the full rig's
// 20 realizations are datasets/studies/coverage-default.yaml, docs/studies.md). With fewer data, 12
// boards and 4 walls, the focal lengths scatter 1.5x their predicted sigma: board depth and walls
// together tie the depth scale to f(Z)'s shape and D, weakly and non-linearly (corners only, walls
// only or board depth only: 1.0-1.2x). Measured with 20 boards: 1.14x for the left focal length.
TEST(JointCoverage, DefaultRigAtObservationLevel) {
  ExpectCoverage(RunCoverage("default", {{"method", "joint"}, {"pixel_noise_px", "0.3"}, {"board_frames", "20"},
                                         {"depth_step_px", "8"}},
                             20),
                 "default 0.3 px");
}

// The second paper's layout (kinect-comparison: boards only, all at about 3 m, no walls): with D free,
// D traded with the IR camera (ir fx 5-10 px off with a sigma of 0.7 px in half of 50 realizations,
// f(Z) D 10-26 mm where the truth has none). Without walls D's shape is held flat (its mean, a
// correction by distance alone, stays free) and named; the IR focal length then lands within 3 of its
// sigmas (measured: 0.04 px off, sigma 0.2 px, this seed, when D was held whole).
TEST(Joint, WithoutWallsDIsHeldAndTheIrCameraIsRight) {
  const SimulatedDataset sim = Simulate(ReadScenario(ScenarioPath("kinect-comparison")), 1007923);
  const CalibrationInput in = InputFromSimulation(sim);
  JointOptions o;
  o.depth_step_px = 4;
  const JointResult j = RunJoint(in, RunStaged(in), o);
  bool named = false;
  for (const auto& h : j.held) named |= h.rfind("D's shape: no wall frames", 0) == 0;
  EXPECT_TRUE(named) << ::testing::PrintToString(j.held);
  const Camera& ir = j.calib.cameras.at("ir");
  const double sigma_fx = j.calib.uncertainty.at("ir").stddev.at(0);
  ASSERT_GT(sigma_fx, 0.0);
  EXPECT_LT(std::abs(ir.fx() - sim.truth.cameras.at("ir").fx()), 3 * sigma_fx) << "sigma " << sigma_fx;
  EXPECT_LT(DepthCorrectionRms(*sim.truth.depth, *j.calib.depth, 3000.0), 1.0) << "f(Z) D where the truth has none";
  // The option frees it again.
  o.estimate_d_without_walls = true;
  o.covariance = false;
  const JointResult free = RunJoint(in, RunStaged(in), o);
  for (const auto& h : free.held) EXPECT_NE(h.rfind("D's shape: no wall frames", 0), 0u) << h;
}

}  // namespace
}  // namespace rigcal
