// The joint refinement's parts on their own: the blocks and the gauge in and out, the choice of depth
// samples, holds that really hold, the noise re-estimation, the per-pixel detail of D, and solves with
// the noise estimation or D's priors switched off.
#include <functional>

#include <gtest/gtest.h>

#include "io/calibration_input.h"
#include "io/simulate.h"
#include "residuals/rigid.h"
#include "solver/evaluate/compare.h"
#include "solver/calibrate.h"
#include "solver/joint/depth_samples.h"
#include "solver/joint/joint_blocks.h"
#include "solver/joint/joint_noise.h"
#include "solver/joint/joint_problem.h"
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
  const cv::Mat1f truth_d = sim.truth.depth->distortion_map.clone();
  const RigCalibration back = CalibrationFromBlocks(b, sim.truth, all);
  // The start is not touched: its D shares pixels with the copy the result is made from (an
  // assignment into them once overwrote the caller's start with the result).
  EXPECT_EQ(cv::norm(sim.truth.depth->distortion_map, truth_d, cv::NORM_INF), 0.0);
  EXPECT_NE(back.depth->distortion_map.data, sim.truth.depth->distortion_map.data);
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

// Evaluable says whether a solve could start here (RunJoint asks it after putting held parameters
// back at their start, docs/joint.md): yes at the truth; no with the depth shift 2000 px out (the
// depth blocks refuse the evaluation there); yes again once the shift is back.
TEST(JointProblem, EvaluableSaysWhereTheProblemHasNoValue) {
  test::ProblemAtTruth t(SmallDefault(6, 2, 0.3, 4), 8);
  EXPECT_TRUE(t.p->Evaluable());
  const double u = t.b.shift[0];
  t.b.shift[0] = 2000.0;
  EXPECT_FALSE(t.p->Evaluable());
  t.b.shift[0] = u;
  EXPECT_TRUE(t.p->Evaluable());
}

// Where some blocks have no value (one board moved behind the cameras, as the frame judging's
// corners-only poses can put a board), Residuals gives NaN for those blocks' rows and every other
// row as before, bit for bit; before, Ceres' refused evaluation left zeros in rows it had not reached
// and two frames of Joint.RobustLossesResistOutliers were judged from them.
TEST(JointProblem, ResidualsWithoutAValueAreNaNAndTheRestUnchanged) {
  test::ProblemAtTruth t(SmallDefault(6, 2, 0.3, 4), 8);
  const std::vector<double> before = t.p->Residuals();
  std::string stem;  // the first board frame with depth rows
  for (const ResidualInfo& info : t.p->infos())
    if (info.kind == ResidualKind::kBoardDepth && stem.empty()) stem = t.b.stems.at(info.frame);
  ASSERT_FALSE(stem.empty());
  double* tz = t.b.left_board.at(stem).t() + 2;
  *tz = -*tz;  // behind the left camera (and the ir camera beside it)
  const std::vector<double> after = t.p->Residuals();
  *tz = -*tz;
  ASSERT_EQ(after.size(), before.size());
  int moved_depth = 0, nan_depth = 0, moved_corners = 0, nan_corners = 0, other = 0;
  size_t k = 0;
  for (const ResidualInfo& info : t.p->infos()) {
    const int dim = IsDepthKind(info.kind) ? 1 : 2;
    const bool moved = info.kind != ResidualKind::kWallDepth && t.b.stems.at(info.frame) == stem;
    for (int j = 0; j < dim; ++j, ++k) {
      if (!moved) {
        ++other;
        EXPECT_EQ(after[k], before[k]) << "row " << k << " of " << ResidualKindName(info.kind);
      } else if (info.kind == ResidualKind::kBoardDepth) {
        ++moved_depth, nan_depth += std::isnan(after[k]);
      } else {
        ++moved_corners, nan_corners += std::isnan(after[k]);
      }
    }
  }
  EXPECT_GT(moved_depth, 50);
  EXPECT_EQ(nan_depth, moved_depth) << "a board behind the camera has no depth prediction";
  EXPECT_EQ(nan_corners, moved_corners) << "nor a projection";
  EXPECT_GT(other, 1000);
  const std::vector<double> restored = t.p->Residuals();
  for (size_t i = 0; i < before.size(); ++i) ASSERT_EQ(restored[i], before[i]) << i;
}

// The estimated noise of each residual type against the simulated one: corners 0.3 px per
// coordinate, depth the scenario's sigma(Z) against the noise model's (0.3 + 1.0 (Z/1 m)^2 mm).
TEST(JointNoise, EstimatesTheSimulatedNoise) {
  test::ProblemAtTruth t(SmallDefault(10, 3, 0.3, 5), 8);
  JointProblem& p = *t.p;
  const JointOptions& o = t.o;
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

namespace rigcal {
namespace {

// f(Z) D at raw depth 2 m on every 4th pixel of every 4th row (the wall samples at depth_step_px 4),
// estimated against true: RMS in mm.
double SampledCorrectionRms(const DepthCalibration& truth, const DepthCalibration& est) {
  const DepthCorrector t = truth.Corrector(), e = est.Corrector();
  double sq = 0;
  int n = 0;
  for (int v = 0; v < truth.distortion_map.rows; v += 4)
    for (int u = 0; u < truth.distortion_map.cols; u += 4) {
      double zt, ze;
      if (!t.Corrected(truth.D(u, v), 2000.0, &zt) || !e.Corrected(est.D(u, v), 2000.0, &ze)) continue;
      sq += (ze - zt) * (ze - zt);
      ++n;
    }
  return std::sqrt(sq / std::max(1, n));
}

// A pattern finer than the 16 px grid (waves of 9 px) on nearly noise-free data (0.01 px; 0.01 mm at
// 1 m and 0.1 mm steps), started at the truth with D without the waves: the per-pixel detail
// (d_cell_px 1, solver/joint/joint_detail.h) carries what the grid cannot, and the geometry stays at the
// truth. Measured (seed 3, 20 boards, 3 walls): f(Z) D error at the samples at 2 m, grid 1.08 mm,
// detail 0.076 mm; ir intrinsics within 0.05 px, shift 0.011 px, T_left_ir 0.054 mm. The first
// versions were far off here: a detail solved for with a prior of a pixel's data (ir fx 1.5 px), the
// same with 1% of it (0.6 mm of f(Z) D), fixed priors between solves (ir fx 1.3 px).
TEST(JointDetail, PerPixelDetailCarriesAFinePatternAndKeepsTheGeometry) {
  Scenario sc = ReadScenario(ScenarioPath("default"));
  sc.level = SimulationLevel::kObservations;
  sc.board_frames.count = 20;
  sc.wall_frames.count = 3;
  sc.pixel_noise_px = 0.01;
  sc.depth.noise_mm_at_1m = 0.01;
  sc.depth.pattern.wave_period_px = 9;
  sc.rig.depth->measurement.unit_mm = 0.1;  // rounding to 0.1 mm: the 1 mm steps' noise, 10 times smaller
  sc.rig.depth->distortion_map = MakeDepthPattern(sc.depth.pattern, 640, 480);
  const SimulatedDataset sim = Simulate(sc, 3);
  const CalibrationInput in = InputFromSimulation(sim);
  JointOptions o;
  // The start: the truth, but D without the waves (what a smooth start, e.g. the staged one, knows).
  StagedResult start = TruthAsStart(sim);
  DepthPattern smooth = sc.depth.pattern;
  smooth.waves = 0;
  start.calib.depth->distortion_map = MakeDepthPattern(smooth, 640, 480);
  o.depth_step_px = 4;
  o.covariance = false;
  o.d_cell_px = 16;
  const JointResult grid = RunJoint(in, start, o);
  o.d_cell_px = 1;
  const JointResult detail = RunJoint(in, start, o);
  for (const JointResult* r : {&grid, &detail}) {
    std::cout << (r == &grid ? "grid" : "detail") << ": ir";
    for (int i = 0; i < 4; ++i) std::cout << " " << r->calib.cameras.at("ir").params[i] - sim.truth.cameras.at("ir").params[i];
    std::cout << " px, shift " << r->calib.depth->shift_u_px - sim.truth.depth->shift_u_px << " "
              << r->calib.depth->shift_v_px - sim.truth.depth->shift_v_px << " px, T_left_ir "
              << (r->calib.T_left_ir->topRightCorner<3, 1>() - sim.truth.T_left_ir->topRightCorner<3, 1>()).norm() << " mm\n";
  }
  const double grid_rms = SampledCorrectionRms(*sim.truth.depth, *grid.calib.depth);
  const double detail_rms = SampledCorrectionRms(*sim.truth.depth, *detail.calib.depth);
  std::cout << "f(Z) D error at the samples, 2 m: grid " << grid_rms << " mm, detail " << detail_rms << " mm\n";
  EXPECT_GT(grid_rms, 0.8) << "the waves must be beyond the grid, or the test shows nothing";
  EXPECT_LT(detail_rms, 0.2 * grid_rms);
  EXPECT_LT(detail_rms, 0.2);
  const Camera& ir = detail.calib.cameras.at("ir");
  for (int i = 0; i < 4; ++i) EXPECT_LT(std::abs(ir.params[i] - sim.truth.cameras.at("ir").params[i]), 0.15) << i;
  EXPECT_LT(std::abs(detail.calib.depth->shift_u_px - sim.truth.depth->shift_u_px), 0.05);
  EXPECT_LT(std::abs(detail.calib.depth->shift_v_px - sim.truth.depth->shift_v_px), 0.05);
  EXPECT_LT((detail.calib.T_left_ir->topRightCorner<3, 1>() - sim.truth.T_left_ir->topRightCorner<3, 1>()).norm(), 0.15);
  EXPECT_TRUE(detail.d_detail_kept);
  EXPECT_EQ(detail.d_parameters, grid.d_parameters + 19200) << "a detail per sampled pixel (640 x 480 / 16)";
}

// The joint from the truth with `o`, and again with `change` applied to `o` (same data, same start).
std::pair<JointResult, JointResult> RunTwice(const SimulatedDataset& sim, JointOptions o,
                                             const std::function<void(JointOptions*)>& change) {
  const CalibrationInput in = InputFromSimulation(sim);
  JointResult first = RunJoint(in, TruthAsStart(sim), o);
  change(&o);
  return {std::move(first), RunJoint(in, TruthAsStart(sim), o)};
}

// A smooth pattern under realistic noise (0.3 px, 0.8 mm at 1 m, 3 walls): the pixels' estimates are
// mostly noise (shrinkage 0.84-0.999 measured), so the detail is not estimated, the log says so, and
// the answer is the grid's. (On 12 boards and 3 walls with 9 px waves, shrinkage 0.84, the detail kept
// at a sixth of its size moved ir fx by 13 px.)
TEST(JointDetail, APatternBelowItsNoiseIsNotEstimated) {
  const SimulatedDataset sim = SmallDefault(10, 3, 0.3, 5);
  JointOptions o;
  o.depth_step_px = 4;
  o.covariance = false;
  const auto [grid, detail] = RunTwice(sim, o, [](JointOptions* x) { x->d_cell_px = 1; });
  int said = 0;
  for (const auto& l : detail.log) said += l.find("below its own noise, not estimated") != std::string::npos;
  EXPECT_GE(said, 1);
  EXPECT_FALSE(detail.d_detail_kept);
  EXPECT_EQ(detail.d_parameters, grid.d_parameters) << "the report counts no detail it left out";
  // Equal to 1e-9 of each value (measured 1e-13: the detail's evaluations refresh the ray cache).
  for (const auto& [name, cam] : grid.calib.cameras)
    for (size_t i = 0; i < cam.params.size(); ++i)
      EXPECT_NEAR(detail.calib.cameras.at(name).params[i], cam.params[i], 1e-9 * std::max(1.0, std::abs(cam.params[i]))) << name;
  EXPECT_NEAR(detail.calib.depth->shift_u_px, grid.calib.depth->shift_u_px, 1e-9);
  EXPECT_LT(cv::norm(detail.calib.depth->distortion_map, grid.calib.depth->distortion_map, cv::NORM_INF), 1e-6);
}

}  // namespace
}  // namespace rigcal

namespace rigcal {
namespace {

// Without noise estimation the given sigmas are the noise: doubling every given sigma (corners and
// depth) leaves the answer and doubles every reported sigma; with it, the data's own noise decides
// whatever was given. (Doubling the corners' alone raised left fx's sigma only 1.3x: the board depth
// informs it too.)
TEST(JointSolve, WithoutNoiseEstimationTheGivenSigmasSetTheUncertainty) {
  const SimulatedDataset sim = SmallDefault(10, 3, 0.3, 5);
  const CalibrationInput in = InputFromSimulation(sim);
  auto run = [&](double scale, bool estimate) {
    JointOptions o;
    o.depth_step_px = 8;
    o.corner_sigma_px *= scale;
    o.depth_sigma_mm *= scale;
    o.depth_sigma_mm_at_1m *= scale;
    o.estimate_noise = estimate;
    return RunJoint(in, TruthAsStart(sim), o);
  };
  const JointResult a = run(1, false), b = run(2, false), c = run(1, true), d = run(2, true);
  EXPECT_TRUE(a.noise.empty());
  EXPECT_TRUE(b.noise.empty());
  EXPECT_EQ(c.noise.size(), 5u);
  for (const char* cam : {"left", "ir"}) {
    const double sa = a.calib.uncertainty.at(cam).stddev[0], sb = b.calib.uncertainty.at(cam).stddev[0],
                 sc = c.calib.uncertainty.at(cam).stddev[0], sd = d.calib.uncertainty.at(cam).stddev[0];
    std::cout << cam << " fx sigma: given x1 " << sa << ", x2 " << sb << "; estimated from x1 " << sc << ", from x2 " << sd << "\n";
    EXPECT_NEAR(sb / sa, 2.0, 0.04) << cam;
    // Estimated, the given sigmas matter only through the path to the minimum (the depth stage and the
    // first solve run at the given weights and stop at a relative cost change of 1e-6): measured 1.7%
    // (left) and 4.9% (ir) since the staged release, 2% before.
    EXPECT_NEAR(sd / sc, 1.0, 0.06) << cam;
    // Nearly the same answer (measured 0.024 / 0.041 px: the robust losses' scales are in px and mm).
    EXPECT_NEAR(b.calib.cameras.at(cam).fx(), a.calib.cameras.at(cam).fx(), 0.1) << cam;
  }
  // The given corner sigma (0.1 px) is a third of the data's 0.3 px: estimated, the sigmas grow.
  EXPECT_GT(c.calib.uncertainty.at("left").stddev[0], 1.5 * a.calib.uncertainty.at("left").stddev[0]);
}

// D's priors (d_regularisation) switched off in a solve: the solve still converges to about the same
// answer (the data decide D where they are), and D is not the same (the priors act where data are
// few). Measured (seed 5, 10 boards, 3 walls, every 8th pixel: thin data, f(Z) D off by 7.0 mm at 2 m
// with the priors and 6.9 mm without, both from the truth; the same before this session's changes).
TEST(JointSolve, DPriorsOff) {
  const SimulatedDataset sim = SmallDefault(10, 3, 0.3, 5);
  JointOptions o;
  o.depth_step_px = 8;
  o.covariance = false;
  const auto [with, without] = RunTwice(sim, o, [](JointOptions* x) { x->d_regularisation = 0; });
  ASSERT_TRUE(with.converged && without.converged);
  const double e_with = DepthCorrectionRms(*sim.truth.depth, *with.calib.depth, 2000.0);
  const double e_without = DepthCorrectionRms(*sim.truth.depth, *without.calib.depth, 2000.0);
  std::cout << "f(Z) D error at 2 m: with priors " << e_with << " mm, without " << e_without << " mm\n";
  EXPECT_GT(cv::norm(with.calib.depth->distortion_map, without.calib.depth->distortion_map, cv::NORM_INF), 1e-3);
  EXPECT_LT(e_without, 1.5 * e_with);
  EXPECT_LT(e_with, 1.5 * e_without);
  EXPECT_LT(e_with, 10.0);
}

}  // namespace
}  // namespace rigcal
