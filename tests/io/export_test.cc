// Export formats (io/export_format.h), each read back by its consumer's own parser where Debian ships
// one (ROS's camera_calibration_parsers, Python's yaml + cv2 for Kalibr's camchain, json) or by
// cv::FileStorage (OpenCV's stereo_calib.cpp files), and checked against rigcal's own projection and
// transforms: the conventions (directions, units) are what these tests pin.
#include "io/export_format.h"

#include <cmath>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "io/calibration_file.h"
#include "io/error.h"
#include "io/import_format.h"
#include "io/rectification.h"
#include "io/scenario.h"
#include "residuals/rigid.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

// The default scenario's true rig (fisheye stereo + pinhole ir), with the ir camera's k3 at 0 so that
// Kalibr's radtan carries it exactly.
RigCalibration Rig() {
  const Scenario sc = ReadScenario(test::ScenarioPath("default"));
  RigCalibration c = sc.rig;
  c.depth->distortion_map = MakeDepthPattern(sc.depth.pattern, c.cameras.at("ir").width, c.cameras.at("ir").height);
  std::vector<double> d = c.cameras.at("ir").Distortion();
  d[4] = 0;
  const Camera& ir = c.cameras.at("ir");
  c.cameras["ir"] = Camera::Make(ir.model, ir.width, ir.height, ir.fx(), ir.fy(), ir.cx(), ir.cy(), d);
  return c;
}

// Writes the format's files with `rigcal export` and returns the folder.
std::string Export(const test::TempDir& dir, const RigCalibration& c, const std::string& format) {
  WriteCalibration(dir / "c.yaml", c);
  const auto r = test::Run(test::RigcalBinary() + " export " + (dir / "c.yaml") + " --format " + format + " --out " + (dir / format));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return dir / format;
}

std::vector<double> Numbers(const std::string& text) {
  std::istringstream s(text);
  std::vector<double> v;
  for (double x; s >> x;) v.push_back(x);
  return v;
}

// Python with the system's packages (the consumers' parsers are Debian packages).
test::CommandResult Python(const test::TempDir& dir, const std::string& script) {
  test::WriteText(dir / "check.py", script);
  return test::Run("/usr/bin/python3 " + (dir / "check.py"));
}

cv::Mat Read(const std::string& path, const std::string& key) {
  cv::FileStorage fs(path, cv::FileStorage::READ);
  cv::Mat m;
  fs[key] >> m;
  return m;
}

// stereo_calib.cpp's convention: X_right = R X_left + T, T in mm; M, D as rigcal's; R1..Q the rectification.
TEST(Export, OpenCvStereoCalibFiles) {
  test::TempDir dir;
  const RigCalibration c = Rig();
  const std::string out = Export(dir, c, "opencv");
  const cv::Mat R = Read(out + "/extrinsics.yml", "R"), T = Read(out + "/extrinsics.yml", "T");
  ASSERT_EQ(R.rows, 3);
  ASSERT_EQ(T.total(), 3u);
  const Eigen::Vector3d X(150., -80., 1200.);
  const Eigen::Vector3d want = ApplyTransform(c.CameraFromLeft("right"), X);
  for (int i = 0; i < 3; ++i) {
    double got = T.at<double>(i);
    for (int k = 0; k < 3; ++k) got += R.at<double>(i, k) * X(k);
    EXPECT_NEAR(got, want(i), 1e-9) << "row " << i;
  }
  EXPECT_NEAR(cv::norm(Read(out + "/intrinsics.yml", "M1"), CvCameraMatrix(c.cameras.at("left"))), 0, 1e-12);
  EXPECT_NEAR(cv::norm(Read(out + "/intrinsics.yml", "D2"), CvDistortion(c.cameras.at("right"))), 0, 1e-15);
  const Rectification rect = ComputeRectification(c);
  EXPECT_NEAR(cv::norm(Read(out + "/extrinsics.yml", "P2"), rect.P2), 0, 1e-9);
  EXPECT_NEAR(cv::norm(Read(out + "/extrinsics.yml", "Q"), rect.Q), 0, 1e-9);
}

// ROS: camera_calibration_parsers reads every file; equidistant for fisheye, plumb_bob for pinhole;
// the right P(0,3) = -fx' B with B in metres (hand-computed from T_left_right: B = |t| / 1000).
TEST(Export, RosCameraInfoReadByRosParser) {
  test::TempDir dir;
  const RigCalibration c = Rig();
  const std::string out = Export(dir, c, "ros");
  const auto r = Python(dir, "import sys\nfrom camera_calibration_parsers import readCalibration\n"
                             "for n in ['left', 'right', 'ir']:\n"
                             "    name, info = readCalibration('" + out + "/' + n + '.yaml')\n"
                             "    print(name, info.distortion_model, info.width, info.height, *info.K, *info.D, *info.R, *info.P)\n");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::istringstream lines(r.output);
  const double B_m = c.T_left_right->block<3, 1>(0, 3).norm() * 1e-3;
  for (const char* n : {"left", "right", "ir"}) {
    std::string line, name, model;
    ASSERT_TRUE(std::getline(lines, line)) << r.output;
    std::istringstream s(line);
    s >> name >> model;
    const Camera& cam = c.cameras.at(n);
    EXPECT_EQ(name, n);
    EXPECT_EQ(model, cam.model == CameraModelType::kFisheye ? "equidistant" : "plumb_bob") << n;
    std::string rest;
    std::getline(s, rest);
    const std::vector<double> v = Numbers(rest);
    const size_t nd = cam.Distortion().size();
    ASSERT_EQ(v.size(), 2 + 9 + nd + 9 + 12) << n << ": " << line;
    EXPECT_EQ(v[0], cam.width);
    EXPECT_EQ(v[1], cam.height);
    EXPECT_DOUBLE_EQ(v[2], cam.fx());
    EXPECT_DOUBLE_EQ(v[4], cam.cx());
    EXPECT_DOUBLE_EQ(v[6], cam.fy());
    for (size_t k = 0; k < nd; ++k) EXPECT_DOUBLE_EQ(v[11 + k], cam.Distortion()[k]) << n << " D" << k;
    const double* P = &v[11 + nd + 9];
    if (std::string(n) == "right") EXPECT_NEAR(P[3] / P[0], -B_m, 1e-12) << "P(0,3) = -fx' B, B in metres";
    else EXPECT_EQ(P[3], 0.0) << n;
  }
}

// Kalibr: Python reads camchain.yaml and projects a point given in cam0 (metres) into every camera
// through T_cn_cnm1 chained and cv2 (fisheye.projectPoints for equidistant, projectPoints for radtan);
// rigcal's own projection of the same point must agree to 1e-6 px.
TEST(Export, KalibrCamchainReprojectsAsRigcal) {
  test::TempDir dir;
  const RigCalibration c = Rig();
  const std::string out = Export(dir, c, "kalibr");
  const Eigen::Vector3d X(150., -80., 1200.);  // mm, in left
  const auto r = Python(
      dir, "import yaml, numpy as np, cv2\n"
           "chain = yaml.safe_load(open('" + out + "/camchain.yaml'))\n"
           "p = np.array([0.150, -0.080, 1.200, 1.0])\n"
           "for i in range(len(chain)):\n"
           "    cam = chain['cam%d' % i]\n"
           "    if i > 0: p = np.array(cam['T_cn_cnm1']) @ p\n"
           "    fu, fv, pu, pv = cam['intrinsics']\n"
           "    K = np.array([[fu, 0, pu], [0, fv, pv], [0, 0, 1.]])\n"
           "    d = np.array(cam['distortion_coeffs'], dtype=float)\n"
           "    if cam['distortion_model'] == 'equidistant':\n"
           "        uv, _ = cv2.fisheye.projectPoints(p[:3].reshape(1, 1, 3), np.zeros(3), np.zeros(3), K, d)\n"
           "    else:\n"
           "        uv, _ = cv2.projectPoints(p[:3].reshape(1, 3), np.zeros(3), np.zeros(3), K, d)\n"
           "    print(cam['rostopic'], '%.12f %.12f' % tuple(uv.reshape(2)))\n");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::istringstream lines(r.output);
  for (const char* n : {"left", "right", "ir"}) {
    std::string topic;
    double u = NAN, v = NAN;
    lines >> topic >> u >> v;
    EXPECT_EQ(topic, std::string("/") + n + "/image_raw");
    Eigen::Vector2d px;
    ASSERT_TRUE(c.cameras.at(n).Project(ApplyTransform(c.CameraFromLeft(n), X), &px));
    EXPECT_NEAR(u, px.x(), 1e-6) << n;
    EXPECT_NEAR(v, px.y(), 1e-6) << n;
  }
}

// A pinhole k3 Kalibr cannot carry is refitted into k1 k2 p1 p2, and said so with what is left. The
// round trip (export, then import --format kalibr) keeps the IR projection within 0.02 px RMS over
// the image; dropping k3 as before moved it by 0.15 px (computed here too, so the test shows what
// it would catch).
TEST(Export, KalibrRefitsWhatItCannotCarry) {
  test::TempDir dir;
  RigCalibration c = ReadScenario(test::ScenarioPath("default")).rig;
  const Camera ir = c.cameras.at("ir");
  ASSERT_NE(ir.Distortion()[4], 0.0);
  std::vector<std::string> notes;
  const auto files = FindExportFormat("kalibr")->Files(c, &notes);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("ir: k3 = "), std::string::npos) << notes[0];
  EXPECT_NE(notes[0].find("refitted"), std::string::npos) << notes[0];
  test::WriteText(dir / "camchain.yaml", files.at("camchain.yaml"));
  std::vector<std::string> import_notes;
  const RigCalibration back = ImportCalibration(*FindImportFormat("kalibr"), dir / "camchain.yaml", {}, &import_notes);
  const Camera& ir_back = back.cameras.at("ir");
  std::vector<double> dropped = ir.Distortion();
  dropped[4] = 0.0;
  const Camera ir_dropped = Camera::Make(CameraModelType::kPinhole, ir.width, ir.height, ir.fx(), ir.fy(), ir.cx(), ir.cy(), dropped);
  double sq = 0, sq_dropped = 0;
  int n = 0;
  for (int v = 0; v < ir.height; v += 8)
    for (int u = 0; u < ir.width; u += 8) {
      Eigen::Vector3d ray;
      ASSERT_TRUE(ir.Unproject(Eigen::Vector2d(u, v), &ray));
      Eigen::Vector2d p, q;
      ASSERT_TRUE(ir_back.Project(ray, &p));
      ASSERT_TRUE(ir_dropped.Project(ray, &q));
      sq += (p - Eigen::Vector2d(u, v)).squaredNorm(), sq_dropped += (q - Eigen::Vector2d(u, v)).squaredNorm(), ++n;
    }
  EXPECT_LT(std::sqrt(sq / n), 0.02);
  EXPECT_GT(std::sqrt(sq_dropped / n), 0.1);
}

// json: every number as in the calibration file (17 digits), transforms in rigcal's direction.
TEST(Export, JsonMatchesTheCalibration) {
  test::TempDir dir;
  const RigCalibration c = Rig();
  const std::string out = Export(dir, c, "json");
  const auto r = Python(dir, "import json\nj = json.load(open('" + out + "/calibration.json'))\n"
                             "print(j['cameras']['right']['fx_px'], j['cameras']['ir']['distortion'][1], j['T_left_ir_mm'][0][3], "
                             "j['depth']['shift_u_px'], len(j['depth']['D']), len(j['depth']['D'][0]))\n");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<double> v = Numbers(r.output);
  ASSERT_EQ(v.size(), 6u) << r.output;
  EXPECT_EQ(v[0], c.cameras.at("right").fx());
  EXPECT_EQ(v[1], c.cameras.at("ir").Distortion()[1]);
  EXPECT_EQ(v[2], (*c.T_left_ir)(0, 3));
  EXPECT_EQ(v[3], c.depth->shift_u_px);
  EXPECT_EQ(v[4], c.depth->distortion_map.rows);
  EXPECT_EQ(v[5], c.depth->distortion_map.cols);
}

// ORB-SLAM3 reads its settings with cv::FileStorage: so does this test. Stereo.T_c1_c2 maps right
// points into left, in metres; the RGB-D file is the rectified left camera with a depth factor of 1000.
TEST(Export, OrbSlam3SettingsReadByFileStorage) {
  test::TempDir dir;
  const RigCalibration c = Rig();
  const std::string out = Export(dir, c, "orbslam3");
  cv::FileStorage fs(out + "/stereo.yaml", cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  EXPECT_EQ(static_cast<std::string>(fs["Camera.type"]), "KannalaBrandt8");
  EXPECT_DOUBLE_EQ(static_cast<double>(fs["Camera2.fx"]), c.cameras.at("right").fx());
  EXPECT_DOUBLE_EQ(static_cast<double>(fs["Camera1.k4"]), c.cameras.at("left").Distortion()[3]);
  cv::Mat T;
  fs["Stereo.T_c1_c2"] >> T;
  ASSERT_EQ(T.rows, 4);
  const Eigen::Vector3d X_right(-40., 25., 900.);  // mm
  const Eigen::Vector3d want = ApplyTransform(*c.T_left_right, X_right) * 1e-3;
  for (int i = 0; i < 3; ++i) {
    double got = T.at<double>(i, 3);
    for (int k = 0; k < 3; ++k) got += T.at<double>(i, k) * X_right(k) * 1e-3;
    EXPECT_NEAR(got, want(i), 1e-12) << "row " << i;
  }
  cv::FileStorage rgbd(out + "/rgbd.yaml", cv::FileStorage::READ);
  ASSERT_TRUE(rgbd.isOpened());
  EXPECT_EQ(static_cast<double>(rgbd["RGBD.DepthMapFactor"]), 1000.0);
  EXPECT_DOUBLE_EQ(static_cast<double>(rgbd["Camera1.fx"]), ComputeRectification(c).P1.at<double>(0, 0));
}

TEST(Export, UnknownFormatAndMissingCamerasAreErrors) {
  test::TempDir dir;
  RigCalibration c = Rig();
  WriteCalibration(dir / "c.yaml", c);
  auto r = test::Run(test::RigcalBinary() + " export " + (dir / "c.yaml") + " --format nope --out " + (dir / "x"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--format must be one of opencv, ros, kalibr, orbslam3, json"), std::string::npos) << r.output;
  c.cameras.erase("right");
  c.T_left_right.reset();
  EXPECT_THROW(FindExportFormat("opencv")->Files(c, nullptr), Error);
}

}  // namespace
}  // namespace rigcal
