// The fast start (solver/start/fast_start.h) against the simulation's truth, and the failures that must
// send `rigcal calibrate` back to the staged procedure with a message naming the camera.
#include "solver/start/fast_start.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "io/calibration_input.h"
#include "io/error.h"
#include "io/scenario.h"
#include "io/simulate.h"
#include "solver/evaluate/compare.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

using test::ScenarioPath;

CalibrationInput Input(const Scenario& scenario, uint64_t seed) {
  return InputFromSimulation(Simulate(scenario, seed));
}

bool Logged(const StagedResult& r, const std::string& a, const std::string& b) {
  return std::any_of(r.log.begin(), r.log.end(),
                     [&](const std::string& l) { return l.find(a) != std::string::npos && l.find(b) != std::string::npos; });
}

// OpenCV's own mono calibration of `name` on the same corners (cv::fisheye::calibrate or
// cv::calibrateCamera with its default 5 coefficients): the least-squares answer the fast start's
// robust refinement must reach at 0.1-0.3 px noise, and its RMS.
Camera OpenCvMono(const CalibrationInput& in, const std::string& name, double* rms) {
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img;
  for (const auto& s : in.StemsWith({name})) {
    obj.emplace_back(), img.emplace_back();
    for (int i = 0; i < in.spec.board.NumCorners(); ++i) {
      const Eigen::Vector3d X = in.spec.board.Corner(i);
      const Eigen::Vector2d p = in.Find(name, s)->points[i];
      obj.back().emplace_back(X.x(), X.y(), X.z());
      img.back().emplace_back(p.x(), p.y());
    }
  }
  const cv::Size size = in.image_sizes.at(name);
  const CameraModelType model = in.spec.cameras.at(name).model;
  cv::Mat K, D;
  std::vector<cv::Mat> rv, tv;
  const cv::TermCriteria term(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-12);
  if (model == CameraModelType::kFisheye)
    *rms = cv::fisheye::calibrate(obj, img, size, K, D, rv, tv, cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_FIX_SKEW, term);
  else
    *rms = cv::calibrateCamera(obj, img, size, K, D, rv, tv, 0, term);
  D = D.reshape(1, 1);
  D.convertTo(D, CV_64F);
  return Camera::Make(model, size.width, size.height, K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2),
                      K.at<double>(1, 2), std::vector<double>(D.begin<double>(), D.end<double>()));
}

// Each camera of the fast start against OpenCV's mono calibration of the same corners. Measured on
// seed 1 (fisheye-stereo-corners, pinhole-rgbd): fx within 0.012-0.10 px of OpenCV's, projection
// difference 0.014-0.015 px (fisheye) and 0.10-0.25 px (pinhole, whose k3 extrapolates to the
// corners of the image), RMS equal to 4 digits. The tolerances are about twice those; a start with the
// wrong model, a loss that bites at this noise, or a refinement stopped early misses them.
void ExpectMatchesOpenCv(const CalibrationInput& in, const StagedResult& r, double max_projection_px) {
  for (const auto& [name, spec] : in.spec.cameras) {
    double cv_rms = NAN;
    const Camera ref = OpenCvMono(in, name, &cv_rms);
    const CameraError e = CompareCamera(ref, r.calib.cameras.at(name));
    EXPECT_LT(e.fx_px, 0.2) << name;
    EXPECT_LT(e.fy_px, 0.2) << name;
    EXPECT_LT(e.cx_px, 0.3) << name;
    EXPECT_LT(e.cy_px, 0.3) << name;
    EXPECT_LT(e.projection_rms_px, max_projection_px) << name;
    // Plain RMS of a robust fit: never below the least-squares minimum, and within 1% of it.
    EXPECT_GE(r.mono_rms_px.at(name), cv_rms * (1 - 1e-4)) << name;
    EXPECT_LT(r.mono_rms_px.at(name), cv_rms * 1.01) << name;
    EXPECT_EQ(r.views.at(name).size(), in.StemsWith({name}).size()) << name << ": no clean view dropped";
  }
}

TEST(FastStart, FisheyeStereoCornersMatchOpenCvAndTruth) {
  const Scenario sc = ReadScenario(ScenarioPath("fisheye-stereo-corners"));
  const SimulatedDataset sim = Simulate(sc, 1);
  const CalibrationInput in = InputFromSimulation(sim);
  const StagedResult r = FastStart(in);
  ExpectMatchesOpenCv(in, r, 0.04);
  for (const char* name : {"left", "right"}) {
    // Corner noise 0.1 px per coordinate: the 2-D RMS is 0.1 * sqrt(2) = 0.141 px less what the fit
    // absorbs (measured 0.135); far below means the RMS is computed on the wrong points.
    EXPECT_GT(r.mono_rms_px.at(name), 0.12) << name;
    EXPECT_LT(r.mono_rms_px.at(name), 0.15) << name;
  }
  // The rig from the two mono fits (their intrinsics errors included, 2.6 mm / 0.08 deg measured): a
  // start, which the joint refines to 0.01 mm (docs/benchmarks.md).
  const TransformError lr = CompareTransform(*sim.truth.T_left_right, *r.calib.T_left_right);
  EXPECT_LT(lr.translation_mm, 6.0);
  EXPECT_LT(lr.rotation_deg, 0.2);
  ASSERT_TRUE(r.rect.has_value());
  EXPECT_EQ(r.T_left_board.size(), in.StemsWith({"left"}).size());
}

// A long focal length (the usual guess max(w, h) / pi is 0.57x of it): only the focal scan brings the
// PnP poses close enough for the refinement to reach OpenCV's answer.
TEST(FastStart, FisheyeFocalFarFromTheUsualGuess) {
  Scenario sc = ReadScenario(ScenarioPath("fisheye-stereo-corners"));
  for (auto& [name, cam] : sc.rig.cameras)
    cam = Camera::Make(cam.model, cam.width, cam.height, 720., 720.5, cam.cx(), cam.cy(), cam.Distortion());
  sc.board_frames.min_mm = 900., sc.board_frames.max_mm = 2400.;  // keep the boards inside the narrower view
  const CalibrationInput in = Input(sc, 2);
  ExpectMatchesOpenCv(in, FastStart(in), 0.1);
}

// Pinhole colour + IR with depth: the cameras match OpenCV's, T_left_ir comes from the shared views,
// and the depth model is left provisional (measurement only) for the joint to estimate.
TEST(FastStart, PinholeRgbdMatchesOpenCvAndLeavesDepthProvisional) {
  const Scenario sc = ReadScenario(ScenarioPath("pinhole-rgbd"));
  const SimulatedDataset sim = Simulate(sc, 1);
  const CalibrationInput in = InputFromSimulation(sim);
  const StagedResult r = FastStart(in);
  ExpectMatchesOpenCv(in, r, 0.5);
  ASSERT_TRUE(r.calib.T_left_ir.has_value());
  const TransformError li = CompareTransform(*sim.truth.T_left_ir, *r.calib.T_left_ir);
  EXPECT_LT(li.translation_mm, 8.0);
  EXPECT_LT(li.rotation_deg, 1.0);
  ASSERT_TRUE(r.depth.has_value());
  EXPECT_TRUE(r.depth->provisional);
  ASSERT_TRUE(r.calib.depth.has_value());
  EXPECT_TRUE(r.calib.depth->distortion_map.empty()) << "no D before the joint estimates it";
}

// One view whose right corners are shifted by 25 px (a mislabelled pair): dropped from the right
// camera's start, named in the log, and the fit still near the truth.
TEST(FastStart, DropsAnOutlierView) {
  const Scenario sc = ReadScenario(ScenarioPath("fisheye-stereo-corners"));
  const SimulatedDataset sim = Simulate(sc, 1);
  CalibrationInput in = InputFromSimulation(sim);
  const std::string bad = in.StemsWith({"right"}).at(5);
  for (auto& c : in.corners)
    if (c.camera == "right" && c.stem == bad)
      for (size_t i = 0; i < c.points.size(); i += 2) c.points[i].x() += 25.;
  const StagedResult r = FastStart(in);
  const auto& kept = r.views.at("right");
  EXPECT_EQ(std::count(kept.begin(), kept.end(), bad), 0) << bad << " kept";
  EXPECT_EQ(kept.size(), in.StemsWith({"right"}).size() - 1);
  EXPECT_TRUE(Logged(r, "right", "view " + bad)) << ::testing::PrintToString(r.log);
  double cv_rms = NAN;
  CalibrationInput clean = InputFromSimulation(sim);
  clean.corners.erase(std::remove_if(clean.corners.begin(), clean.corners.end(),
                                     [&](const CornerObservation& c) { return c.camera == "right" && c.stem == bad; }),
                      clean.corners.end());
  EXPECT_LT(CompareCamera(OpenCvMono(clean, "right", &cv_rms), r.calib.cameras.at("right")).projection_rms_px, 0.04)
      << "the fit without the view is OpenCV's without it";
}

TEST(FastStart, TooFewViewsNamesTheCamera) {
  const Scenario sc = ReadScenario(ScenarioPath("fisheye-stereo-corners"));
  CalibrationInput in = Input(sc, 1);
  const std::vector<std::string> stems = in.StemsWith({"left"});
  in.corners.erase(std::remove_if(in.corners.begin(), in.corners.end(),
                                  [&](const CornerObservation& c) {
                                    return c.camera == "left" && std::find(stems.begin() + 3, stems.end(), c.stem) != stems.end();
                                  }),
                   in.corners.end());
  try {
    FastStart(in);
    FAIL() << "three left views accepted";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("left"), std::string::npos) << m;
    EXPECT_NE(m.find("at least 4"), std::string::npos) << m;
  }
}

// Corners that no camera explains (every view's points shuffled): an implausible or high-RMS fit is
// an error, never a start.
TEST(FastStart, ScrambledCornersAreAnError) {
  const Scenario sc = ReadScenario(ScenarioPath("fisheye-stereo-corners"));
  CalibrationInput in = Input(sc, 1);
  for (auto& c : in.corners)
    if (c.camera == "left") std::reverse(c.points.begin() + c.points.size() / 3, c.points.end());
  EXPECT_THROW(FastStart(in), Error);
}

}  // namespace
}  // namespace rigcal
