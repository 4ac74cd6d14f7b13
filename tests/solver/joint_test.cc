// The joint refinement: residuals at the truth are noise, and it beats the staged result.
#include "solver/joint.h"

#include <random>

#include <gtest/gtest.h>

#include "io/simulate.h"
#include "residuals/depth_model.h"
#include "residuals/rigid.h"
#include "io/calibration_file.h"
#include "solver/apply.h"
#include "solver/compare.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

using test::ScenarioPath;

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

namespace rigcal {
namespace {

// Per group errors, the figures the issue names.
struct GroupErrors {
  std::map<std::string, double> intrinsics_px;  // RMS of |dfx|, |dfy|, |dcx|, |dcy| per camera
  std::map<std::string, double> distortion_px;  // projection difference after the best rotation
  double lr_rot_deg = 0, lr_t_mm = 0, li_rot_deg = 0, li_t_mm = 0, shift_px = 0, depth_mm = 0;
};

GroupErrors Errors(const RigCalibration& truth, const RigCalibration& est) {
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
  if (truth.depth) {
    g.shift_px = std::hypot(truth.depth->shift_u_px - est.depth->shift_u_px, truth.depth->shift_v_px - est.depth->shift_v_px);
    for (double z : {1000.0, 2000.0, 3000.0}) g.depth_mm += DepthCorrectionRms(*truth.depth, *est.depth, z) / 3;
  }
  return g;
}

void ExpectJointBeatsStaged(const GroupErrors& joint, const GroupErrors& staged) {
  for (const auto& [name, e] : joint.intrinsics_px) {
    EXPECT_LT(e, staged.intrinsics_px.at(name)) << name << " focal length and principal point";
    EXPECT_LT(joint.distortion_px.at(name), staged.distortion_px.at(name)) << name << " distortion";
  }
  EXPECT_LE(joint.lr_rot_deg, staged.lr_rot_deg);
  EXPECT_LE(joint.lr_t_mm, staged.lr_t_mm);
  EXPECT_LE(joint.li_rot_deg, staged.li_rot_deg);
  EXPECT_LE(joint.li_t_mm, staged.li_t_mm);
  EXPECT_LE(joint.shift_px, staged.shift_px);
  EXPECT_LE(joint.depth_mm, staged.depth_mm);
}

// The default scenario at image level: rendered, detected, staged, joint (shared by the tests below).
class JointDefault : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    SimulateOptions so;
    so.view_truth = true;  // for the registration check with the joint calibration
    sim_ = new SimulatedDataset(Simulate(ReadScenario(ScenarioPath("default")), 1, so));
    in_ = new CalibrationInput(InputFromSimulation(*sim_));
    staged_ = new StagedResult(RunStaged(*in_));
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
SimulatedDataset* JointDefault::sim_ = nullptr;
CalibrationInput* JointDefault::in_ = nullptr;
StagedResult* JointDefault::staged_ = nullptr;
JointResult* JointDefault::joint_ = nullptr;

TEST_F(JointDefault, BeatsStagedInEveryGroup) {
  ExpectJointBeatsStaged(Errors(sim_->truth, joint_->calib), Errors(sim_->truth, staged_->calib));
  EXPECT_TRUE(joint_->converged) << joint_->brief_report;
  EXPECT_NE(joint_->linear_solver.find("SCHUR"), std::string::npos) << joint_->linear_solver;
}

// After correction, the depth residual on board and wall pixels is the simulated noise (within 10%):
// corrected depth along the estimated rays against the true surfaces.
TEST_F(JointDefault, CorrectedDepthResidualIsAtTheNoiseLevel) {
  const RigCalibration& est = joint_->calib;
  const DepthCalibration& dm = *est.depth;
  const DepthSimulation& ns = sim_->scenario.depth;
  for (const char* kind : {"depth", "wall"}) {
    double sq = 0, expected = 0;
    long n = 0;
    const auto& maps = sim_->images.at(kind);
    for (const auto& [stem, img] : maps) {
      cv::Mat1b id;
      cv::Mat1d truth;
      if (std::string(kind) == "wall") {
        const size_t w = std::find(sim_->wall_stems.begin(), sim_->wall_stems.end(), stem) - sim_->wall_stems.begin();
        truth = TrueDepthMap(est, ns, sim_->scenario.board, nullptr, &sim_->wall_planes[w], &id);
      } else {
        const size_t f = std::find(sim_->board_stems.begin(), sim_->board_stems.end(), stem) - sim_->board_stems.begin();
        const Eigen::Matrix4d T_ir_board = InverseTransform(*sim_->truth.T_left_ir) * sim_->board_poses[f];
        truth = TrueDepthMap(est, ns, sim_->scenario.board, &T_ir_board, nullptr, &id);
      }
      const cv::Mat1w raw(img);
      for (int v = 4; v < raw.rows - 4; v += 2)
        for (int u = 4; u < raw.cols - 4; u += 2) {
          if (raw(v, u) == 0 || id(v, u) != (std::string(kind) == "wall" ? 2 : 1)) continue;
          bool edge = false;  // away from the board's outline, where the estimated and true rays may see different surfaces
          for (int dv = -4; dv <= 4 && !edge; dv += 4)
            for (int du = -4; du <= 4 && !edge; du += 4) edge = id(v + dv, u + du) != id(v, u);
          if (edge) continue;
          const double z = raw(v, u) * dm.measurement.unit_mm;
          const std::vector<double>& W = dm.params;  // the contract's correction, written out
          const double e = z + (W[0] + W[1] * z + W[2] * z * z) * dm.D(u, v) - truth(v, u);
          const double sigma = ns.SigmaMm(truth(v, u));
          sq += e * e;
          expected += sigma * sigma + dm.measurement.unit_mm * dm.measurement.unit_mm / 12;
          ++n;
        }
    }
    ASSERT_GT(n, 10000) << kind;
    const double ratio = std::sqrt(sq / expected);
    EXPECT_LT(ratio, 1.10) << kind << ": residual RMS / simulated noise RMS";
    EXPECT_GT(ratio, 0.90) << kind;
  }
}

// Registration with the joint calibration (its own rectification) against the true depth that the
// true rectified left camera sees: the same bounds as with the true calibration (solver/apply_test.cc).
TEST_F(JointDefault, RegistrationWithTheJointCalibrationMeetsTheNoise) {
  const DepthRegistration reg(joint_->calib, ComputeRectification(joint_->calib));
  const DepthSimulation& ns = sim_->scenario.depth;
  int pixels = 0;
  double filled = 0, q2 = 0;
  for (const char* kind : {"depth", "wall"}) {
    for (const auto& [stem, raw] : sim_->images.at(kind)) {
      const RegisteredDepthAgreement a = CompareRegisteredDepth(reg.Register(raw), sim_->view_truth.at("rectified_left").at(stem), ns,
                                                                sim_->truth.depth->measurement.unit_mm, 3);
      if (a.pixels == 0) continue;
      pixels += a.pixels;
      filled += a.filled * a.pixels;
      q2 += a.normalised_std * a.normalised_std * a.filled * a.pixels;
      EXPECT_LT(a.stray, 0.001 * a.filled_total) << stem;
    }
  }
  ASSERT_GT(pixels, 100000);
  std::cout << "joint calibration: filled " << filled / pixels << ", error std / noise " << std::sqrt(q2 / filled) << "\n";
  EXPECT_GE(filled / pixels, 0.99);
  EXPECT_LT(std::sqrt(q2 / filled), 1.2);
}

TEST_F(JointDefault, UncertaintiesAreWrittenAndCoverTheErrors) {
  const RigCalibration& c = joint_->calib;
  for (const char* block : {"left", "right", "ir", "T_left_right", "T_left_ir", "depth", "depth_model"}) {
    ASSERT_TRUE(c.uncertainty.count(block)) << block;
    EXPECT_TRUE(c.uncertainty.at(block).determined) << block;
  }
  // Errors within 4 predicted sigma (the noise model's 0.1 px exceeds the detector's 0.06 px).
  for (const char* cam : {"left", "right", "ir"}) {
    const Uncertainty& u = c.uncertainty.at(cam);
    for (int i = 0; i < 4; ++i)
      EXPECT_LT(std::abs(c.cameras.at(cam).params[i] - sim_->truth.cameras.at(cam).params[i]), 4 * u.stddev[i]) << cam << " " << u.names[i];
  }
  EXPECT_LT(std::abs(c.depth->shift_u_px - sim_->truth.depth->shift_u_px), 4 * c.uncertainty.at("depth").stddev[0]);
  test::TempDir dir;
  WriteCalibration(dir / "c.yaml", c);
  const RigCalibration back = ReadCalibration(dir / "c.yaml");
  EXPECT_NEAR(back.uncertainty.at("left").stddev[0], c.uncertainty.at("left").stddev[0], 1e-12);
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
  for (int seed = 2; seed < 2 + seeds; ++seed) {
    const SimulatedDataset sim = Simulate(ReadScenario(ScenarioPath("pinhole-stereo")), seed);
    const CalibrationInput in = InputFromSimulation(sim);
    StagedOptions so;
    so.compare_models = false;
    const StagedResult staged = RunStaged(in, so);
    const JointResult joint = RunJoint(in, staged);
    accumulate(&joint_mean, Errors(sim.truth, joint.calib));
    accumulate(&staged_mean, Errors(sim.truth, staged.calib));
  }
  ExpectJointBeatsStaged(joint_mean, staged_mean);
}

// 5% of the corners moved by 5-20 px and 1% flying depth pixels: the robust losses keep the result
// within 1.5x of its clean error; without them it is not.
TEST(Joint, RobustLossesResistOutliers) {
  Scenario sc = ReadScenario(ScenarioPath("default"));
  sc.level = SimulationLevel::kObservations;
  sc.pixel_noise_px = 0.06;
  SimulatedDataset sim = Simulate(sc, 9);
  const CalibrationInput clean = InputFromSimulation(sim);
  CalibrationInput dirty = clean;
  std::mt19937_64 gen(42);
  std::uniform_real_distribution<double> uni(0, 1);
  for (auto& o : dirty.corners)
    for (auto& p : o.points)
      if (uni(gen) < 0.05) {
        const double a = 2 * M_PI * uni(gen), r = 5 + 15 * uni(gen);
        p += Eigen::Vector2d(r * std::cos(a), r * std::sin(a));
      }
  for (auto* maps : {&dirty.board_depth, &dirty.wall_depth})
    for (auto& [stem, m] : *maps) {
      m = m.clone();
      for (int v = 0; v < m.rows; ++v)
        for (int u = 0; u < m.cols; ++u)
          if (m(v, u) != 0 && uni(gen) < 0.01) m(v, u) = static_cast<uint16_t>(400 + 3600 * uni(gen));
    }
  // All runs start from the same staged result, on the clean corners (the start is not under test).
  StagedOptions so;
  so.compare_models = false;
  const StagedResult start = RunStaged(clean, so);
  JointOptions robust;
  robust.covariance = false;
  robust.depth_step_px = 4;
  JointOptions plain = robust;
  plain.corner_loss.type = plain.board_depth_loss.type = plain.wall_depth_loss.type = LossType::kNone;
  const GroupErrors e_clean = Errors(sim.truth, RunJoint(clean, start, robust).calib);
  const GroupErrors e_robust = Errors(sim.truth, RunJoint(dirty, start, robust).calib);
  const GroupErrors e_plain = Errors(sim.truth, RunJoint(dirty, start, plain).calib);
  // A composite per result: each group's error over its clean value's floor.
  auto score = [&](const GroupErrors& g) {
    double worst = 0;
    for (const auto& [name, e] : g.intrinsics_px) worst = std::max(worst, e / std::max(e_clean.intrinsics_px.at(name), 0.05));
    worst = std::max(worst, g.li_t_mm / std::max(e_clean.li_t_mm, 0.05));
    worst = std::max(worst, g.lr_t_mm / std::max(e_clean.lr_t_mm, 0.05));
    worst = std::max(worst, g.depth_mm / std::max(e_clean.depth_mm, 0.2));
    return worst;
  };
  EXPECT_LT(score(e_robust), 1.5) << "robust losses on data with outliers, relative to clean";
  EXPECT_GT(score(e_plain), 1.5) << "no loss on data with outliers, relative to clean";
}

}  // namespace
}  // namespace rigcal

namespace rigcal {
namespace {

// Walls facing the IR camera squarely and no board depth: nothing fixes the shift (a fronto-parallel
// plane has the same depth along every ray) nor the planar part of D. The result must say so
// instead of giving confident numbers.
TEST(Joint, UndeterminedParametersAreReportedAsSuch) {
  Scenario sc = ReadScenario(ScenarioPath("default"));
  sc.level = SimulationLevel::kObservations;
  sc.pixel_noise_px = 0.06;
  sc.board_frames.count = 12;
  sc.wall_frames.max_tilt_deg = 0.0;
  const SimulatedDataset sim = Simulate(sc, 4);
  CalibrationInput in = InputFromSimulation(sim);
  in.board_depth.clear();
  StagedOptions so;
  so.compare_models = false;
  const StagedResult staged = RunStaged(in, so);
  JointOptions o;
  o.depth_step_px = 4;
  const JointResult r = RunJoint(in, staged, o);
  ASSERT_TRUE(r.calib.uncertainty.count("depth"));
  EXPECT_FALSE(r.calib.uncertainty.at("depth").determined) << r.calib.uncertainty.at("depth").note;
  EXPECT_NE(DescribeCalibration(r.calib).find("warning: depth is not determined by the data"), std::string::npos);
}

}  // namespace
}  // namespace rigcal
