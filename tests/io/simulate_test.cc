// The simulator against its own ground truth: rendered corners where the true model projects them,
// depth that the true correction turns back into the true depth, holes and dropout where the scenario
// puts them, reproducible output.
#include "io/simulate.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "io/dataset.h"
#include "io/detect.h"
#include "io/error.h"
#include "io/rectification.h"
#include "residuals/depth_model.h"
#include "residuals/rigid.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

using test::ScenarioPath;

// Rendered images: OpenCV's detector (rigcal's default settings) finds the corners within 0.1 px RMS
// of the true projections, in the board frame's order, in every camera.
TEST(Simulate, DetectedCornersAgreeWithTrueProjections) {
  Scenario sc = ReadScenario(ScenarioPath("default"));
  sc.board_frames.count = 8;
  sc.wall_frames.count = 0;
  const SimulatedDataset sim = Simulate(sc, 7);
  double sq = 0;
  int n = 0, boards = 0;
  for (const CornerObservation& truth : sim.true_corners) {
    const cv::Mat& img = sim.images.at(truth.camera).at(truth.stem);
    const Detection d = DetectChessboard(img, sc.board);
    if (!d.found) continue;
    ++boards;
    for (int i = 0; i < sc.board.NumCorners(); ++i) {
      const double e = (d.points[i] - truth.points[i]).norm();
      ASSERT_LT(e, 1.0) << truth.camera << " " << truth.stem << " corner " << i << " (wrong order?)";
      sq += e * e;
      ++n;
    }
  }
  EXPECT_GE(boards, static_cast<int>(sim.true_corners.size()) * 9 / 10) << "detected boards of visible ones";
  const double rms = std::sqrt(sq / n);
  EXPECT_LT(rms, 0.1) << "detection RMS against true projections [px]";
  RecordProperty("detection_rms_px", std::to_string(rms));
}

// Correcting simulated depth with the true model gives back the true depth to the noise level.
TEST(Simulate, TrueCorrectionRecoversTrueDepthToNoiseLevel) {
  Scenario sc = ReadScenario(ScenarioPath("default"));
  const RigCalibration& rig = sc.rig;
  const DepthCalibration& dm = *rig.depth;
  ASSERT_EQ(dm.model, "polynomial");
  const std::vector<double>& W = dm.params;
  ASSERT_GT(std::abs(W[2]), 0.0);
  for (double dist : {1200.0, 2600.0}) {
    const Eigen::Vector4d wall(0.05, -0.03, std::sqrt(1 - 0.05 * 0.05 - 0.03 * 0.03), dist);
    cv::Mat1b id;
    const cv::Mat1d truth = TrueDepthMap(rig, sc.depth, sc.board, nullptr, &wall, &id);
    const cv::Mat1w raw = MeasureDepth(truth, id, dm, sc.depth, 99);
    double sum = 0, sum2 = 0, expected_var = 0, raw_err2 = 0;
    int n = 0;
    for (int v = 0; v < raw.rows; ++v) {
      for (int u = 0; u < raw.cols; ++u) {
        if (raw(v, u) == 0) continue;
        const double z = raw(v, u) * dm.measurement.unit_mm;
        // The contract's correction written out here, not the code's: Z' = Z + (W0 + W1 Z + W2 Z^2) D.
        const double e = z + (W[0] + W[1] * z + W[2] * z * z) * dm.D(u, v) - truth(v, u);
        const double sigma = sc.depth.SigmaMm(truth(v, u));
        sum += e;
        sum2 += e * e;
        raw_err2 += (z - truth(v, u)) * (z - truth(v, u));
        expected_var += sigma * sigma + dm.measurement.unit_mm * dm.measurement.unit_mm / 12;  // noise plus quantisation
        ++n;
      }
    }
    ASSERT_GT(n, raw.total() / 2);
    const double mean = sum / n, std_dev = std::sqrt(sum2 / n - mean * mean), expected = std::sqrt(expected_var / n);
    EXPECT_NEAR(std_dev, expected, 0.1 * expected) << "at " << dist << " mm";
    EXPECT_LT(std::abs(mean), 0.05 * expected + 0.02);
    // And the uncorrected depth is clearly worse: the distortion is there to be calibrated.
    EXPECT_GT(std::sqrt(raw_err2 / n), 1.5 * expected) << "at " << dist << " mm";
  }
}

TEST(Simulate, HolesAndEdgeDropoutWhereTheScenarioSays) {
  Scenario sc = ReadScenario(ScenarioPath("default"));
  sc.depth.hole_fraction = 0.05;
  sc.depth.edge_dropout_px = 3;
  const RigCalibration& rig = sc.rig;
  // A board 1 m in front of the ir camera, fronto-parallel.
  const Eigen::Matrix4d T_ir_board = MakeTransform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-160, -100, 1000));
  cv::Mat1b id;
  const cv::Mat1d truth = TrueDepthMap(rig, sc.depth, sc.board, &T_ir_board, nullptr, &id);
  const cv::Mat1w raw = MeasureDepth(truth, id, *rig.depth, sc.depth, 5);
  int board = 0, interior = 0, interior_holes = 0, near_edge = 0, near_edge_measured = 0;
  const int r = sc.depth.edge_dropout_px;
  for (int v = r + 2; v < raw.rows - r - 2; ++v) {
    for (int u = r + 2; u < raw.cols - r - 2; ++u) {
      bool edge = false, far = true;
      for (int dv = -r - 1; dv <= r + 1; ++dv)
        for (int du = -r - 1; du <= r + 1; ++du) {
          const bool differs = id(v + dv, u + du) != id(v, u);
          if (differs && std::abs(dv) <= r && std::abs(du) <= r) edge = true;
          if (differs) far = false;
        }
      board += id(v, u) == 1;
      if (edge) {
        ++near_edge;
        near_edge_measured += raw(v, u) != 0;
      } else if (far) {
        ++interior;
        interior_holes += raw(v, u) == 0;
      }
    }
  }
  ASSERT_GT(board, 10000);
  ASSERT_GT(near_edge, 1000);
  EXPECT_EQ(near_edge_measured, 0) << "pixels within " << r << " px of the board's edge must have no depth";
  const double frac = static_cast<double>(interior_holes) / interior;
  EXPECT_NEAR(frac, 0.05, 0.005) << "hole fraction away from edges";
  // Depth pixel (u, v) sees IR pixel (u + 3, v): the board's left edge in the depth map lies 3 px left
  // of where the unshifted IR ray would put it.
  const Camera& ir = rig.cameras.at("ir");
  Eigen::Vector2d edge_px;
  ASSERT_TRUE(ir.Project(ApplyTransform(T_ir_board, Eigen::Vector3d(sc.board.MinX() - sc.board.margin_mm, 100, 0)), &edge_px));
  const int row = static_cast<int>(std::lround(edge_px.y()));
  int first_board_col = -1;
  for (int u = 0; u < id.cols && first_board_col < 0; ++u)
    if (id(row, u) == 1) first_board_col = u;
  EXPECT_NEAR(first_board_col, edge_px.x() - rig.depth->shift_u_px, 1.0);
}

TEST(Simulate, ObservationLevelNoiseHasTheScenarioSigma) {
  Scenario sc = ReadScenario(ScenarioPath("kinect-comparison"));
  ASSERT_EQ(sc.level, SimulationLevel::kObservations);
  const SimulatedDataset sim = Simulate(sc, 3);
  ASSERT_EQ(sim.corners.size(), sim.true_corners.size());
  EXPECT_GT(sim.board_stems.size(), 20u);
  EXPECT_TRUE(sim.images.count("left") == 0 && sim.images.count("ir") == 0);
  EXPECT_EQ(sim.images.at("depth").size(), sim.board_stems.size());
  double sq = 0;
  int n = 0;
  for (size_t k = 0; k < sim.corners.size(); ++k)
    for (size_t i = 0; i < sim.corners[k].points.size(); ++i) {
      sq += (sim.corners[k].points[i] - sim.true_corners[k].points[i]).squaredNorm();
      n += 2;
    }
  EXPECT_NEAR(std::sqrt(sq / n), sc.pixel_noise_px, 0.03 * sc.pixel_noise_px);
}

std::map<std::string, std::string> ReadTree(const std::string& root) {
  std::map<std::string, std::string> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root))
    if (e.is_regular_file()) files[std::filesystem::relative(e.path(), root).string()] = test::ReadText(e.path().string());
  return files;
}

TEST(Simulate, SameScenarioAndSeedGiveIdenticalFilesWithAnyThreadCount) {
  Scenario sc = ReadScenario(ScenarioPath("default"));
  sc.board_frames.count = 3;
  sc.wall_frames.count = 2;
  test::TempDir dir;
  SimulateOptions one, two;
  one.threads = 1;
  two.threads = 2;
  WriteSimulatedDataset(Simulate(sc, 11, one), dir / "a");
  WriteSimulatedDataset(Simulate(sc, 11, two), dir / "b");
  WriteSimulatedDataset(Simulate(sc, 12, two), dir / "c");
  const auto a = ReadTree(dir / "a"), b = ReadTree(dir / "b"), c = ReadTree(dir / "c");
  ASSERT_EQ(a.size(), 1u + 1u + 3u * 4u + 2u);  // dataset.yaml, ground_truth.yaml, 3 x (left right ir depth), 2 walls
  EXPECT_TRUE(a == b) << "same seed, different thread counts";
  EXPECT_FALSE(a.at("left/000.png") == c.at("left/000.png")) << "another seed gives other data";
  EXPECT_THROW(WriteSimulatedDataset(Simulate(sc, 11, two), dir / "a"), Error) << "non-empty folder without overwrite";
  // Scene frames (rendered in parallel jobs of their own) too.
  Scenario scenes = ReadScenario(ScenarioPath("fusion-default"));
  scenes.scene_frames.count = 2;
  WriteSimulatedDataset(Simulate(scenes, 11, one), dir / "d");
  WriteSimulatedDataset(Simulate(scenes, 11, two), dir / "e");
  const auto d = ReadTree(dir / "d"), e = ReadTree(dir / "e");
  ASSERT_EQ(d.size(), 1u + 1u + 2u * 3u);  // dataset.yaml, ground_truth.yaml, 2 x (left right depth)
  EXPECT_TRUE(d == e) << "scene frames: same seed, different thread counts";
}

TEST(Simulate, GroundTruthHasTheContractKeysAndInfoReadsTheDataset) {
  Scenario sc = ReadScenario(ScenarioPath("default"));
  sc.board_frames.count = 4;
  sc.wall_frames.count = 3;
  sc.level = SimulationLevel::kObservations;
  test::TempDir dir;
  const SimulatedDataset sim = Simulate(sc, 2);
  WriteSimulatedDataset(sim, dir / "ds");
  const GroundTruth gt = ReadGroundTruth(dir / "ds/ground_truth.yaml");
  EXPECT_EQ(gt.board_stems, sim.board_stems);
  ASSERT_EQ(gt.board_poses.size(), 4u);
  EXPECT_LT((gt.board_poses[2] - sim.board_poses[2]).cwiseAbs().maxCoeff(), 1e-9);
  ASSERT_EQ(gt.wall_planes.size(), 3u);
  for (const auto& p : gt.wall_planes) {
    EXPECT_NEAR(p.head<3>().norm(), 1.0, 1e-12);
    EXPECT_GT(p(3), sc.wall_frames.min_mm * 0.9);
  }
  ASSERT_TRUE(gt.calib.depth);
  EXPECT_DOUBLE_EQ(gt.calib.depth->shift_u_px, 3.0);
  const cv::Mat1f& D = gt.calib.depth->distortion_map;
  ASSERT_EQ(D.size(), cv::Size(640, 480));
  EXPECT_NEAR(std::sqrt(cv::mean(D.mul(D))[0]), 1.0, 1e-5) << "D is normalised to RMS 1";
  const std::string text = test::ReadText(dir / "ds/ground_truth.yaml");
  for (const char* key : {"board_stems:", "board_poses:", "wall_stems:", "wall_planes:", "noise:", "T_left_ir:"})
    EXPECT_NE(text.find(key), std::string::npos) << key;

  const Dataset ds = LoadDataset(dir / "ds");
  EXPECT_TRUE(ds.problems.empty()) << ds.Summary();
  EXPECT_EQ(ds.board_stems.size(), 4u);
  EXPECT_EQ(ds.Sensor("wall")->files.size(), 3u);
  const auto r = test::Run(test::RigcalBinary() + " info " + (dir / "ds"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("depth: depth_mm, unit 1 mm, invalid value 0, 4 board maps (640x480), 3 wall maps"), std::string::npos) << r.output;
}

// The scenario text `text`, written to `path`, is refused with an error containing `what`.
void ExpectScenarioError(const std::string& path, const std::string& text, const std::string& what) {
  test::WriteText(path, text);
  try {
    ReadScenario(path);
    FAIL() << path << " was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(Simulate, ScenarioErrorsNameTheKey) {
  test::TempDir dir;
  std::string text = test::ReadText(ScenarioPath("pinhole-stereo"));
  ExpectScenarioError(dir / "a.yaml", text + "colour: red\n", "unknown key 'colour'");
  std::string no_t = text.substr(0, text.find("T_left_right")) + text.substr(text.find("board_frames"));
  ExpectScenarioError(dir / "b.yaml", no_t, "missing map 'T_left_right'");
  // Scene frames need the stereo pair and the sensor (pinhole-stereo has no depth), and images.
  ExpectScenarioError(dir / "c.yaml", text + "scene_frames: { count: 3 }\n", "'scene_frames' needs a stereo pair");
  const std::string fusion = test::ReadText(ScenarioPath("fusion-default"));
  ExpectScenarioError(dir / "d.yaml",
                      fusion.substr(0, fusion.find("level: image")) + "level: observations" + fusion.substr(fusion.find("level: image") + 12),
                      "need 'level: image'");
  test::WriteText(dir / "e.yaml", fusion.substr(0, fusion.find("distance_mm: [ 500., 10000. ]")) + "distance_mm: [ 500., 800. ]" +
                                      fusion.substr(fusion.find("distance_mm: [ 500., 10000. ]") + 29));
  EXPECT_THROW(ReadScenario(dir / "e.yaml"), Error);
  // A board too large for any view: a clear error, not an endless search.
  Scenario sc = ReadScenario(ScenarioPath("pinhole-stereo"));
  sc.board.square_mm = 400;
  sc.board_frames.max_mm = 600;
  EXPECT_THROW(Simulate(sc, 1), Error);
}

}  // namespace
}  // namespace rigcal

namespace rigcal {
namespace {

// The view truth of the left and rectified left cameras describes the same points: a rectified pixel's
// point, projected through the left fisheye, lands where the left truth has the same point (within
// 0.2% of Z), the depth sensor's truth agrees on points it sees, and --view_truth writes the files.
TEST(Simulate, ViewTruthIsConsistentAcrossViewsAndWritten) {
  Scenario sc = ReadScenario(test::ScenarioPath("default"));
  sc.level = SimulationLevel::kObservations;
  sc.board_frames.count = 3;
  sc.wall_frames.count = 1;
  SimulateOptions so;
  so.view_truth = true;
  const SimulatedDataset sim = Simulate(sc, 3, so);
  ASSERT_TRUE(sim.truth_rectification);
  const Rectification& rect = *sim.truth_rectification;
  const Camera& left = sim.truth.cameras.at("left");
  const Eigen::Matrix4d T_left_rect = InverseTransform(rect.RectFromLeft());
  const Eigen::Matrix4d T_ir_left = sim.truth.CameraFromLeft("ir");
  for (const std::string& stem : {sim.board_stems[0], sim.wall_stems[0]}) {
    const ViewDepthTruth& r = sim.view_truth.at("rectified_left").at(stem);
    const ViewDepthTruth& l = sim.view_truth.at("left").at(stem);
    const cv::Mat1w& raw = sim.images.at(stem[0] == 'w' ? "wall" : "depth").at(stem);
    int checked = 0, seen = 0, seen_with_depth = 0;
    std::vector<double> normalised;  // (true Z - corrected measurement) / sigma
    for (int y = 5; y < r.depth_mm.rows; y += 37) {
      for (int x = 5; x < r.depth_mm.cols; x += 41) {
        const double z = r.depth_mm(y, x);
        if (!(z > 0)) continue;
        const Eigen::Vector3d p_rect(z * (x - rect.P1.at<double>(0, 2)) / rect.FocalPx(), z * (y - rect.P1.at<double>(1, 2)) / rect.P1.at<double>(1, 1), z);
        const Eigen::Vector3d p_left = ApplyTransform(T_left_rect, p_rect);
        Eigen::Vector2d px;
        if (!left.Project(p_left, &px) || !left.InImage(px, 2)) continue;
        const int u = static_cast<int>(std::lround(px.x())), v = static_cast<int>(std::lround(px.y()));
        if (l.surface_id(v, u) != r.surface_id(y, x)) continue;  // at an edge
        EXPECT_NEAR(l.depth_mm(v, u), p_left.z(), 0.002 * p_left.z()) << stem << " " << x << "," << y;
        ++checked;
        if (!r.seen_by_depth(y, x)) continue;
        ++seen;
        // The depth sensor's pixel of this point measured about Z in the ir frame (noise and D below 3%).
        const Eigen::Vector3d p_ir = ApplyTransform(T_ir_left, p_left);
        Eigen::Vector2d q;
        ASSERT_TRUE(sim.truth.cameras.at("ir").Project(p_ir, &q));
        q -= Eigen::Vector2d(sim.truth.depth->shift_u_px, sim.truth.depth->shift_v_px);
        const uint16_t d = raw(static_cast<int>(std::lround(q.y())), static_cast<int>(std::lround(q.x())));
        if (d == 0) continue;
        ++seen_with_depth;
        EXPECT_NEAR(d * sim.truth.depth->measurement.unit_mm, p_ir.z(), 0.03 * p_ir.z()) << stem << " " << x << "," << y;
        // The contract's model by hand (docs/conventions.md): the true Z is the measurement m plus
        // (W0 + W1 m + W2 m^2) D(u, v), up to the noise (sigma = 0.8 mm (Z / 1 m)^2 here, and the
        // rounding to whole mm).
        const double m = d * sim.truth.depth->measurement.unit_mm;
        const std::vector<double>& W = sim.truth.depth->params;
        const double Dp = sim.truth.depth->D(static_cast<int>(std::lround(q.x())), static_cast<int>(std::lround(q.y())));
        const double sigma = std::sqrt(std::pow(sc.depth.SigmaMm(p_ir.z()), 2) + 1.0 / 12);
        normalised.push_back((p_ir.z() - (m + (W[0] + W[1] * m + W[2] * m * m) * Dp)) / sigma);
      }
    }
    EXPECT_GT(checked, 100) << stem;
    EXPECT_GT(seen_with_depth, 20) << stem;
    // Robust (a pixel at an edge may see the other surface): for Gaussian noise the median of |x| is
    // 0.674 and the median of x is 0. A D of the wrong sign or scale, or W applied to the true Z
    // instead of the measurement at these depths, moves them out (f(Z) D is 2-10 mm against a sigma
    // of 0.8-7 mm).
    std::vector<double> abs_n;
    for (double v : normalised) abs_n.push_back(std::abs(v));
    std::sort(normalised.begin(), normalised.end());
    std::sort(abs_n.begin(), abs_n.end());
    const double med = normalised[normalised.size() / 2], med_abs = abs_n[abs_n.size() / 2];
    EXPECT_LT(std::abs(med), 3.0 / std::sqrt(normalised.size())) << stem << ": median of (Z - corrected) / sigma";
    EXPECT_GT(med_abs, 0.45) << stem;
    EXPECT_LT(med_abs, 0.95) << stem;
  }
  test::TempDir dir;
  WriteSimulatedDataset(sim, dir / "d");
  const cv::Mat t = cv::imread(dir / ("d/ground_truth/rectified_left/" + sim.wall_stems[0] + ".tiff"), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(t.type(), CV_32FC1);
  EXPECT_EQ(cv::norm(t, sim.view_truth.at("rectified_left").at(sim.wall_stems[0]).depth_mm, cv::NORM_INF), 0.0);
  const cv::Mat m = cv::imread(dir / ("d/ground_truth/left/" + sim.board_stems[0] + "_mask.png"), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(m.type(), CV_8UC1);
  const ViewDepthTruth& l0 = sim.view_truth.at("left").at(sim.board_stems[0]);
  EXPECT_EQ(cv::norm(m, l0.surface_id + l0.seen_by_depth * 128, cv::NORM_INF), 0.0);
  EXPECT_EQ(ReadRectification(dir / "d/ground_truth/rectification.yaml").FocalPx(), rect.FocalPx());
}

}  // namespace
}  // namespace rigcal

namespace rigcal {
namespace {

// Inconsistent frames (Scenario::inconsistent): share x frames per kind, disjoint; each changes only
// what its kind says against the same scenario without them (same seed: same poses and noise).
TEST(Simulate, InconsistentFramesChangeOnlyWhatTheirKindSays) {
  Scenario sc = ReadScenario(ScenarioPath("default"));
  sc.level = SimulationLevel::kObservations;
  sc.board_frames.count = 20;
  sc.wall_frames.count = 0;
  const SimulatedDataset clean = Simulate(sc, 3);
  sc.inconsistent.share = 0.1;
  const SimulatedDataset bad = Simulate(sc, 3);
  std::map<std::string, int> per_kind;
  for (const auto& [stem, kind] : bad.inconsistent) per_kind[kind]++;
  EXPECT_EQ(per_kind["right_pose"], 2);
  EXPECT_EQ(per_kind["moved_depth"], 2);
  EXPECT_EQ(per_kind["foreground"], 2);
  EXPECT_EQ(bad.inconsistent.size(), 6u) << "disjoint across kinds";
  ASSERT_EQ(bad.corners.size(), clean.corners.size());
  for (size_t i = 0; i < bad.corners.size(); ++i) {
    const CornerObservation &b = bad.corners[i], &c = clean.corners[i];
    ASSERT_EQ(b.stem, c.stem);
    double d = 0;
    for (size_t k = 0; k < b.points.size(); ++k) d = std::max(d, (b.points[k] - c.points[k]).norm());
    const auto it = bad.inconsistent.find(b.stem);
    if (b.camera == "right" && it != bad.inconsistent.end() && it->second == "right_pose")
      EXPECT_GT(d, 3.0) << "right " << b.stem << " moved by at least 30 mm";
    else
      EXPECT_EQ(d, 0.0) << b.camera << " " << b.stem;
  }
  for (const auto& [stem, map] : clean.images.at("depth")) {
    const cv::Mat1w a = map, b = bad.images.at("depth").at(stem);
    const double changed = cv::countNonZero(a != b) / static_cast<double>(a.total());
    const auto it = bad.inconsistent.find(stem);
    const std::string kind = it == bad.inconsistent.end() ? "" : it->second;
    if (kind == "moved_depth" || kind == "foreground") {
      EXPECT_GT(changed, 0.002) << stem << " " << kind;
    } else {
      EXPECT_EQ(changed, 0.0) << stem;
    }
    if (kind == "foreground") {
      // The object is nearer than the board: where the maps differ, the bad one is nearer.
      int nearer = 0, differ = 0;
      for (int v = 0; v < a.rows; ++v)
        for (int u = 0; u < a.cols; ++u)
          if (a(v, u) != b(v, u) && a(v, u) > 0 && b(v, u) > 0) ++differ, nearer += b(v, u) < 0.8 * a(v, u);
      EXPECT_GT(nearer, 0.95 * differ) << stem;
    }
  }
}

}  // namespace
}  // namespace rigcal
