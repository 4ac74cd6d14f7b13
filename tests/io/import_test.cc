// Import formats (io/import_format.h): every format round-trips rigcal's own export (export, import:
// the same numbers to 1e-9), and reads files written the way the other program writes them, with the
// directions and units checked against values computed by hand from each format's convention.
#include "io/import_format.h"

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "io/calibration_file.h"
#include "io/distortion_refit.h"
#include "io/error.h"
#include "io/scenario.h"
#include "residuals/rigid.h"
#include "solver/apply/apply.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

// The default scenario's true rig (fisheye stereo + pinhole ir, k3 = 0 so that radtan carries it).
RigCalibration Rig() {
  RigCalibration c = ReadScenario(test::ScenarioPath("default")).rig;
  std::vector<double> d = c.cameras.at("ir").Distortion();
  d[4] = 0;
  const Camera& ir = c.cameras.at("ir");
  c.cameras["ir"] = Camera::Make(ir.model, ir.width, ir.height, ir.fx(), ir.fy(), ir.cx(), ir.cy(), d);
  c.depth.reset();
  return c;
}

RigCalibration Import(const std::string& format, const std::string& path, const ImportOptions& o = {},
                      std::vector<std::string>* notes = nullptr) {
  const ImportFormat* f = FindImportFormat(format);
  if (!f) throw Error("no import format " + format);
  return ImportCalibration(*f, path, o, notes);
}

void ExpectSameCamera(const Camera& a, const Camera& b, const std::string& name) {
  EXPECT_EQ(a.model, b.model) << name;
  EXPECT_EQ(a.width, b.width) << name;
  EXPECT_EQ(a.height, b.height) << name;
  ASSERT_EQ(a.params.size(), b.params.size()) << name;
  for (size_t i = 0; i < a.params.size(); ++i) EXPECT_NEAR(a.params[i], b.params[i], 1e-9 * std::max(1.0, std::abs(a.params[i]))) << name << " " << i;
}

void ExpectSameTransform(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b, const std::string& name) {
  EXPECT_LT((a.block<3, 3>(0, 0) - b.block<3, 3>(0, 0)).cwiseAbs().maxCoeff(), 1e-12) << name;
  EXPECT_LT((a.block<3, 1>(0, 3) - b.block<3, 1>(0, 3)).norm(), 1e-9) << name << " (mm)";
}

std::string Export(const test::TempDir& dir, const RigCalibration& c, const std::string& format) {
  WriteCalibration(dir / "c.yaml", c);
  const auto r = test::Run(test::RigcalBinary() + " export " + (dir / "c.yaml") + " --format " + format + " --out " + (dir / format));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return dir / format;
}

TEST(Import, KalibrRoundTripsTheExport) {
  test::TempDir dir;
  const RigCalibration c = Rig();
  const RigCalibration back = Import("kalibr", Export(dir, c, "kalibr") + "/camchain.yaml");
  ASSERT_EQ(back.cameras.size(), 3u);
  for (const auto& [name, cam] : c.cameras) ExpectSameCamera(cam, back.cameras.at(name), name);
  ExpectSameTransform(*c.T_left_right, *back.T_left_right, "T_left_right");
  ExpectSameTransform(*c.T_left_ir, *back.T_left_ir, "T_left_ir");
  // The folder works as well as the file.
  EXPECT_NO_THROW(Import("kalibr", dir / "kalibr"));
}

TEST(Import, RosRoundTripsTheStereoPairAndSaysTheIrCameraHasNoTransform) {
  test::TempDir dir;
  const RigCalibration c = Rig();
  std::vector<std::string> notes;
  const RigCalibration back = Import("ros", Export(dir, c, "ros"), {}, &notes);
  ASSERT_EQ(back.cameras.size(), 2u);
  for (const char* name : {"left", "right"}) ExpectSameCamera(c.cameras.at(name), back.cameras.at(name), name);
  ExpectSameTransform(*c.T_left_right, *back.T_left_right, "T_left_right");
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("ir.yaml"), std::string::npos) << notes[0];
}

TEST(Import, OpenCvRoundTripsTheExport) {
  test::TempDir dir;
  const RigCalibration c = Rig();
  ImportOptions o;
  o.width = c.cameras.at("left").width;
  o.height = c.cameras.at("left").height;
  const RigCalibration back = Import("opencv", Export(dir, c, "opencv"), o);
  for (const char* name : {"left", "right"}) ExpectSameCamera(c.cameras.at(name), back.cameras.at(name), name);
  ExpectSameTransform(*c.T_left_right, *back.T_left_right, "T_left_right");
  o.width = 0;
  try {
    Import("opencv", dir / "opencv", o);
    ADD_FAILURE() << "no image size accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--width and --height"), std::string::npos) << e.what();
  }
}

// A camchain as Kalibr writes it (its own keys beside ours, block sequences), with transforms whose
// meaning is worked out by hand: cam1 = T_cn_cnm1 [I | (-0.12, 0, 0) m] puts the right camera 120 mm
// along left's x; cam2's T maps cam1 points into cam2 by a 90 degree turn about z and (0.01, 0.02,
// 0.03) m, so X_cam2 = Rz X_cam1 + t and X_left = X_cam1 + (120, 0, 0) mm, X_cam1 = Rz^T (X_cam2 - t).
TEST(Import, KalibrCamchainAsKalibrWritesIt) {
  test::TempDir dir;
  test::WriteText(dir / "camchain.yaml",
                  "cam0:\n  cam_overlaps: [1, 2]\n  camera_model: pinhole\n  distortion_coeffs: [0.1, -0.05, 0.01, 0.002]\n"
                  "  distortion_model: equidistant\n  intrinsics: [461.5, 460.25, 362.5, 248.75]\n  resolution: [752, 480]\n"
                  "  rostopic: /cam0/image_raw\n"
                  "cam1:\n  T_cn_cnm1:\n  - [1.0, 0.0, 0.0, -0.12]\n  - [0.0, 1.0, 0.0, 0.0]\n  - [0.0, 0.0, 1.0, 0.0]\n"
                  "  - [0.0, 0.0, 0.0, 1.0]\n  cam_overlaps: [0]\n  camera_model: pinhole\n"
                  "  distortion_coeffs: [0.1, -0.05, 0.01, 0.002]\n  distortion_model: equidistant\n"
                  "  intrinsics: [462.0, 461.0, 370.0, 250.0]\n  resolution: [752, 480]\n  rostopic: /cam1/image_raw\n"
                  "cam2:\n  T_cn_cnm1:\n  - [0.0, -1.0, 0.0, 0.01]\n  - [1.0, 0.0, 0.0, 0.02]\n  - [0.0, 0.0, 1.0, 0.03]\n"
                  "  - [0.0, 0.0, 0.0, 1.0]\n  camera_model: pinhole\n  distortion_coeffs: [0.01, -0.02, 0.001, 0.0005]\n"
                  "  distortion_model: radtan\n  intrinsics: [580.0, 581.0, 320.0, 240.0]\n  resolution: [640, 480]\n"
                  "  rostopic: /cam2/image_raw\n");
  const RigCalibration c = Import("kalibr", dir / "camchain.yaml");
  ASSERT_TRUE(c.Has("left") && c.Has("right") && c.Has("ir"));
  EXPECT_EQ(c.cameras.at("left").model, CameraModelType::kFisheye);
  EXPECT_EQ(c.cameras.at("ir").model, CameraModelType::kPinhole);
  EXPECT_DOUBLE_EQ(c.cameras.at("right").cx(), 370.0);
  EXPECT_EQ(c.cameras.at("ir").Distortion(), (std::vector<double>{0.01, -0.02, 0.001, 0.0005, 0.0}));
  Eigen::Matrix4d want_right = Eigen::Matrix4d::Identity();
  want_right(0, 3) = 120;
  ExpectSameTransform(want_right, *c.T_left_right, "T_left_right");
  // X_left = Rz^T X_ir - Rz^T t + (120, 0, 0): Rz^T = [0 1 0; -1 0 0; 0 0 1], Rz^T t = (20, -10, 30) mm.
  Eigen::Matrix4d want_ir = Eigen::Matrix4d::Identity();
  want_ir.block<3, 3>(0, 0) << 0, 1, 0, -1, 0, 0, 0, 0, 1;
  want_ir.block<3, 1>(0, 3) << 120 - 20, 10, -30;
  ExpectSameTransform(want_ir, *c.T_left_ir, "T_left_ir");
  // Names by --cameras instead of the order.
  ImportOptions o;
  o.camera_names = {"left", "ir", "right"};
  const RigCalibration d = Import("kalibr", dir / "camchain.yaml", o);
  ExpectSameTransform(want_right, *d.T_left_ir, "cam1 named ir");
}

// camera_info files as camera_calibration_parsers writes them for a stereo pair rectified with
// R1 = R2 = Rx(10 deg) and P2(0,3) = -fx' B with B = 0.12 m: X_right = R2^T (R1 X_left - (0.12, 0, 0)),
// i.e. the right camera 120 mm along Rx^T's x = left's x, with no rotation between the two.
TEST(Import, RosStereoPairAsCameraCalibrationParsersWritesIt) {
  test::TempDir dir;
  const double c = std::cos(10 * M_PI / 180), s = std::sin(10 * M_PI / 180);
  auto info = [&](const std::string& name, double tx) {
    char buf[2048];
    std::snprintf(buf, sizeof buf,
                  "image_width: 1280\nimage_height: 800\ncamera_name: %s\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
                  "  data: [400.5, 0, 640.25, 0, 401.5, 400.75, 0, 0, 1]\ndistortion_model: equidistant\n"
                  "distortion_coefficients:\n  rows: 1\n  cols: 4\n  data: [0.05, -0.01, 0.002, -0.0003]\n"
                  "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, %.17g, %.17g, 0, %.17g, %.17g]\n"
                  "projection_matrix:\n  rows: 3\n  cols: 4\n  data: [300, 0, 640, %.17g, 0, 300, 400, 0, 0, 0, 1, 0]\n",
                  name.c_str(), c, -s, s, c, tx);
    test::WriteText(dir / (name + ".yaml"), buf);
  };
  info("left", 0);
  info("right", -300 * 0.12);
  const RigCalibration cal = Import("ros", dir / "left.yaml");
  ASSERT_TRUE(cal.T_left_right);
  EXPECT_EQ(cal.cameras.at("left").model, CameraModelType::kFisheye);
  Eigen::Matrix4d want = Eigen::Matrix4d::Identity();
  want.block<3, 1>(0, 3) << 120, 0, 0;
  ExpectSameTransform(want, *cal.T_left_right, "T_left_right");
}

// stereo_calib.cpp's extrinsics: X_right = R X_left + T with T in squares (squareSize 1 by default);
// T = (-4, 0, 0) squares of 25 mm puts the right camera 100 mm along left's x.
TEST(Import, OpenCvStereoCalibFilesWithTInSquares) {
  test::TempDir dir;
  test::WriteText(dir / "intrinsics.yml",
                  "%YAML:1.0\nM1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 530., 0., 320., 0., 531., 240., 0., 0., 1. ]\n"
                  "D1: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ -0.2, 0.05, 0.001, -0.002, 0. ]\n"
                  "M2: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 532., 0., 322., 0., 533., 242., 0., 0., 1. ]\n"
                  "D2: !!opencv-matrix\n   rows: 1\n   cols: 8\n   dt: d\n   data: [ -0.21, 0.06, 0.001, -0.002, 0.01, 0., 0., 0. ]\n");
  test::WriteText(dir / "extrinsics.yml",
                  "%YAML:1.0\nR: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\n"
                  "T: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ -4., 0., 0. ]\n");
  ImportOptions o;
  o.width = 640, o.height = 480, o.t_unit_mm = 25;
  const RigCalibration c = Import("opencv", dir / "intrinsics.yml", o);
  EXPECT_EQ(c.cameras.at("right").model, CameraModelType::kPinhole);
  EXPECT_DOUBLE_EQ(c.cameras.at("right").Distortion()[4], 0.01);
  Eigen::Matrix4d want = Eigen::Matrix4d::Identity();
  want(0, 3) = 100;
  ExpectSameTransform(want, *c.T_left_right, "T_left_right");
}

// Bad files: each an error naming the file and the problem.
TEST(Import, BadFilesAreNamed) {
  test::TempDir dir;
  auto expect_error = [&](const std::string& format, const std::string& path, const std::string& words, ImportOptions o = {}) {
    try {
      Import(format, path, o);
      ADD_FAILURE() << format << " " << path << ": accepted";
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(path.substr(path.rfind('/') + 1)), std::string::npos) << m;
      EXPECT_NE(m.find(words), std::string::npos) << m;
    }
  };
  expect_error("kalibr", dir / "camchain.yaml", "missing");
  const std::string cam0 = "cam0:\n  camera_model: pinhole\n  distortion_coeffs: [0, 0, 0, 0]\n  distortion_model: radtan\n"
                           "  intrinsics: [500, 500, 320, 240]\n  resolution: [640, 480]\n";
  test::WriteText(dir / "omni.yaml", "cam0:\n  camera_model: omni\n  intrinsics: [1, 500, 500, 320, 240]\n");
  expect_error("kalibr", dir / "omni.yaml", "only pinhole");
  test::WriteText(dir / "three.yaml", "cam0:\n  camera_model: pinhole\n  intrinsics: [500, 500, 320]\n  resolution: [640, 480]\n");
  expect_error("kalibr", dir / "three.yaml", "needs 4 numbers");
  test::WriteText(dir / "rot.yaml", cam0 + "cam1:\n  T_cn_cnm1:\n  - [2, 0, 0, 0]\n  - [0, 1, 0, 0]\n  - [0, 0, 1, 0]\n  - [0, 0, 0, 1]\n" +
                                        cam0.substr(6));
  expect_error("kalibr", dir / "rot.yaml", "is not a rotation");
  test::WriteText(dir / "dup.yaml", cam0 + "  resolution: [64, 48]\n");
  expect_error("kalibr", dir / "dup.yaml", "given twice");
  test::WriteText(dir / "broken.yaml", "cam0: [unclosed\n");
  expect_error("kalibr", dir / "broken.yaml", "not valid YAML");
  test::WriteText(dir / "kind.yaml", "cam0:\n  camera_model: [pinhole]\n");
  expect_error("kalibr", dir / "kind.yaml", "wrong kind");
  test::WriteText(dir / "big.yaml", "cam0:\n  camera_model: pinhole\n  distortion_model: none\n  intrinsics: [500, 500, 320, 240]\n  resolution: [99999999999, 480]\n");
  expect_error("kalibr", dir / "big.yaml", "resolution");
  expect_error("ros", dir / "left.yaml", "missing");
  test::WriteText(dir / "left.yaml", "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n"
                                         "distortion_model: fov\ndistortion_coefficients:\n  rows: 1\n  cols: 1\n  data: [0.9]\n");
  expect_error("ros", dir / "left.yaml", "distortion_model 'fov'");
  expect_error("opencv", dir / "intrinsics.yml", "--width", {});
}

// Herrera et al.'s toolbox file of the shared Kinect v1 capture, against the values its README gives
// (read off the file by hand) and the toolbox's conventions: X_colour = dR X_depth + dt in metres,
// z = 1 / (dc[1] (d + dc_beta exp(dc_alpha[0] - dc_alpha[1] d)) + dc[0]) m.
TEST(Import, HerreraToolboxFileOfTheSharedKinect) {
  const std::string dir = test::SharedDataPath("kinect-v1-xw1120");
  std::vector<std::string> notes;
  const RigCalibration c = ImportCalibration(*FindImportFormat("herrera"), dir, {}, &notes);
  EXPECT_TRUE(notes.empty());  // dkc is zero: nothing refitted
  // The file stores float32 matrices (dt: f): the values hold to its 7 significant digits.
  const Camera& left = c.cameras.at("left");
  EXPECT_EQ(left.width, 640);
  EXPECT_EQ(left.height, 480);
  EXPECT_NEAR(left.fx(), 521.434591, 1e-4);
  EXPECT_NEAR(left.fy(), 520.573960, 1e-4);
  EXPECT_NEAR(left.cx(), 318.925258, 1e-4);
  EXPECT_NEAR(left.cy(), 257.639992, 1e-4);
  EXPECT_NEAR(left.params[4], 0.272374, 1e-7);   // k1
  EXPECT_NEAR(left.params[8], 0.904713, 1e-7);   // k3, Bouguet's fifth
  const Camera& ir = c.cameras.at("ir");
  EXPECT_NEAR(ir.fx(), 582.430486, 1e-4);
  EXPECT_NEAR(ir.cy(), 233.137497, 1e-4);
  const Eigen::Matrix4d& T = *c.T_left_ir;
  EXPECT_NEAR(T(0, 3), -35.377, 1e-5);
  EXPECT_NEAR(T(1, 3), 1.933, 1e-5);
  EXPECT_NEAR(T(2, 3), -3.101, 1e-5);
  EXPECT_NEAR(T(0, 1), -0.008984, 1e-8);  // dR as written, not its transpose (0.009096)
  ASSERT_TRUE(c.depth.has_value());
  EXPECT_EQ(c.depth->model, "herrera");
  EXPECT_EQ(c.depth->measurement.invalid, 2047);
  // A raw disparity through rigcal's correction against the toolbox's formula written out here.
  const double c0 = 2.389232, c1 = -0.002182, a0 = 1.417245, a1 = 0.002510;
  cv::Mat1w raw(480, 640, uint16_t(2047));
  raw(100, 200) = 700;
  raw(400, 600) = 450;
  const cv::Mat1f z = CorrectedDepthMm(*c.depth, raw);
  for (const auto& [v, u] : {std::make_pair(100, 200), std::make_pair(400, 600)}) {
    const double d = raw(v, u), beta = c.depth->distortion_map(v, u);
    EXPECT_NEAR(z(v, u), 1000.0 / (c1 * (d + beta * std::exp(a0 - a1 * d)) + c0), 0.01) << u << " " << v;
  }
  EXPECT_EQ(z(0, 0), 0.0f);  // 2047: no measurement
}

TEST(Import, HerreraFileMissingAKeyIsNamed) {
  test::TempDir dir;
  test::WriteText(dir / "calib.yml", "%YAML:1.0\nrK1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
                                     "   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n");
  try {
    ImportCalibration(*FindImportFormat("herrera"), dir.path(), {}, nullptr);
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("calib.yml"), std::string::npos) << m;
    EXPECT_NE(m.find("'rkc1' is missing"), std::string::npos) << m;
  }
}

// The toolbox's depth camera maps a pixel to its ray by distorting K^-1 p; refitted as OpenCV
// coefficients, projecting each ray gives its pixel back. To first order the inverse of a small
// radial k1 is -k1 (x (1 + k r^2) (1 - k r^2) = x + O(k^2)).
TEST(Import, HerreraDepthDistortionIsRefittedTheOpenCvWay) {
  const Camera ir = Camera::Make(CameraModelType::kPinhole, 640, 480, 580, 580, 320, 240, {0, 0, 0, 0, 0});
  const DistortionRefit fit = RefitInverseDistortion(ir, {0.02, 0.0, 0.0, 0.0, 0.0});
  EXPECT_LT(fit.rms_px, 0.01);
  EXPECT_LT(fit.max_px, 0.05);
  EXPECT_NEAR(fit.camera.params[4], -0.02, 0.002);
  for (int i : {6, 7}) EXPECT_NEAR(fit.camera.params[i], 0.0, 1e-6);  // no tangential part from a radial one
  // A pixel's toolbox ray, projected through the refit, lands on the pixel.
  const Eigen::Vector2d px(600.0, 50.0);
  const double xn = (px.x() - 320) / 580, yn = (px.y() - 240) / 580, r2 = xn * xn + yn * yn;
  Eigen::Vector2d back;
  ASSERT_TRUE(fit.camera.Project(Eigen::Vector3d(xn * (1 + 0.02 * r2), yn * (1 + 0.02 * r2), 1.0), &back));
  EXPECT_LT((back - px).norm(), 0.05);
}

// kinect2_calibration's four files as it writes them (cv::FileStorage), made here: X_colour = R X_ir
// + T in metres, depthShift added to the raw depth in mm, Kinect v2 sizes.
TEST(Import, IaiKinect2FilesAsKinect2CalibrationWritesThem) {
  test::TempDir dir;
  const cv::Mat Kc = (cv::Mat_<double>(3, 3) << 1060.5, 0, 955.2, 0, 1061.2, 540.7, 0, 0, 1);
  const cv::Mat Ki = (cv::Mat_<double>(3, 3) << 365.1, 0, 256.9, 0, 365.3, 207.2, 0, 0, 1);
  const cv::Mat Dc = (cv::Mat_<double>(1, 5) << 0.05, -0.07, 0.001, -0.002, 0.01), Di = (cv::Mat_<double>(1, 5) << 0.09, -0.27, 0, 0, 0.09);
  const Eigen::Matrix3d R = RotationFromAxisAngle(Eigen::Vector3d(0.002, -0.004, 0.001));
  cv::Mat Rm(3, 3, CV_64F), T = (cv::Mat_<double>(3, 1) << -0.0521, 0.0003, 0.0011);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Rm.at<double>(r, c) = R(r, c);
  {
    cv::FileStorage f(dir / "calib_color.yaml", cv::FileStorage::WRITE);
    f << "cameraMatrix" << Kc << "distortionCoefficients" << Dc << "rotation" << cv::Mat::eye(3, 3, CV_64F) << "projection" << cv::Mat::eye(4, 4, CV_64F);
  }
  {
    cv::FileStorage f(dir / "calib_ir.yaml", cv::FileStorage::WRITE);
    f << "cameraMatrix" << Ki << "distortionCoefficients" << Di << "rotation" << cv::Mat::eye(3, 3, CV_64F) << "projection" << cv::Mat::eye(4, 4, CV_64F);
  }
  {
    cv::FileStorage f(dir / "calib_pose.yaml", cv::FileStorage::WRITE);
    f << "rotation" << Rm << "translation" << T << "essential" << cv::Mat::eye(3, 3, CV_64F) << "fundamental" << cv::Mat::eye(3, 3, CV_64F);
  }
  {
    cv::FileStorage f(dir / "calib_depth.yaml", cv::FileStorage::WRITE);
    f << "depthShift" << -24.3;
  }
  std::vector<std::string> notes;
  const RigCalibration c = ImportCalibration(*FindImportFormat("iai_kinect2"), dir.path(), {}, &notes);
  EXPECT_EQ(c.cameras.at("left").width, 1920);
  EXPECT_EQ(c.cameras.at("ir").height, 424);
  EXPECT_DOUBLE_EQ(c.cameras.at("left").fx(), 1060.5);
  EXPECT_DOUBLE_EQ(c.cameras.at("ir").cy(), 207.2);
  EXPECT_DOUBLE_EQ(c.cameras.at("ir").params[4], 0.09);
  // X_colour = R X_ir + T: an ir point 1 m ahead lands in left where R and T (in mm) put it.
  const Eigen::Vector3d p_ir(0.1, -0.2, 1000.0), p_left = R * p_ir + Eigen::Vector3d(-52.1, 0.3, 1.1);
  EXPECT_LT((ApplyTransform(*c.T_left_ir, p_ir) - p_left).norm(), 1e-9);
  ASSERT_TRUE(c.depth.has_value());
  cv::Mat1w raw(424, 512, uint16_t(0));
  raw(200, 250) = 1500;
  const cv::Mat1f z = CorrectedDepthMm(*c.depth, raw);
  EXPECT_NEAR(z(200, 250), 1500 - 24.3, 1e-3);  // depthShift added
  EXPECT_EQ(z(0, 0), 0.0f);
  std::filesystem::remove(dir / "calib_pose.yaml");
  try {
    ImportCalibration(*FindImportFormat("iai_kinect2"), dir.path(), {}, &notes);
    ADD_FAILURE() << "accepted without calib_pose.yaml";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("calib_pose.yaml"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rigcal
