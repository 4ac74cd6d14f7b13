// Import formats (io/import_format.h): every format round-trips rigcal's own export (export, import:
// the same numbers to 1e-9), and reads files written the way the other program writes them, with the
// directions and units checked against values computed by hand from each format's convention.
#include "io/import_format.h"

#include <cmath>

#include <gtest/gtest.h>

#include "io/calibration_file.h"
#include "io/error.h"
#include "io/scenario.h"
#include "residuals/rigid.h"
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

}  // namespace
}  // namespace rigcal
