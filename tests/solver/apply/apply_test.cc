#include "solver/apply/apply.h"

#include <glog/logging.h>
#include <gtest/gtest.h>
#include <filesystem>
#include <functional>

#include <opencv2/imgcodecs.hpp>

#include "io/calibration_file.h"
#include "io/depth_rays.h"
#include "io/error.h"
#include "io/rectification.h"
#include "io/simulate.h"
#include "solver/evaluate/compare.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

// Correcting simulated wall maps with the true calibration: the true depth to the noise level.
TEST(Apply, CorrectDepthMapRecoversTrueDepth) {
  Scenario sc = ReadScenario(std::string(RIGCAL_SOURCE_DIR) + "/datasets/scenarios/default.yaml");
  const Eigen::Vector4d wall(0.0, 0.0, 1.0, 2000.0);
  cv::Mat1b id;
  const cv::Mat1d truth = TrueDepthMap(sc.rig, sc.depth, sc.board, nullptr, &wall, &id);
  const cv::Mat1w raw = MeasureDepth(truth, id, *sc.rig.depth, sc.depth, 3);
  const CorrectedDepth c = CorrectDepthMap(*sc.rig.depth, raw);
  EXPECT_EQ(c.out_of_range, 0);
  double sq_raw = 0, sq = 0;
  int n = 0;
  for (int v = 0; v < raw.rows; ++v)
    for (int u = 0; u < raw.cols; ++u) {
      EXPECT_EQ(raw(v, u) == 0, c.depth(v, u) == 0) << "0 stays 0, measurements stay measurements";
      if (raw(v, u) == 0) continue;
      sq_raw += std::pow(raw(v, u) - truth(v, u), 2);
      sq += std::pow(c.depth(v, u) - truth(v, u), 2);
      ++n;
    }
  const double noise = std::hypot(sc.depth.noise_mm_at_1m * 4.0, std::sqrt(2.0 / 12));  // noise, two roundings
  EXPECT_NEAR(std::sqrt(sq / n), noise, 0.1 * noise);
  EXPECT_GT(std::sqrt(sq_raw / n), 1.5 * noise);
  DepthCalibration small = *sc.rig.depth;
  small.distortion_map = cv::Mat1f::zeros(10, 10);
  EXPECT_THROW(CorrectDepthMap(small, raw), Error);
}

// The inputs of the command tests: DIR/c.yaml (the true calibration), DIR/a.png (a simulated wall
// map at 1.5 m, returned) and DIR/small.png (a map of the wrong size).
cv::Mat1w WriteCommandInputs(const Scenario& sc, const test::TempDir& dir) {
  WriteCalibration(dir / "c.yaml", sc.rig);
  const Eigen::Vector4d wall(0.0, 0.0, 1.0, 1500.0);
  cv::Mat1b id;
  const cv::Mat1w raw = MeasureDepth(TrueDepthMap(sc.rig, sc.depth, sc.board, nullptr, &wall, &id), id, *sc.rig.depth, sc.depth, 4);
  CHECK(cv::imwrite(dir / "a.png", raw));
  CHECK(cv::imwrite(dir / "small.png", cv::Mat1w(48, 64, uint16_t(1000))));
  return raw;
}

TEST(Apply, CorrectDepthCommandSkipsBadMapsAndGoesOn) {
  test::TempDir dir;
  const Scenario sc = ReadScenario(test::ScenarioPath("default"));
  const cv::Mat1w raw = WriteCommandInputs(sc, dir);
  const auto r = test::Run(test::RigcalBinary() + " correct-depth " + (dir / "c.yaml") + " " + (dir / "a.png") + " " +
                           (dir / "small.png") + " " + (dir / "missing.png") + " --out " + (dir / "out"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("small.png: depth map is 64x48 but the calibration's ir camera is 640x480"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("missing.png"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("corrected 1 of 3"), std::string::npos) << r.output;
  const cv::Mat out = cv::imread(dir / "out/a.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(out.type(), CV_16UC1);
  ASSERT_EQ(out.size(), raw.size());
  // The contract's equation by hand (docs/conventions.md, Depth): Z = raw x unit_mm, Z' = Z + (W0 + W1 Z
  // + W2 Z^2) D(u, v), written rounded to mm; no measurement stays 0.
  const DepthCalibration& m = *sc.rig.depth;
  ASSERT_EQ(m.model, "polynomial");
  ASSERT_EQ(m.params.size(), 3u);
  int measured = 0;
  double largest_correction = 0;
  for (int v = 0; v < raw.rows; ++v)
    for (int u = 0; u < raw.cols; ++u) {
      const uint16_t o = cv::Mat1w(out)(v, u);
      if (raw(v, u) == 0) {
        ASSERT_EQ(o, 0) << u << "," << v;
        continue;
      }
      const double z = raw(v, u) * m.measurement.unit_mm;
      const double corrected = z + (m.params[0] + m.params[1] * z + m.params[2] * z * z) * m.distortion_map(v, u);
      ASSERT_LE(std::abs(o - corrected), 0.5 + 1e-3) << u << "," << v;
      largest_correction = std::max(largest_correction, std::abs(corrected - z));
      ++measured;
    }
  EXPECT_GT(measured, 0.9 * raw.total());
  EXPECT_GT(largest_correction, 5.0) << "the scenario's correction must be large enough to see";
}

}  // namespace
}  // namespace rigcal

namespace rigcal {
namespace {

// Registers every depth and wall map of a simulated dataset with the true calibration and checks the
// result against the true depth that the rectified left camera sees.
void CheckRegistrationOnScenario(const std::string& scenario) {
  const Scenario sc = ReadScenario(test::ScenarioPath(scenario));
  SimulateOptions so;
  so.view_truth = true;
  const SimulatedDataset sim = Simulate(sc, 11, so);
  ASSERT_TRUE(sim.truth_rectification);
  const DepthRegistration reg(sim.truth, *sim.truth_rectification);
  const double scale = sim.truth_rectification->FocalPx() / sim.truth.cameras.at("ir").fx();
  const int radius = std::max(2, static_cast<int>(std::ceil((sc.depth.edge_dropout_px + 2) * scale)));
  int pixels = 0, filled = 0, stray = 0, filled_total = 0;
  double q2 = 0;
  for (const char* sensor : {"depth", "wall"}) {
    for (const auto& [stem, raw] : sim.images.at(sensor)) {
      const cv::Mat1f out = reg.Register(raw);
      const ViewDepthTruth& truth = sim.view_truth.at("rectified_left").at(stem);
      const RegisteredDepthAgreement a = CompareRegisteredDepth(out, truth, sc.depth, sc.rig.depth->measurement.unit_mm, radius);
      if (a.pixels == 0) continue;  // the board is outside the depth sensor's view
      pixels += a.pixels;
      filled += static_cast<int>(std::lround(a.filled * a.pixels));
      q2 += a.normalised_std * a.normalised_std * a.filled * a.pixels;
      stray += a.stray;
      filled_total += a.filled_total;
      EXPECT_GE(a.filled, 0.99) << scenario << " " << sensor << " " << stem;
      EXPECT_LT(a.normalised_std, 1.2) << scenario << " " << sensor << " " << stem;
    }
  }
  ASSERT_GT(pixels, 100000) << "the check must cover enough pixels to mean something";
  const double fill = static_cast<double>(filled) / pixels;
  const double nstd = std::sqrt(q2 / filled);
  std::cout << scenario << ": " << pixels << " checked pixels, filled " << fill << ", error std / noise " << nstd << ", stray "
            << stray << " of " << filled_total << "\n";
  EXPECT_GE(fill, 0.99);
  EXPECT_LT(nstd, 1.2);
  // No surface bridged across a discontinuity: stray depths are at most 0.1% of the filled pixels.
  EXPECT_LT(stray, 0.001 * filled_total);
}

TEST(Register, FisheyeRigIntoRectifiedLeft) { CheckRegistrationOnScenario("default"); }
TEST(Register, PinholeRigUpsampledIntoRectifiedLeft) { CheckRegistrationOnScenario("pinhole-rgbd"); }

}  // namespace
}  // namespace rigcal

namespace rigcal {
namespace {

// The paper's Delta_||y from ground truth: exact corners of the same board corner, rectified with the
// file `rigcal rectify` writes, have equal rows in left and right.
void CheckRectifiedRows(const std::string& scenario) {
  test::TempDir dir;
  const SimulatedDataset sim = Simulate(ReadScenario(test::ScenarioPath(scenario)), 5);
  WriteCalibration(dir / "c.yaml", sim.truth);
  const auto r = test::Run(test::RigcalBinary() + " rectify " + (dir / "c.yaml") + " --out " + (dir / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Rectification rect = ReadRectification(dir / "out/rectification.yaml");
  std::map<std::string, const CornerObservation*> right;
  for (const auto& o : sim.true_corners)
    if (o.camera == "right") right[o.stem] = &o;
  double worst = 0;
  int n = 0;
  for (const auto& o : sim.true_corners) {
    if (o.camera != "left" || !right.count(o.stem)) continue;
    for (size_t i = 0; i < o.points.size(); ++i) {
      Eigen::Vector2d a, b;
      ASSERT_TRUE(RectifyPoint(sim.truth.cameras.at("left"), rect.R1, rect.P1, o.points[i], &a));
      ASSERT_TRUE(RectifyPoint(sim.truth.cameras.at("right"), rect.R2, rect.P2, right[o.stem]->points[i], &b));
      worst = std::max(worst, std::abs(a.y() - b.y()));
      ++n;
    }
  }
  ASSERT_GT(n, 500);
  EXPECT_LT(worst, 0.1) << scenario << ": worst row difference over " << n << " corners";
  const double baseline = sim.truth.T_left_right->topRightCorner<3, 1>().norm();
  EXPECT_NEAR(rect.BaselineMm(), baseline, 1e-6);
}

TEST(Rectify, RowsAgreeOnTheFisheyeRig) { CheckRectifiedRows("default"); }
TEST(Rectify, RowsAgreeOnThePinholeRig) { CheckRectifiedRows("pinhole-rgbd"); }

// Rectified images: an image that cannot be read or has the wrong size is reported, the others are written.
TEST(Rectify, ImagesAndBadInput) {
  test::TempDir dir;
  const Scenario sc = ReadScenario(test::ScenarioPath("default"));
  WriteCalibration(dir / "c.yaml", sc.rig);
  std::filesystem::create_directories(dir / "left");
  std::filesystem::create_directories(dir / "elsewhere");
  ASSERT_TRUE(cv::imwrite(dir / "left/a.png", cv::Mat1b(800, 1280, uchar(200))));
  ASSERT_TRUE(cv::imwrite(dir / "left/small.png", cv::Mat1b(80, 128, uchar(200))));
  test::WriteText(dir / "left/broken.png", "not an image");
  ASSERT_TRUE(cv::imwrite(dir / "elsewhere/b.png", cv::Mat1b(800, 1280, uchar(200))));
  const std::string base = test::RigcalBinary() + " rectify " + (dir / "c.yaml");
  auto r = test::Run(base + " " + (dir / "left/a.png") + " " + (dir / "left/small.png") + " " + (dir / "left/broken.png") + " " +
                     (dir / "left/missing.png") + " --out " + (dir / "out"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("small.png: is 128x80 but the left camera is 1280x800"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("broken.png: cannot be read"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("missing.png: cannot be read"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("rectified 1 of 4"), std::string::npos) << r.output;
  const cv::Mat out = cv::imread(dir / "out/left/a.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(out.size(), cv::Size(1280, 800));
  EXPECT_EQ(out.at<uchar>(400, 640), 200) << "the centre of a uniform image stays uniform";
  // Where each rectified pixel comes from, by hand: its ray R1^T K'^-1 (u, v, 1) through the left
  // camera's model (pinned to cv::fisheye elsewhere). On a 16-bit image linear in x and y, bilinear
  // resampling is exact: the rectified value is the function at that source point to within 1 (an
  // identity, a transposed or a right-camera remap is thousands off).
  cv::Mat1w ramp(800, 1280);
  for (int y = 0; y < ramp.rows; ++y)
    for (int x = 0; x < ramp.cols; ++x) ramp(y, x) = static_cast<uint16_t>(20 * x + 10 * y);
  ASSERT_TRUE(cv::imwrite(dir / "left/ramp.png", ramp));
  r = test::Run(base + " " + (dir / "left/ramp.png") + " --out " + (dir / "out5"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const cv::Mat1w rect_img = cv::imread(dir / "out5/left/ramp.png", cv::IMREAD_UNCHANGED);
  const Rectification rect = ReadRectification(dir / "out5/rectification.yaml");
  const Camera& left = sc.rig.cameras.at("left");
  const double f = rect.P1.at<double>(0, 0), cx = rect.P1.at<double>(0, 2), cy = rect.P1.at<double>(1, 2);
  Eigen::Matrix3d R1;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R1(i, j) = rect.R1.at<double>(i, j);
  int checked = 0;
  for (int v = 40; v < 800; v += 97)
    for (int u = 40; u < 1280; u += 131) {
      const Eigen::Vector3d ray = R1.transpose() * Eigen::Vector3d((u - cx) / f, (v - cy) / rect.P1.at<double>(1, 1), 1.0);
      Eigen::Vector2d src;
      if (!left.Project(ray, &src) || src.x() < 1 || src.y() < 1 || src.x() > 1278 || src.y() > 798) continue;
      EXPECT_NEAR(rect_img(v, u), 20 * src.x() + 10 * src.y(), 1.0) << u << "," << v;
      ++checked;
    }
  EXPECT_GT(checked, 30);
  r = test::Run(base + " " + (dir / "elsewhere/b.png") + " --out " + (dir / "out2"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("not in a folder named left or right; say which with --camera"), std::string::npos) << r.output;
  r = test::Run(base + " " + (dir / "elsewhere/b.png") + " --camera right --out " + (dir / "out3"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "out3/right/b.png"));
  // A calibration without a stereo pair.
  RigCalibration mono = sc.rig;
  mono.cameras.erase("right");
  mono.T_left_right.reset();
  WriteCalibration(dir / "mono.yaml", mono);
  r = test::Run(test::RigcalBinary() + " rectify " + (dir / "mono.yaml") + " --out " + (dir / "out4"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("mono.yaml: rectification needs a stereo pair"), std::string::npos) << r.output;
}

// register through the CLI: the written depth is the wall computed by hand, the disparity is f B / Z;
// calibrations without depth or ir and bad maps get clear errors while the other maps go on.
TEST(Register, CommandWritesDepthAndDisparityAndSkipsBadMaps) {
  test::TempDir dir;
  const Scenario sc = ReadScenario(test::ScenarioPath("default"));
  const cv::Mat1w raw = WriteCommandInputs(sc, dir);
  ASSERT_TRUE(cv::imwrite(dir / "eight.png", cv::Mat1b(480, 640, uchar(100))));
  const auto r = test::Run(test::RigcalBinary() + " register " + (dir / "c.yaml") + " " + (dir / "a.png") + " " + (dir / "small.png") +
                           " " + (dir / "eight.png") + " " + (dir / "missing.png") + " --out " + (dir / "out"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("small.png: depth map is 64x48 but the calibration's D is 640x480"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("eight.png"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("missing.png"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("registered 1 of 4"), std::string::npos) << r.output;
  const Rectification rect = ReadRectification(dir / "out/rectification.yaml");
  const cv::Mat depth = cv::imread(dir / "out/depth/a.png", cv::IMREAD_UNCHANGED);
  const cv::Mat disparity = cv::imread(dir / "out/disparity/a.tiff", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(depth.type(), CV_16UC1);
  ASSERT_EQ(disparity.type(), CV_32FC1);
  ASSERT_EQ(depth.size(), rect.size);
  // The wall z = 1500 mm of the ir frame, by hand into the rectified left frame (X_rect = R1 (R X_ir +
  // t) with T_left_ir = [R t]): normal n = R1 R e_z, offset 1500 + n . R1 t; the depth a rectified pixel
  // sees is Z = offset / (n . K'^-1 (u, v, 1)).
  Eigen::Matrix3d R1;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R1(i, j) = rect.R1.at<double>(i, j);
  const Eigen::Matrix4d& T = *sc.rig.T_left_ir;
  const Eigen::Vector3d n = R1 * T.topLeftCorner<3, 3>() * Eigen::Vector3d::UnitZ();
  const double offset = 1500.0 + n.dot(R1 * T.topRightCorner<3, 1>());
  const double fx = rect.P1.at<double>(0, 0), fy = rect.P1.at<double>(1, 1), cx = rect.P1.at<double>(0, 2),
               cy = rect.P1.at<double>(1, 2);
  const double fb = rect.FocalPx() * rect.BaselineMm();
  int filled = 0;
  double sum = 0, sq = 0;
  for (int y = 0; y < depth.rows; ++y)
    for (int x = 0; x < depth.cols; ++x) {
      const double z = depth.at<uint16_t>(y, x), d = disparity.at<float>(y, x);
      ASSERT_EQ(z > 0, d > 0) << x << "," << y;
      if (!(z > 0)) continue;
      ++filled;
      const double wall = offset / n.dot(Eigen::Vector3d((x - cx) / fx, (y - cy) / fy, 1.0));
      sum += z - wall;
      sq += (z - wall) * (z - wall);
      // The disparity belongs to the unrounded depth that was written rounded.
      EXPECT_NEAR(d * z, fb, fb * 0.5 / z + 1e-2) << x << "," << y;
    }
  // Measured (seed 4): 134325 pixels filled (13% of the view: the ir camera sees less than the fisheye
  // one), mean -0.002 mm, RMS 1.32 mm against a depth noise of 0.8 x 1.5^2 = 1.8 mm per pixel (the
  // interpolation between depth pixels averages some of it away).
  ASSERT_GT(filled, 100000);
  const double noise = sc.depth.noise_mm_at_1m * 1.5 * 1.5;
  const double mean = sum / filled, rms = std::sqrt(sq / filled);
  std::cout << "register command: filled " << double(filled) / depth.total() << ", mean " << mean << " mm, RMS " << rms
            << " mm, noise " << noise << " mm\n";
  EXPECT_LT(std::abs(mean), 0.3);
  EXPECT_GT(rms, 0.3 * noise);
  EXPECT_LT(rms, 1.2 * noise);

  for (const char* lacks : {"depth", "ir"}) {
    RigCalibration c = sc.rig;
    if (std::string(lacks) == "depth") c.depth.reset();
    else c.cameras.erase("ir"), c.T_left_ir.reset(), c.depth.reset();
    WriteCalibration(dir / "lacks.yaml", c);
    const auto bad = test::Run(test::RigcalBinary() + " register " + (dir / "lacks.yaml") + " " + (dir / "a.png") + " --out " + (dir / "o2"));
    EXPECT_NE(bad.exit_code, 0);
    EXPECT_NE(bad.output.find("lacks.yaml: the calibration has no depth model"), std::string::npos) << bad.output;
  }
}

}  // namespace
}  // namespace rigcal

namespace rigcal {
namespace {

// No measurement stays no measurement, even where f(0) = W0 is not zero.
TEST(Register, MissingDepthStaysMissing) {
  Scenario sc = ReadScenario(test::ScenarioPath("default"));
  sc.rig.depth->params[0] = 50.0;
  const DepthRegistration reg(sc.rig, ComputeRectification(sc.rig));
  const cv::Mat1w none(480, 640, uint16_t(0));
  EXPECT_EQ(cv::countNonZero(reg.Register(none)), 0);
  cv::Mat1w block = none.clone();
  block(cv::Rect(300, 200, 40, 30)).setTo(1500);
  const cv::Mat1f out = reg.Register(block);
  EXPECT_GT(cv::countNonZero(out), 200);
  double lo, hi;
  cv::minMaxLoc(out, &lo, &hi, nullptr, nullptr, out > 0);
  EXPECT_GT(lo, 1400.0);  // everything near 1.5 m (f D a few mm plus W0 D), nothing near the camera
  EXPECT_LT(hi, 1700.0);
}

// An ir camera calibrated at 320x240 with a 640x480 D (an outside corpus's file) corrected and
// registered 640x480 maps in silence: both refuse now, naming both sizes; a map of the right size
// passes the check.
TEST(Apply, IrSizeThatContradictsTheDepthMapsIsRefused) {
  RigCalibration calib = ReadScenario(test::ScenarioPath("default")).rig;
  CheckDepthMapSize(calib, cv::Size(640, 480));  // consistent: no throw
  Camera& ir = calib.cameras.at("ir");
  ir = Camera::Make(CameraModelType::kPinhole, 320, 240, ir.fx() / 2, ir.fy() / 2, ir.cx() / 2, ir.cy() / 2, {0, 0, 0, 0, 0});
  const std::string correct = test::ErrorOf([&] { CheckDepthMapSize(calib, cv::Size(640, 480)); });
  EXPECT_NE(correct.find("640x480"), std::string::npos) << correct;
  EXPECT_NE(correct.find("ir camera is 320x240"), std::string::npos) << correct;
  const std::string reg = test::ErrorOf([&] { DepthRegistration r(calib, ComputeRectification(calib)); });
  EXPECT_NE(reg.find("320x240"), std::string::npos) << reg;
  EXPECT_NE(reg.find("640x480"), std::string::npos) << reg;
  // The D alone of another size is named as D.
  calib = ReadScenario(test::ScenarioPath("default")).rig;
  const std::string d = test::ErrorOf([&] { CheckDepthMapSize(calib, cv::Size(320, 240)); });
  EXPECT_NE(d.find("ir camera is 640x480"), std::string::npos) << d;
}

// A tilted plane, seen without noise: 1/Z is affine in the image on a plane, so the registered 1/Z
// (interpolated linearly over each triangle) must equal the plane's own at every pixel drawn, whatever
// the triangles. The expected depth is the plane's, from P1 and T_rect_ir by hand:
// Z(x, y) = d_rect / (n_rect . ((x - cx) / fx, (y - cy) / fy, 1)). Raw values in 0.05 mm units (their
// rounding moves Z by at most 0.025 mm); the plane's depth changes by about 2-4 mm per rectified pixel,
// so a wrong barycentric weight or a pixel drawn one column off shows by millimetres.
void CheckPlaneIsExact(const std::string& scenario, int min_filled) {
  Scenario sc = ReadScenario(test::ScenarioPath(scenario));
  DepthCalibration& depth = *sc.rig.depth;
  depth.distortion_map.setTo(0);  // Z' = Z
  depth.measurement.unit_mm = 0.05;
  const Camera& ir = sc.rig.cameras.at("ir");
  const cv::Size size(ir.width, ir.height);
  const Eigen::Vector3d n_ir = Eigen::Vector3d(0.3, -0.15, 1.0).normalized();
  const double d_ir = n_ir.z() * 1800.0;  // through (0, 0, 1800 mm)
  const cv::Mat3d rays = DepthRayMap(ir, size, depth.shift_u_px, depth.shift_v_px);
  cv::Mat1w raw(size, uint16_t(0));
  for (int v = 0; v < size.height; ++v)
    for (int u = 0; u < size.width; ++u) {
      const cv::Vec3d& r = rays(v, u);
      const double z = d_ir / (n_ir.x() * r[0] + n_ir.y() * r[1] + n_ir.z());
      ASSERT_TRUE(z > 1000.0 && z < 3200.0) << z;  // inside the 16-bit range at 0.05 mm
      raw(v, u) = static_cast<uint16_t>(std::lround(z / 0.05));
    }
  const Rectification rect = ComputeRectification(sc.rig);
  RegistrationOptions o;
  o.fill_holes = false;
  const cv::Mat1f out = DepthRegistration(sc.rig, rect, o).Register(raw);
  const Eigen::Matrix4d T = rect.RectFromLeft() * *sc.rig.T_left_ir;
  const Eigen::Vector3d n = T.topLeftCorner<3, 3>() * n_ir;
  const double d = n.dot(T.topLeftCorner<3, 3>() * Eigen::Vector3d(0, 0, d_ir / n_ir.z()) + T.topRightCorner<3, 1>());
  const double fx = rect.P1.at<double>(0, 0), fy = rect.P1.at<double>(1, 1), cx = rect.P1.at<double>(0, 2), cy = rect.P1.at<double>(1, 2);
  int filled = 0;
  double worst = 0;
  for (int y = 0; y < out.rows; ++y)
    for (int x = 0; x < out.cols; ++x) {
      if (out(y, x) == 0) continue;
      ++filled;
      const double expected = d / (n.x() * (x - cx) / fx + n.y() * (y - cy) / fy + n.z());
      worst = std::max(worst, std::abs(out(y, x) - expected));
    }
  std::cout << scenario << ": plane registered at " << filled << " pixels, worst error " << worst << " mm\n";
  EXPECT_GT(filled, min_filled);
  EXPECT_LT(worst, 0.1);
}

// The fisheye rig's view is coarser than the depth map (most blocks hold one pixel centre: the
// vectorised single-pixel path); the pinhole rig's is finer (every block drawn by the scalar pass).
TEST(Register, APlaneIsExactWhereverDrawnFisheye) { CheckPlaneIsExact("default", 100000); }
TEST(Register, APlaneIsExactWhereverDrawnPinhole) { CheckPlaneIsExact("pinhole-rgbd", 500000); }

}  // namespace
}  // namespace rigcal

namespace rigcal {
namespace {

// Registration options, each switched on and off on maps made here: a uniform wall at 1.5 m, with one
// depth pixel missing, and a step between 1000 and 1100 mm (10%) down the middle.
class RegistrationOptionsTest : public ::testing::Test {
 protected:
  void SetUp() override { sc_ = ReadScenario(test::ScenarioPath("default")); sc_.rig.depth->distortion_map.setTo(0); }
  cv::Mat1f Register(const cv::Mat1w& raw, const RegistrationOptions& o) const {
    return DepthRegistration(sc_.rig, ComputeRectification(sc_.rig), o).Register(raw);
  }
  Scenario sc_;
};

// Single missing depth pixels (every third pixel of every third row: each has its 8 neighbours)
// leave holes in the view unless fill_holes fills them (then the view is the complete map's).
TEST_F(RegistrationOptionsTest, FillHoles) {
  const cv::Mat1w full(480, 640, uint16_t(1500));
  cv::Mat1w holed = full.clone();
  for (int v = 1; v < 479; v += 3)
    for (int u = 1; u < 639; u += 3) holed(v, u) = 0;
  RegistrationOptions on, off;
  off.fill_holes = false;
  const int complete = cv::countNonZero(Register(full, on));
  const int with_fill = cv::countNonZero(Register(holed, on));
  const int without_fill = cv::countNonZero(Register(holed, off));
  std::cout << "fill_holes: complete " << complete << ", filled " << with_fill << ", unfilled " << without_fill << "\n";
  // Measured: 134340 pixels complete and filled, 104316 unfilled.
  EXPECT_EQ(with_fill, complete);
  EXPECT_LT(without_fill, 0.95 * complete) << "missing pixels must leave holes when not filled";
  EXPECT_GT(without_fill, 0.3 * complete) << "holes of single pixels, not more";
}

// A 10% step is a discontinuity for max_step 0.05 (nothing registered between the two depths) and a
// surface for max_step 0.2 (triangles across it give depths in between). Stripes 8 px wide make 79
// such steps. The walls are z = 1000 and
// 1100 mm in the ir frame; T_left_ir's 1.4 degrees tilt them by at most 15 mm over the view.
TEST_F(RegistrationOptionsTest, MaxStepDecidesWhatIsBridged) {
  cv::Mat1w step(480, 640, uint16_t(1000));
  for (int u = 8; u < 640; u += 16) step.colRange(u, u + 8).setTo(1100);  // 79 steps
  RegistrationOptions strict, loose;
  loose.max_step = 0.2;
  strict.occlusion_guard_px = loose.occlusion_guard_px = 0;
  auto between = [](const cv::Mat1f& m) { return cv::countNonZero((m > 1030.f) & (m < 1070.f)); };
  const int strict_between = between(Register(step, strict)), loose_between = between(Register(step, loose));
  std::cout << "max_step: pixels between the two depths, 0.05: " << strict_between << ", 0.2: " << loose_between << "\n";
  EXPECT_EQ(strict_between, 0);
  EXPECT_GT(loose_between, 1000);  // measured 8413
}

// The far side of the step next to the near side is what the sensor sees and the left camera may not:
// the guard drops far pixels within its radius of a nearer surface, never near ones.
TEST_F(RegistrationOptionsTest, OcclusionGuardDropsFarPixelsNextToNearOnes) {
  cv::Mat1w step(480, 640, uint16_t(1100));
  step.colRange(0, 320).setTo(1000);
  RegistrationOptions guarded, open;
  open.occlusion_guard_px = 0;
  const cv::Mat1f g = Register(step, guarded), o = Register(step, open);
  const int near_g = cv::countNonZero((g > 0.f) & (g < 1050.f)), near_o = cv::countNonZero((o > 0.f) & (o < 1050.f));
  const int far_g = cv::countNonZero(g > 1050.f), far_o = cv::countNonZero(o > 1050.f);
  std::cout << "occlusion guard: near " << near_g << " / " << near_o << ", far " << far_g << " / " << far_o << "\n";
  EXPECT_EQ(near_g, near_o);
  EXPECT_LT(far_g, far_o);
  // About the guard's radius (4 depth px, scaled into the view) times the step's length in the view:
  // measured 1000 of 67678 far pixels dropped.
  EXPECT_GT(far_o - far_g, 500);
  EXPECT_LT(far_o - far_g, 0.2 * far_o);
}

}  // namespace
}  // namespace rigcal
