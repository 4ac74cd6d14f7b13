#include "io/calibration_file.h"

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "io/error.h"
#include "residuals/rigid.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

RigCalibration FullRig() {
  RigCalibration c;
  c.cameras["left"] = Camera::Make(CameraModelType::kFisheye, 1280, 800, 420.5, 421.25, 640.1, 399.9, {0.02, -0.01, 0.004, -0.0007});
  c.cameras["right"] = Camera::Make(CameraModelType::kFisheye, 1280, 800, 419.5, 420.75, 638.2, 401.3, {0.021, -0.011, 0.0039, -0.0006});
  c.cameras["ir"] = Camera::Make(CameraModelType::kPinhole, 640, 480, 572.0, 573.5, 318.2, 241.9, {-0.12, 0.21, 0.0012, -0.0008, -0.09});
  c.T_left_right = MakeTransform(RotationFromAxisAngle(Eigen::Vector3d(0.002, -0.01, 0.001)), Eigen::Vector3d(60.1, -0.2, 0.4));
  c.T_left_ir = MakeTransform(RotationFromAxisAngle(Eigen::Vector3d(-0.01, 0.02, 0.005)), Eigen::Vector3d(30.0, -25.0, -5.0));
  DepthCalibration d;
  d.shift_u_px = 3.1;
  d.shift_v_px = -0.05;
  d.params = {0.4, 5e-4, 1.3e-6};
  d.distortion_map = cv::Mat1f(48, 64);
  cv::randu(d.distortion_map, -1.0f, 1.0f);
  d.measurement.unit_mm = 0.5;
  c.depth = d;
  c.uncertainty["left"] = {{"fx", "fy"}, {0.05, 0.06}, true, ""};
  c.uncertainty["depth"] = {{"shift_u", "shift_v"}, {0.01, 0.4}, false, "no tilted boards"};
  c.provenance["tool"] = "rigcal test";
  CovarianceMatrix cov;
  cov.names = {"left.fx", "left.fy", "T_ir_left.tx"};
  cov.matrix = (Eigen::Matrix3d() << 0.0025, 1e-4, -2e-5, 1e-4, 0.0036, 3e-6, -2e-5, 3e-6, 0.01).finished();
  cov.note = "test";
  c.covariance = cov;
  return c;
}

TEST(CalibrationFile, RoundTripKeepsEveryValue) {
  test::TempDir dir;
  const RigCalibration c = FullRig();
  WriteCalibration(dir / "calib.yaml", c);
  const RigCalibration r = ReadCalibration(dir / "calib.yaml");
  ASSERT_EQ(r.cameras.size(), 3u);
  for (const auto& [name, cam] : c.cameras) {
    const Camera& rc = r.cameras.at(name);
    EXPECT_EQ(rc.model, cam.model);
    EXPECT_EQ(rc.width, cam.width);
    EXPECT_EQ(rc.height, cam.height);
    ASSERT_EQ(rc.params.size(), cam.params.size());
    for (size_t i = 0; i < cam.params.size(); ++i) EXPECT_DOUBLE_EQ(rc.params[i], cam.params[i]) << name << " " << i;
  }
  EXPECT_LT((*r.T_left_right - *c.T_left_right).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((*r.T_left_ir - *c.T_left_ir).cwiseAbs().maxCoeff(), 1e-15);
  ASSERT_TRUE(r.depth);
  EXPECT_DOUBLE_EQ(r.depth->shift_u_px, 3.1);
  EXPECT_DOUBLE_EQ(r.depth->shift_v_px, -0.05);
  EXPECT_EQ(r.depth->model, "polynomial");
  ASSERT_EQ(r.depth->params.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(r.depth->params[i], c.depth->params[i]) << "W" << i;
  EXPECT_DOUBLE_EQ(r.depth->measurement.unit_mm, 0.5);
  EXPECT_EQ(r.depth->measurement.encoding, DepthEncoding::kDepthMm);
  ASSERT_TRUE(r.covariance);
  EXPECT_EQ(r.covariance->names, c.covariance->names);
  EXPECT_EQ((r.covariance->matrix - c.covariance->matrix).cwiseAbs().maxCoeff(), 0.0);
  ASSERT_EQ(r.depth->distortion_map.size(), c.depth->distortion_map.size());
  EXPECT_EQ(cv::norm(r.depth->distortion_map, c.depth->distortion_map, cv::NORM_INF), 0.0);
  EXPECT_FALSE(r.uncertainty.at("depth").determined);
  EXPECT_DOUBLE_EQ(r.uncertainty.at("left").stddev[1], 0.06);
  EXPECT_EQ(r.provenance.at("tool"), "rigcal test");
}

// A joint run that holds nothing (--hold_undetermined=false) writes NaN rows and columns for what the
// data leave free (docs/conventions.md); its own reader refused such a file ("has non-finite values").
TEST(CalibrationFile, UndeterminedCovarianceRowsAreReadBack) {
  test::TempDir dir;
  RigCalibration c = FullRig();
  c.covariance->matrix.row(2).setConstant(NAN);
  c.covariance->matrix.col(2).setConstant(NAN);
  WriteCalibration(dir / "calib.yaml", c);
  const RigCalibration r = ReadCalibration(dir / "calib.yaml");
  ASSERT_TRUE(r.covariance);
  EXPECT_TRUE(std::isnan(r.covariance->matrix(2, 0)));
  EXPECT_TRUE(std::isnan(r.covariance->matrix(1, 2)));
  EXPECT_DOUBLE_EQ(r.covariance->matrix(1, 1), 0.0036);
  // An infinity is still refused, and NaN where it has no meaning (a camera matrix).
  c.covariance->matrix(0, 0) = INFINITY;
  WriteCalibration(dir / "inf.yaml", c);
  EXPECT_THROW(ReadCalibration(dir / "inf.yaml"), Error);
  c = FullRig();
  c.cameras.at("left").params[0] = NAN;
  try {
    WriteCalibration(dir / "nan.yaml", c);
    EXPECT_THROW(ReadCalibration(dir / "nan.yaml"), Error);
  } catch (const Error&) {  // refused already when written: as good
  }
}

TEST(CalibrationFile, ReadableByPythonCv2FileStorageAlone) {
  const std::string python = "/usr/bin/python3";
  // scripts/setup.sh --tests installs python3-opencv: without it the machine is broken, and this test fails.
  ASSERT_EQ(test::Run(python + " -c 'import cv2'").exit_code, 0) << "python3-opencv is missing (scripts/setup.sh --tests installs it)";
  test::TempDir dir;
  WriteCalibration(dir / "calib.yaml", FullRig());
  const std::string script =
      "import cv2, sys\n"
      "fs = cv2.FileStorage(sys.argv[1], cv2.FILE_STORAGE_READ)\n"
      "K = fs.getNode('left').getNode('camera_matrix').mat()\n"
      "T = fs.getNode('T_left_right').mat()\n"
      "D = fs.getNode('depth').getNode('distortion_map').mat()\n"
      "print(K[0,0], T[0,3], D.shape[0], D.shape[1], fs.getNode('depth').getNode('shift_u').real())\n";
  test::WriteText(dir / "read.py", script);
  const auto r = test::Run(python + " " + (dir / "read.py") + " " + (dir / "calib.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output, "420.5 60.1 48 64 3.1\n");
}

TEST(CalibrationFile, AcceptsUnknownKeysAndPinholeOnlyRigs) {
  test::TempDir dir;
  RigCalibration c;
  c.cameras["left"] = Camera::Make(CameraModelType::kPinhole, 640, 480, 500, 500, 320, 240, {0.1, 0, 0, 0, 0});
  c.cameras["right"] = c.cameras["left"];
  c.T_left_right = MakeTransform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-100, 0, 0));
  WriteCalibration(dir / "c.yaml", c, [](cv::FileStorage& fs) { fs << "board_stems" << "[" << "000" << "]"; });
  const RigCalibration r = ReadCalibration(dir / "c.yaml");
  EXPECT_FALSE(r.Has("ir"));
  EXPECT_FALSE(r.depth);
  EXPECT_EQ(r.cameras.at("right").model, CameraModelType::kPinhole);
}

void ExpectReadError(const std::string& text, const std::string& fragment) {
  test::TempDir dir;
  test::WriteText(dir / "bad.yaml", text);
  try {
    ReadCalibration(dir / "bad.yaml");
    FAIL() << "no error for: " << fragment;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

const char* const kLeftOnly =
    "%YAML:1.0\n---\nleft:\n  model: fisheye\n  image_width: 1280\n  image_height: 800\n"
    "  camera_matrix: !!opencv-matrix\n    rows: 3\n    cols: 3\n    dt: d\n    data: [ 400., 0., 640., 0., 400., 400., 0., 0., 1. ]\n"
    "  distortion_coefficients: !!opencv-matrix\n    rows: 1\n    cols: 4\n    dt: d\n    data: [ 0., 0., 0., 0. ]\n";

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  s.replace(s.find(from), from.size(), to);
  return s;
}

TEST(CalibrationFile, RejectsMalformedFilesWithTheKeyNamed) {
  test::TempDir dir;
  test::WriteText(dir / "ok.yaml", kLeftOnly);
  EXPECT_EQ(ReadCalibration(dir / "ok.yaml").cameras.size(), 1u);
  const std::string T =
      "  \nT_left_right: !!opencv-matrix\n  rows: 4\n  cols: 4\n  dt: d\n  data: [ 1., 0., 0., 60., 0., 2., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1. ]\n";
  ExpectReadError(Replace(kLeftOnly, "model: fisheye", "model: omni"), "'left.model' is 'omni'");
  ExpectReadError(Replace(kLeftOnly, "cols: 4\n    dt: d\n    data: [ 0., 0., 0., 0. ]", "cols: 5\n    dt: d\n    data: [ 0., 0., 0., 0., 0. ]"),
                  "has 5 values, the fisheye model has 4");
  ExpectReadError(Replace(kLeftOnly, "rows: 3\n    cols: 3", "rows: 1\n    cols: 9"), "not 3x3");
  ExpectReadError(Replace(kLeftOnly, "  image_height: 800\n", ""), "image_width or image_height");
  // Implausible values that made empty or grey outputs, and sizes that would exhaust memory.
  ExpectReadError(Replace(kLeftOnly, "data: [ 400., 0.", "data: [ 1e-300, 0."), "focal lengths must be in [1, 1e6] px");
  ExpectReadError(Replace(kLeftOnly, "data: [ 0., 0., 0., 0. ]", "data: [ 1e6, 0., 0., 0. ]"), "within +-1000");
  ExpectReadError(Replace(kLeftOnly, "image_width: 1280", "image_width: 1000000000"), "'left.image_width' is 1e+09: expected a whole number in [1, 20000]");
  ExpectReadError(Replace(kLeftOnly, "image_width: 1280", "image_width: 0"), "'left.image_width' is 0");
  ExpectReadError(std::string(kLeftOnly) + "right:\n" + std::string(kLeftOnly).substr(std::string(kLeftOnly).find("  model")),
                  "T_left_right must be given");
  ExpectReadError(std::string(kLeftOnly) + T, "rotation part is not orthonormal");
  // A stereo pair without a baseline (T_left_right = identity) gave a Q of Inf and NaN downstream.
  const std::string right = "right:\n" + std::string(kLeftOnly).substr(std::string(kLeftOnly).find("  model"));
  const std::string identity =
      "T_left_right: !!opencv-matrix\n  rows: 4\n  cols: 4\n  dt: d\n  data: [ 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1. ]\n";
  ExpectReadError(std::string(kLeftOnly) + right + identity, "no baseline");
  ExpectReadError(std::string(kLeftOnly) + "depth: { shift_u: 3., shift_v: 0., unit_mm: 1., W: [1, 2, 3] }\n", "depth");
  const std::string ir =
      "ir:\n  model: pinhole\n  image_width: 640\n  image_height: 480\n"
      "  camera_matrix: !!opencv-matrix\n    rows: 3\n    cols: 3\n    dt: d\n    data: [ 570., 0., 320., 0., 570., 240., 0., 0., 1. ]\n"
      "  distortion_coefficients: !!opencv-matrix\n    rows: 1\n    cols: 5\n    dt: d\n    data: [ 0., 0., 0., 0., 0. ]\n"
      "T_left_ir: !!opencv-matrix\n  rows: 4\n  cols: 4\n  dt: d\n  data: [ 1., 0., 0., 25., 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1. ]\n";
  const std::string rig = std::string(kLeftOnly) + ir;
  const std::string W = "W: !!opencv-matrix\n    rows: 1\n    cols: 3\n    dt: d\n    data: [ 0., 1e-3, 0. ]\n";
  test::WriteText(dir / "depth.yaml", rig + "depth:\n  shift_u: 3.\n  shift_v: 0.\n  unit_mm: 1.\n  " + W);
  EXPECT_EQ(ReadCalibration(dir / "depth.yaml").depth->model, "polynomial");  // a file without depth.model
  ExpectReadError(rig + "depth:\n  model: spline\n  shift_u: 3.\n  shift_v: 0.\n  unit_mm: 1.\n  " + W, "'depth.model' is 'spline'");
  ExpectReadError(rig + "depth:\n  encoding: tof\n  shift_u: 3.\n  shift_v: 0.\n  unit_mm: 1.\n  " + W, "'depth.encoding' is 'tof'");
  ExpectReadError(rig + "depth:\n  encoding: kinect_disparity\n  shift_u: 3.\n  shift_v: 0.\n  unit_mm: 1.\n  " + W, "'depth.c0'");
  ExpectReadError(rig + "depth:\n  shift_u: 3.\n  shift_v: .nan\n  unit_mm: 1.\n  " + W, "shift_v");
  ExpectReadError(rig + "depth:\n  shift_u: 1e9\n  shift_v: 0.\n  unit_mm: 1.\n  " + W, "the depth shift must be finite and within +-1000 px");
  ExpectReadError("%YAML:1.0\n---\nleft: [ 1, 2 ]\n", "'left' is not a map");
  ExpectReadError("this is not yaml {{{ [", "bad.yaml");
  try {
    ReadCalibration(dir / "missing.yaml");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.yaml"), std::string::npos);
  }
}

TEST(CalibrationFile, WritesWholeOrNotAtAll) {
  test::TempDir dir;
  RigCalibration bad = FullRig();
  bad.T_left_ir.reset();  // inconsistent: ir without T_left_ir
  EXPECT_THROW(WriteCalibration(dir / "c.yaml", bad), Error);
  EXPECT_FALSE(std::filesystem::exists(dir / "c.yaml"));
  EXPECT_THROW(WriteCalibration(dir / "no/such/dir/c.yaml", FullRig()), Error);
  // Overwriting replaces the old file whole; no temporary file is left behind.
  WriteCalibration(dir / "c.yaml", FullRig());
  WriteCalibration(dir / "c.yaml", FullRig());
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

TEST(CalibrationFile, DescribeUsesHumanUnits) {
  const std::string text = DescribeCalibration(FullRig());
  EXPECT_NE(text.find("fx 420.5000 +- 0.05 px"), std::string::npos) << text;
  EXPECT_NE(text.find("|t| = 60.1"), std::string::npos) << text;
  EXPECT_NE(text.find("shift [px]: u 3.1000"), std::string::npos) << text;
  EXPECT_NE(text.find("warning: depth is not determined by the data: no tilted boards"), std::string::npos) << text;
}

}  // namespace
}  // namespace rigcal
