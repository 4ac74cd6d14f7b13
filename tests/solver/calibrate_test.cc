// The joint refinement on the default rig: residuals at the truth are the simulated noise, it stays
// near the truth, beats the staged result with absolute bounds, its uncertainties cover the errors
// without being inflated, robust losses resist outliers, what the data cannot determine is held and
// named, and an IR camera of any model works.
#include "solver/calibrate.h"

#include <iostream>
#include <random>

#include <gtest/gtest.h>

#include "io/calibration_file.h"
#include "io/simulate.h"
#include "residuals/rigid.h"
#include "solver/apply/apply.h"
#include "solver/evaluate/compare.h"
#include "solver/joint/depth_samples.h"
#include "solver/joint/joint_blocks.h"
#include "solver/joint/joint_problem.h"
#include "solver/joint/joint_residuals.h"
#include "tests/solver/group_errors.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

using test::Errors;
using test::GroupErrors;
using test::ScenarioPath;
using test::TruthAsStart;

// At the true parameters every residual is the simulated noise: corners at 0.3 px per coordinate,
// depth at the scenario's sigma(Z) with the unit's rounding (both ratios two-sided within 5%), and
// no frame's mean depth residual off zero. A model that disagreed with the simulator anywhere (the
// ray, the shift's direction, the plane, the depth model) would show here first.
TEST(Joint, ResidualsAtTheTruthAreNoise) {
  Scenario sc = ReadScenario(ScenarioPath("default"));
  sc.level = SimulationLevel::kObservations;
  sc.board_frames.count = 10;
  sc.wall_frames.count = 3;
  test::ProblemAtTruth t(Simulate(sc, 3), 2);
  JointProblem& p = *t.p;
  const ResidualValues v = EvaluateResiduals(&p);
  double corner_sq = 0, depth_q = 0;
  int corners = 0, depths = 0;
  std::map<std::string, std::pair<double, int>> frame_mean;
  for (size_t i = 0; i < p.infos().size(); ++i) {
    const ResidualInfo& info = p.infos()[i];
    if (!IsDepthKind(info.kind)) {
      for (int j = 0; j < 2; ++j) corner_sq += v.physical[v.first[i] + j] * v.physical[v.first[i] + j], ++corners;
      continue;
    }
    const double r = v.physical[v.first[i]];
    const double s = sc.depth.SigmaMm(info.z_mm);
    depth_q += r * r / (s * s + 1.0 / 12), ++depths;
    auto& f = frame_mean[(info.kind == ResidualKind::kWallDepth ? "wall " : "board ") + std::to_string(info.frame)];
    f.first += r, f.second += 1;
  }
  ASSERT_GT(depths, 100000);
  const double corner_rms = std::sqrt(corner_sq / corners);
  EXPECT_GT(corner_rms, 0.95 * sc.pixel_noise_px);
  EXPECT_LT(corner_rms, 1.05 * sc.pixel_noise_px);
  const double depth_ratio = std::sqrt(depth_q / depths);
  EXPECT_GT(depth_ratio, 0.95) << "depth residual RMS / simulated noise";
  EXPECT_LT(depth_ratio, 1.05) << "depth residual RMS / simulated noise";
  for (const auto& [frame, acc] : frame_mean) EXPECT_LT(std::abs(acc.first / acc.second), 0.3) << frame << " mean residual [mm]";
}

// From the truth with detector-level noise the joint stays near the truth: every focal length and
// principal point within 3 of its sigmas (measured: at most 2.1), and every group within about twice
// its measured error (seed 3: ir fx 0.19 px, T_left_ir 0.11 mm / 0.046 deg, f(Z) D 1.4 mm at 3 m).
// Correcting the measured depth instead of predicting it (the biased residual) moved the focal
// lengths by 7-20 px here; the first version's D prior per node moved them 0.3-1 px.
TEST(Joint, FromTheTruthStaysNearTheTruth) {
  Scenario sc = ReadScenario(ScenarioPath("default"));
  sc.level = SimulationLevel::kObservations;
  sc.pixel_noise_px = 0.06;  // the detector's accuracy on rendered images
  const SimulatedDataset sim = Simulate(sc, 3);
  const CalibrationInput in = InputFromSimulation(sim);
  JointOptions o;
  o.depth_step_px = 4;
  o.max_iterations = 30;
  const JointResult r = RunJoint(in, TruthAsStart(sim), o);
  for (const char* name : {"left", "right", "ir"}) {
    const Uncertainty& u = r.calib.uncertainty.at(name);
    for (int i = 0; i < 4; ++i)
      EXPECT_LT(std::abs(r.calib.cameras.at(name).params[i] - sim.truth.cameras.at(name).params[i]), 3 * u.stddev[i]) << name << " " << u.names[i];
    EXPECT_LT(CompareCamera(sim.truth.cameras.at(name), r.calib.cameras.at(name)).aligned_rms_px, 0.3) << name;
  }
  const TransformError li = CompareTransform(*sim.truth.T_left_ir, *r.calib.T_left_ir);
  const TransformError lr = CompareTransform(*sim.truth.T_left_right, *r.calib.T_left_right);
  EXPECT_LT(li.translation_mm, 0.25);
  EXPECT_LT(li.rotation_deg, 0.1);
  EXPECT_LT(lr.translation_mm, 0.08);
  EXPECT_LT(lr.rotation_deg, 0.015);
  EXPECT_LT(std::abs(r.calib.depth->shift_u_px - 3.0), 3 * r.calib.uncertainty.at("depth").stddev[0]);
  EXPECT_LT(std::abs(r.calib.depth->shift_v_px), 3 * r.calib.uncertainty.at("depth").stddev[1]);
  EXPECT_LT(DepthCorrectionRms(*sim.truth.depth, *r.calib.depth, 3000.0), 2.8);
  EXPECT_TRUE(r.held.empty()) << r.held.front();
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

// Better than staged in every group, and within absolute bounds of about twice the measured errors
// (seed 1: T_left_right 0.009 mm / 0.001 deg, T_left_ir 0.013 mm / 0.009 deg, shift 0.005 px,
// f(Z) D 0.10 / 0.26 / 0.46 mm at 1 / 2 / 3 m, intrinsics RMS 0.03-0.06 px).
TEST_F(JointDefault, BeatsStagedInEveryGroupAndMeetsAbsoluteBounds) {
  const GroupErrors j = Errors(sim_->truth, joint_->calib);
  test::ExpectBetterInEveryGroup(j, Errors(sim_->truth, staged_->calib), sim_->truth);
  for (const auto& [name, e] : j.intrinsics_px) EXPECT_LT(e, 0.15) << name;
  for (const auto& [name, e] : j.distortion_px) EXPECT_LT(e, 0.2) << name;
  EXPECT_LT(j.lr_t_mm, 0.03);
  EXPECT_LT(j.lr_rot_deg, 0.005);
  EXPECT_LT(j.li_t_mm, 0.05);
  EXPECT_LT(j.li_rot_deg, 0.03);
  EXPECT_LT(j.shift_px, 0.03);
  EXPECT_LT(DepthCorrectionRms(*sim_->truth.depth, *joint_->calib.depth, 3000.0), 1.0);
  EXPECT_TRUE(joint_->converged) << joint_->brief_report;
  EXPECT_NE(joint_->linear_solver.find("SCHUR"), std::string::npos) << joint_->linear_solver;
  EXPECT_TRUE(joint_->held.empty()) << joint_->held.front();
  EXPECT_TRUE(joint_->null_directions.empty());
  EXPECT_TRUE(joint_->model_check.flags.empty()) << joint_->model_check.flags.front().Describe("");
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
  EXPECT_GT(std::sqrt(q2 / filled), 0.6);  // the noise itself is there: a registration that smoothed it away would be wrong
}

// The uncertainties cover the errors and are not inflated: each error within 3 sigma, and the mean
// squared normalised error of the 12 focal lengths and principal points within [0.25, 2.5] (its 99%
// range for 12 independent values is about [0.3, 2.2]; measured 0.87). The covariance matrix in the
// file agrees with the blocks and is symmetric positive semi-definite.
TEST_F(JointDefault, UncertaintiesCoverTheErrorsWithoutInflation) {
  const RigCalibration& c = joint_->calib;
  for (const char* block : {"left", "right", "ir", "T_left_right", "T_left_ir", "depth", "depth_model"}) {
    ASSERT_TRUE(c.uncertainty.count(block)) << block;
    EXPECT_TRUE(c.uncertainty.at(block).determined) << block;
  }
  double chi2 = 0;
  int n = 0;
  for (const char* cam : {"left", "right", "ir"}) {
    const Uncertainty& u = c.uncertainty.at(cam);
    for (int i = 0; i < 4; ++i) {
      const double e = c.cameras.at(cam).params[i] - sim_->truth.cameras.at(cam).params[i];
      EXPECT_LT(std::abs(e), 3 * u.stddev[i]) << cam << " " << u.names[i];
      EXPECT_GT(u.stddev[i], 0.0);
      chi2 += (e / u.stddev[i]) * (e / u.stddev[i]), ++n;
    }
  }
  EXPECT_GT(chi2 / n, 0.25) << "sigmas inflated";
  EXPECT_LT(chi2 / n, 2.5) << "sigmas too small";
  for (int k = 0; k < 2; ++k) {
    const double e = (k == 0 ? c.depth->shift_u_px - sim_->truth.depth->shift_u_px : c.depth->shift_v_px - sim_->truth.depth->shift_v_px);
    EXPECT_LT(std::abs(e), 3 * c.uncertainty.at("depth").stddev[k]) << (k == 0 ? "shift_u" : "shift_v");
  }
  ASSERT_TRUE(c.covariance);
  const CovarianceMatrix& m = *c.covariance;
  const int i = static_cast<int>(std::find(m.names.begin(), m.names.end(), "ir.cx") - m.names.begin());
  ASSERT_LT(i, static_cast<int>(m.names.size()));
  EXPECT_NEAR(std::sqrt(m.matrix(i, i)), c.uncertainty.at("ir").stddev[2], 1e-12);
  // The depth model's solve parameters too, so that the checks can move it with what it trades with.
  const int w0 = static_cast<int>(std::find(m.names.begin(), m.names.end(), "depth_model.w0") - m.names.begin());
  ASSERT_LT(w0, static_cast<int>(m.names.size()));
  EXPECT_NEAR(std::sqrt(m.matrix(w0, w0)), c.uncertainty.at("depth_model").stddev[0], 1e-12);
  EXPECT_LT((m.matrix - m.matrix.transpose()).cwiseAbs().maxCoeff(), 1e-12 * m.matrix.cwiseAbs().maxCoeff());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(m.matrix).eigenvalues().minCoeff(), -1e-12 * m.matrix.cwiseAbs().maxCoeff());
  test::TempDir dir;
  WriteCalibration(dir / "c.yaml", c);
  const RigCalibration back = ReadCalibration(dir / "c.yaml");
  EXPECT_NEAR(back.uncertainty.at("left").stddev[0], c.uncertainty.at("left").stddev[0], 1e-12);
  ASSERT_TRUE(back.covariance);
  EXPECT_EQ(back.covariance->names, m.names);
}

// Projection uncertainty: at the image centre the left camera's sigma is its principal point's (the
// ray is on the axis: fx, fy and distortion do not move it), between the larger of sigma(cx),
// sigma(cy) and their root sum of squares; it grows towards the corners; the registered depth's
// sigma is finite and small against the pixel.
TEST_F(JointDefault, ProjectionUncertaintyFollowsTheCovariance) {
  const Uncertainty& u = joint_->calib.uncertainty.at("left");
  const CameraProjectionUncertainty* left = nullptr;
  for (const auto& p : joint_->projection)
    if (p.camera == "left") left = &p;
  ASSERT_TRUE(left && left->ok);
  for (double s : left->at.at("centre")) {
    EXPECT_GT(s, 0.98 * std::max(u.stddev[2], u.stddev[3]));
    EXPECT_LT(s, 1.02 * std::hypot(u.stddev[2], u.stddev[3]));
  }
  EXPECT_GT(left->at.at("top-left")[0], left->at.at("centre")[0]);
  ASSERT_EQ(left->maps.size(), 3u);
  // Sampled every 16 px (1280 / 80) over the whole image, the last sample at or before the last pixel.
  EXPECT_EQ(left->map_step_px, 16);
  EXPECT_EQ(left->maps[0].size(), cv::Size(80, 50));
  // The map's centre sample agrees with the probe at the centre (both are the same function).
  EXPECT_NEAR(left->maps[0](25, 40), left->at.at("centre")[0], 0.05 * left->at.at("centre")[0]);
  const RegisteredDepthUncertainty& r = joint_->registered_depth;
  ASSERT_TRUE(r.ok) << r.problem;
  for (const auto& [label, v] : r.at)
    for (double s : v) {
      EXPECT_GT(s, 0.0) << label;
      EXPECT_LT(s, 0.2) << label;
    }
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

// Walls facing the IR camera squarely and no board depth: nothing fixes the shift (a fronto-parallel
// plane has the same depth along every ray) nor D's mean and tilt (a wall's plane absorbs them). The
// result holds them, says so, and still gives sigmas for everything else.
TEST(Joint, WhatTheDataCannotDetermineIsHeldAndNamed) {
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
  std::string held;
  for (const auto& h : r.held) held += h + "\n";
  for (const char* what : {"shift_u", "shift_v", "D mean", "D slope in u", "D slope in v"})
    EXPECT_NE(held.find(what), std::string::npos) << what << " should be held:\n" << held;
  EXPECT_EQ(held.find("D saddle"), std::string::npos) << "a plane cannot absorb D's saddle:\n" << held;
  ASSERT_TRUE(r.calib.uncertainty.count("depth"));
  EXPECT_FALSE(r.calib.uncertainty.at("depth").determined) << r.calib.uncertainty.at("depth").note;
  EXPECT_TRUE(std::isnan(r.calib.uncertainty.at("depth").stddev[0]));
  EXPECT_NE(DescribeCalibration(r.calib).find("warning: depth is not determined by the data"), std::string::npos);
  for (const char* cam : {"left", "right", "ir"}) {
    const Uncertainty& u = r.calib.uncertainty.at(cam);
    EXPECT_TRUE(u.determined) << cam;
    EXPECT_GT(u.stddev[0], 0.0) << cam;
  }
  EXPECT_NE(JointReport(r, staged, in).find("held: shift_v"), std::string::npos);
}

// An IR camera of the fisheye model: the staged start takes the board poses' mean, and the joint
// calibrates it like a pinhole one (IR corners and depth through the fisheye model's rays).
TEST(Joint, FisheyeIrCamera) {
  Scenario sc = ReadScenario(ScenarioPath("default"));
  sc.level = SimulationLevel::kObservations;
  sc.pixel_noise_px = 0.1;
  sc.board_frames.count = 20;
  sc.wall_frames.count = 5;
  sc.rig.cameras["ir"] = Camera::Make(CameraModelType::kFisheye, 640, 480, 350.0, 350.5, 318.4, 241.7, {0.02, -0.006, 0.001, -0.0001});
  const SimulatedDataset sim = Simulate(sc, 6);
  const CalibrationInput in = InputFromSimulation(sim);
  ASSERT_EQ(in.spec.cameras.at("ir").model, CameraModelType::kFisheye);
  StagedOptions so;
  so.compare_models = false;
  const StagedResult staged = RunStaged(in, so);
  ASSERT_EQ(staged.calib.cameras.at("ir").model, CameraModelType::kFisheye);
  JointOptions o;
  o.depth_step_px = 4;
  const JointResult r = RunJoint(in, staged, o);
  const CameraError e = CompareCamera(sim.truth.cameras.at("ir"), r.calib.cameras.at("ir"));
  const Uncertainty& u = r.calib.uncertainty.at("ir");
  EXPECT_LT(e.fx_px, 3 * u.stddev[0]);
  EXPECT_LT(e.cx_px, 3 * u.stddev[2]);
  EXPECT_LT(e.aligned_rms_px, 0.1);
  const TransformError li = CompareTransform(*sim.truth.T_left_ir, *r.calib.T_left_ir);
  EXPECT_LT(li.translation_mm, 0.3);
  EXPECT_LT(li.rotation_deg, 0.05);
  EXPECT_LT(std::abs(r.calib.depth->shift_u_px - 3.0), 0.1);
  EXPECT_LT(DepthCorrectionRms(*sim.truth.depth, *r.calib.depth, 2000.0), 2.0);  // measured 1.1
  EXPECT_LT(Errors(sim.truth, r.calib).li_t_mm, Errors(sim.truth, staged.calib).li_t_mm);
}

}  // namespace
}  // namespace rigcal
