// The staged OpenCV procedure against ground truth on simulated data, against a direct
// cv::stereoCalibrate on OpenCV's own sample pairs, and on every failure mode it must survive.
#include "solver/staged/staged.h"

#include <algorithm>
#include <filesystem>
#include <iostream>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "io/calibration_file.h"
#include "io/error.h"
#include "io/scenario.h"
#include "io/simulate.h"
#include "residuals/rigid.h"
#include "solver/evaluate/compare.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

using test::ScenarioPath;

// The default scenario at image level: rendered, detected, calibrated once for all tests below.
class StagedDefault : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    sim_ = new SimulatedDataset(Simulate(ReadScenario(ScenarioPath("default")), 1));
    input_ = new CalibrationInput(InputFromSimulation(*sim_));
    result_ = new StagedResult(RunStaged(*input_));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete input_;
    delete sim_;
  }
  static SimulatedDataset* sim_;
  static CalibrationInput* input_;
  static StagedResult* result_;
};
SimulatedDataset* StagedDefault::sim_ = nullptr;
CalibrationInput* StagedDefault::input_ = nullptr;
StagedResult* StagedDefault::result_ = nullptr;

// Tolerances: a few times the spread seen over seeds 1-3 (docs/staged.md), in the units of each group.
TEST_F(StagedDefault, IntrinsicsWithinTolerance) {
  for (const char* name : {"left", "right", "ir"}) {
    const CameraError e = CompareCamera(sim_->truth.cameras.at(name), result_->calib.cameras.at(name));
    EXPECT_LT(e.fx_px, 1.5) << name;
    EXPECT_LT(e.fy_px, 1.5) << name;
    EXPECT_LT(e.cx_px, 1.5) << name;
    EXPECT_LT(e.cy_px, 1.5) << name;
    EXPECT_LT(e.projection_rms_px, 1.0) << name << ": projection difference over the image";
    EXPECT_LT(e.aligned_rms_px, 0.6) << name << ": the same after the best aligning rotation";
  }
}

TEST_F(StagedDefault, ExtrinsicsWithinTolerance) {
  const TransformError lr = CompareTransform(*sim_->truth.T_left_right, *result_->calib.T_left_right);
  EXPECT_LT(lr.rotation_deg, 0.1);
  EXPECT_LT(lr.translation_mm, 3.0);
  const TransformError li = CompareTransform(*sim_->truth.T_left_ir, *result_->calib.T_left_ir);
  EXPECT_LT(li.rotation_deg, 0.2);
  EXPECT_LT(li.translation_mm, 3.0);
}

TEST_F(StagedDefault, Table1FiguresAreSmallForTheFisheyeModel) {
  ASSERT_GE(result_->table1.size(), 2u);
  const Table1Row& fe = result_->table1[0];
  ASSERT_TRUE(fe.ok);
  EXPECT_EQ(fe.model, "fisheye");
  EXPECT_LT(fe.delta_lr, 0.2);
  EXPECT_LT(fe.delta_li, 0.2);
  EXPECT_LT(fe.delta_lri, 0.3);
  EXPECT_LT(fe.delta_y, 0.2);
  EXPECT_GE(fe.stereo_views, 25);
  // The paper's finding: the pinhole model fits a wide-angle stereo pair worse.
  const Table1Row& ph = result_->table1[1];
  EXPECT_EQ(ph.model, "pinhole");
  if (ph.ok) {
    EXPECT_GT(ph.delta_lr, fe.delta_lr);
    EXPECT_GT(ph.delta_y, fe.delta_y);
  }
}

TEST_F(StagedDefault, DepthShiftAndCorrection) {
  ASSERT_TRUE(result_->depth && result_->calib.depth);
  const StagedDepth& d = *result_->depth;
  ASSERT_TRUE(d.shift_estimated);
  EXPECT_NEAR(result_->calib.depth->shift_u_px, sim_->truth.depth->shift_u_px, 0.5);
  EXPECT_NEAR(d.board_margin_mm, sim_->scenario.board.margin_mm, 5.0);
  ASSERT_TRUE(d.distortion_estimated);
  ASSERT_EQ(d.walls.size(), sim_->wall_stems.size());
  const DepthSimulation& ns = sim_->scenario.depth;
  for (const auto& w : d.walls) {
    const double noise = std::hypot(ns.SigmaMm(w.distance_mm), 1 / std::sqrt(12.0));
    EXPECT_LT(w.std_held_out_mm, w.std_before_mm) << w.stem << ": the correction helps on walls it did not see";
    EXPECT_LT(w.std_held_out_mm, 1.35 * noise) << w.stem << " at " << w.distance_mm << " mm";
  }
  // The estimated correction f(Z) D is closer to the truth than no correction, at 1 and 2.5 m. Only
  // a little (0.86x measured): wall planes absorb D's mean and tilt, which the staged method cannot
  // recover; the joint refinement's board frames can.
  DepthCalibration none = *result_->calib.depth;
  none.params = {0, 0, 0};
  for (double z : {1000.0, 2500.0})
    EXPECT_LT(DepthCorrectionRms(*sim_->truth.depth, *result_->calib.depth, z),
              0.95 * DepthCorrectionRms(*sim_->truth.depth, none, z)) << z;
  EXPECT_LT(d.board_rms_corrected_mm, d.board_rms_raw_mm);
}

TEST_F(StagedDefault, WritesAValidCalibrationAndReport) {
  test::TempDir dir;
  WriteCalibration(dir / "c.yaml", result_->calib);
  const RigCalibration back = ReadCalibration(dir / "c.yaml");
  EXPECT_EQ(back.cameras.size(), 3u);
  ASSERT_TRUE(back.depth);
  EXPECT_EQ(back.depth->distortion_map.size(), cv::Size(640, 480));
  const std::string report = StagedReport(*result_, *input_);
  for (const char* s : {"Delta_LR", "Delta_||y", "shift_u", "held out", "Z_B"}) EXPECT_NE(report.find(s), std::string::npos) << s;
}

TEST(Staged, PinholeStereoScenarioWithinTolerance) {
  const SimulatedDataset sim = Simulate(ReadScenario(ScenarioPath("pinhole-stereo")), 2);
  const CalibrationInput in = InputFromSimulation(sim);
  StagedOptions o;
  o.compare_models = false;
  const StagedResult r = RunStaged(in, o);
  EXPECT_FALSE(r.calib.Has("ir"));
  EXPECT_FALSE(r.calib.depth);
  for (const char* name : {"left", "right"}) {
    const CameraError e = CompareCamera(sim.truth.cameras.at(name), r.calib.cameras.at(name));
    EXPECT_LT(e.fx_px, 1.0) << name;
    EXPECT_LT(e.cx_px, 1.0) << name;
    EXPECT_LT(e.projection_rms_px, 0.8) << name;
    EXPECT_LT(e.aligned_rms_px, 0.3) << name;
  }
  const TransformError lr = CompareTransform(*sim.truth.T_left_right, *r.calib.T_left_right);
  EXPECT_LT(lr.rotation_deg, 0.1);
  EXPECT_LT(lr.translation_mm, 1.0);
  EXPECT_LT(r.table1[0].delta_y, 0.2);
}

// OpenCV's sample stereo pairs (real images, 9x6 corners): detection finds the boards, and the
// staged stereo result equals a direct cv::stereoCalibrate on the same corners.
// One camera's corners in another order than the other's (reversed: what another detector may
// write) cannot be one rigid pair: named before stereoCalibrate returns a confident wrong answer (RMS
// 40 px, 177 deg, exit 0 once). Good pairs pass: OpenCV's sample pairs, and the default rig at 1 px.
TEST(RigGeometry, CornersOfOneCameraInAnotherOrderAreNamed) {
  const std::string data = "/usr/share/doc/opencv-doc/examples/data";
  ASSERT_TRUE(std::filesystem::exists(data + "/left01.jpg")) << "opencv-doc is not installed (scripts/setup.sh --tests installs it)";
  test::TempDir dir;
  test::WriteText(dir / "dataset.yaml", "%YAML:1.0\n---\nboard: { type: chessboard, cols: 9, rows: 6, square_mm: 25. }\n"
                                        "cameras: { left: { model: pinhole }, right: { model: pinhole } }\n");
  for (const char* side : {"left", "right"}) {
    std::filesystem::create_directories(dir / side);
    for (const char* stem : {"01", "02", "03", "04", "05", "06", "07", "08"})
      std::filesystem::copy_file(data + "/" + side + stem + ".jpg", dir / (std::string(side) + "/" + stem + ".jpg"));
  }
  CalibrationInput in = InputFromDataset(LoadDataset(dir.path()));
  const StagedResult good = RunStaged(in);
  const Camera left = good.calib.cameras.at("left"), right = good.calib.cameras.at("right");
  double rms = NAN;
  std::vector<std::string> used;
  EXPECT_NO_THROW(RigFromBoardPoses(in, left, "right", right, in.StemsWith({"left", "right"}), &rms, &used));
  for (auto& o : in.corners)
    if (o.camera == "left") std::reverse(o.points.begin(), o.points.end());
  try {
    RigFromBoardPoses(in, left, "right", right, in.StemsWith({"left", "right"}), &rms, &used);
    ADD_FAILURE() << "reversed corners accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("left-right: the views' transforms"), std::string::npos) << e.what();
  }
  EXPECT_THROW(RunStaged(in), Error);
  // The default rig at 1 px corner noise: its views' transforms agree within the limit.
  Scenario sc = ReadScenario(ScenarioPath("default"));
  sc.level = SimulationLevel::kObservations;
  sc.pixel_noise_px = 1.0;
  const SimulatedDataset sim = Simulate(sc, 4);
  const CalibrationInput noisy = InputFromSimulation(sim);
  for (const char* name : {"right", "ir"})
    EXPECT_NO_THROW(RigFromBoardPoses(noisy, sim.truth.cameras.at("left"), name, sim.truth.cameras.at(name),
                                      noisy.StemsWith({"left", name}), &rms, &used))
        << name;
}

TEST(Staged, OpenCvSampleStereoPairsAgreeWithDirectStereoCalibrate) {
  const std::string data = "/usr/share/doc/opencv-doc/examples/data";
  ASSERT_TRUE(std::filesystem::exists(data + "/left01.jpg")) << "opencv-doc is not installed (scripts/setup.sh --tests installs it): a missing prerequisite fails";
  test::TempDir dir;
  test::WriteText(dir / "dataset.yaml",
                  "%YAML:1.0\n---\nboard: { type: chessboard, cols: 9, rows: 6, square_mm: 25. }\n"
                  "cameras: { left: { model: pinhole }, right: { model: pinhole } }\n");
  std::filesystem::create_directories(dir / "left");
  std::filesystem::create_directories(dir / "right");
  for (int i = 1; i <= 14; ++i) {
    char stem[8];
    std::snprintf(stem, sizeof stem, "%02d", i);
    for (const char* side : {"left", "right"}) {
      const std::string src = data + "/" + side + stem + ".jpg";
      if (std::filesystem::exists(src)) std::filesystem::copy_file(src, dir / (std::string(side) + "/" + stem + ".jpg"));
    }
  }
  const Dataset ds = LoadDataset(dir.path());
  const CalibrationInput in = InputFromDataset(ds);
  EXPECT_FALSE(std::filesystem::exists(dir / "corners.yaml")) << "the corners cache waits for the command's success";
  CommitCornerCache(in);
  EXPECT_TRUE(std::filesystem::exists(dir / "corners.yaml"));
  const std::vector<std::string> pairs = in.StemsWith({"left", "right"});
  EXPECT_GE(pairs.size(), 10u) << "boards found in both images";
  StagedOptions o;
  o.compare_models = false;
  o.outlier_view_factor = 1e9;  // keep every view, as the direct call does
  const StagedResult r = RunStaged(in, o);
  ASSERT_EQ(r.views.at("left-right").size(), pairs.size());

  // The direct way: calibrateCamera per camera, stereoCalibrate with fixed intrinsics.
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> a, b;
  for (const auto& s : pairs) {
    std::vector<cv::Point3f> o3;
    for (const auto& p : in.spec.board.Corners()) o3.emplace_back(p.x(), p.y(), 0.f);
    obj.push_back(o3);
    std::vector<cv::Point2f> pa, pb;
    for (const auto& p : in.Find("left", s)->points) pa.emplace_back(p.x(), p.y());
    for (const auto& p : in.Find("right", s)->points) pb.emplace_back(p.x(), p.y());
    a.push_back(pa);
    b.push_back(pb);
  }
  const cv::Size size = in.image_sizes.at("left");
  const auto cam = [](const Camera& c) { return cv::Mat((cv::Mat_<double>(3, 3) << c.fx(), 0, c.cx(), 0, c.fy(), c.cy(), 0, 0, 1)); };
  const auto dist = [](const Camera& c) { return cv::Mat(c.Distortion(), true).reshape(1, 1); };
  cv::Mat K1 = cam(r.calib.cameras.at("left")), D1 = dist(r.calib.cameras.at("left"));
  cv::Mat K2 = cam(r.calib.cameras.at("right")), D2 = dist(r.calib.cameras.at("right"));
  cv::Mat R, T, E, F;
  cv::stereoCalibrate(obj, a, b, K1, D1, K2, D2, size, R, T, E, F, cv::CALIB_FIX_INTRINSIC,
                      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-12));
  Eigen::Matrix4d T_right_left = Eigen::Matrix4d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) T_right_left(i, j) = R.at<double>(i, j);
    T_right_left(i, 3) = T.at<double>(i);
  }
  const TransformError e = CompareTransform(InverseTransform(T_right_left), *r.calib.T_left_right);
  EXPECT_LT(e.rotation_deg, 1e-6);
  EXPECT_LT(e.translation_mm, 1e-6);
  // And direct mono calibration gives the same intrinsics.
  std::vector<cv::Mat> rv, tv;
  cv::Mat K, D;
  cv::calibrateCamera(obj, a, size, K, D, rv, tv, 0, cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-12));
  // Staged used every left view (a superset of the pairs), so compare loosely against this subset.
  EXPECT_NEAR(K.at<double>(0, 0), r.calib.cameras.at("left").fx(), 10.0);
  // Baseline of the real rig is sensible (the squares are taken as 25 mm).
  const double baseline_mm = r.calib.T_left_right->topRightCorner<3, 1>().norm();
  EXPECT_GT(baseline_mm, 30.0);
}

// Observation-level corners (no images at all) through the command-line tool.
TEST(Staged, CornersOnlyDatasetThroughTheCommand) {
  test::TempDir dir;
  const std::string bin = test::RigcalBinary();
  auto r = test::Run(bin + " simulate --scenario " + ScenarioPath("pinhole-stereo") + " --level observations --seed 4 --out " +
                     (dir / "ds"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_FALSE(std::filesystem::exists(dir / "ds/left"));
  r = test::Run(bin + " staged " + (dir / "ds") + " --out " + (dir / "calib.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const RigCalibration c = ReadCalibration(dir / "calib.yaml");
  const GroundTruth gt = ReadGroundTruth(dir / "ds/ground_truth.yaml");
  // 0.3 px observation noise (five times the detector's): a looser bound than at image level.
  EXPECT_LT(CompareCamera(gt.calib.cameras.at("left"), c.cameras.at("left")).aligned_rms_px, 1.0);
  EXPECT_TRUE(std::filesystem::exists(dir / "calib.yaml.report.md"));
  r = test::Run(bin + " staged " + (dir / "nope") + " --out " + (dir / "x.yaml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("nope"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.yaml"));
}

CalibrationInput ObservationInput(const std::string& scenario, uint64_t seed, int frames) {
  Scenario sc = ReadScenario(ScenarioPath(scenario));
  sc.level = SimulationLevel::kObservations;
  sc.board_frames.count = frames;
  sc.wall_frames.count = 0;
  sc.rig.depth.reset();
  sc.rig.cameras.erase("ir");
  sc.rig.T_left_ir.reset();
  return InputFromSimulation(Simulate(sc, seed));
}

TEST(Staged, AViewThatBreaksCvFisheyeIsDroppedWithAMessage) {
  CalibrationInput in = ObservationInput("default", 5, 12);
  // All corners of one left view at one pixel: cv::fisheye::calibrate's InitExtrinsics asserts.
  CornerObservation bad = *in.Find("left", "003");
  for (auto& p : bad.points) p = bad.points[0];
  for (auto& o : in.corners)
    if (o.camera == "left" && o.stem == "003") o = bad;
  // A view with its corners shuffled: no exception, but a large RMS.
  for (auto& o : in.corners)
    if (o.camera == "right" && o.stem == "007") std::reverse(o.points.begin() + 10, o.points.begin() + 30);
  StagedOptions opt;
  opt.compare_models = false;
  const StagedResult r = RunStaged(in, opt);
  auto logged = [&](const std::string& a, const std::string& b) {
    for (const auto& l : r.log)
      if (l.find(a) != std::string::npos && l.find(b) != std::string::npos) return true;
    return false;
  };
  EXPECT_TRUE(logged("view 003 makes OpenCV fail", "InitExtrinsics")) << ::testing::PrintToString(r.log);
  EXPECT_TRUE(logged("right", "view 007 has RMS")) << ::testing::PrintToString(r.log);
  const auto& lv = r.views.at("left");
  EXPECT_EQ(std::count(lv.begin(), lv.end(), "003"), 0);
  EXPECT_EQ(lv.size(), 11u);
}

TEST(Staged, TooFewViewsOrNoCornersIsAClearError) {
  CalibrationInput in = ObservationInput("pinhole-stereo", 6, 3);
  try {
    RunStaged(in);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("only 3 usable views, at least 4 are needed"), std::string::npos) << e.what();
  }
  in.corners.clear();
  try {
    RunStaged(in);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("left"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("only 0 usable views"), std::string::npos) << e.what();
  }
  StagedOptions bad;
  bad.stereo_model = "omni";
  EXPECT_THROW(RunStaged(in, bad), Error);
}

TEST(Staged, ImagesWithoutBoardsAreReportedNotFatal) {
  test::TempDir dir;
  const auto r0 = test::Run(test::RigcalBinary() + " simulate --scenario " + ScenarioPath("pinhole-stereo") + " --seed 8 --out " + (dir / "ds"));
  ASSERT_EQ(r0.exit_code, 0) << r0.output;
  // Two images replaced by blank ones, one by a file that is not an image.
  cv::imwrite(dir / "ds/left/000.png", cv::Mat(768, 1024, CV_8UC1, cv::Scalar(128)));
  cv::imwrite(dir / "ds/right/001.png", cv::Mat(768, 1024, CV_8UC1, cv::Scalar(128)));
  test::WriteText(dir / "ds/left/002.png", "garbage");
  const auto r = test::Run(test::RigcalBinary() + " staged " + (dir / "ds") + " --out " + (dir / "c.yaml") + " --compare_models=false");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("left/000.png: no complete 9x6 board found"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("right/001.png: no complete 9x6 board found"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("left/002.png: cannot read image"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace rigcal

namespace rigcal {
namespace {

// The staged depth steps leave out board frames whose depth does not show the board where the
// corners put it (boards moved by 150-300 mm between colour and depth), naming them, and no good one.
TEST(Staged, DepthOfMovedBoardsIsLeftOutOfTheDepthSteps) {
  Scenario sc = ReadScenario(test::ScenarioPath("default"));
  sc.level = SimulationLevel::kObservations;
  sc.inconsistent.share = 0.1;
  sc.inconsistent.kinds = {"moved_depth"};
  sc.inconsistent.moved_min_mm = 150, sc.inconsistent.moved_max_mm = 300;
  const SimulatedDataset sim = Simulate(sc, 1);
  StagedOptions o;
  o.compare_models = false;
  const StagedResult r = RunStaged(InputFromSimulation(sim), o);
  ASSERT_TRUE(r.depth.has_value());
  for (const auto& stem : r.depth->frames_left_out) EXPECT_TRUE(sim.inconsistent.count(stem)) << "good frame " << stem << " left out";
  int named = 0;
  for (const auto& [stem, kind] : sim.inconsistent)
    for (const auto& l : r.log) named += l.find("depth of frame " + stem) != std::string::npos;
  EXPECT_EQ(named, static_cast<int>(r.depth->frames_left_out.size()));
  // Measured on seed 1: all 3 moved frames left out (a frame without the whole board in the depth
  // image is not in the depth steps at all, so not every moved frame can be judged in general).
  EXPECT_GE(r.depth->frames_left_out.size(), 2u) << ::testing::PrintToString(r.log);
  std::cout << "staged left out " << ::testing::PrintToString(r.depth->frames_left_out) << " of " << sim.inconsistent.size() << " moved\n";
}

}  // namespace
}  // namespace rigcal
