// Real-capture inputs: the PGM reader on bytes written here, the Herrera and iai_kinect2 capture
// folders turned into datasets (the shared Kinect v1 capture, and a folder made here), and the
// numbering of a 180-degree-symmetric board brought to agree across cameras by geometry.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "io/board_numbering.h"
#include "io/capture_format.h"
#include "io/dataset.h"
#include "io/error.h"
#include "io/pgm.h"
#include "residuals/rigid.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace rigcal {
namespace {

void WritePgm(const std::string& path, int w, int h, int maxval, const std::vector<uint16_t>& v, bool little_endian) {
  std::ofstream f(path, std::ios::binary);
  f << "P5\n# a comment\n" << w << " " << h << "\n" << maxval << "\n";
  for (uint16_t x : v) {
    const unsigned char hi = x >> 8, lo = x & 0xff;
    if (maxval < 256) f.put(static_cast<char>(lo));
    else if (little_endian) f.put(static_cast<char>(lo)), f.put(static_cast<char>(hi));
    else f.put(static_cast<char>(hi)), f.put(static_cast<char>(lo));
  }
}

TEST(Pgm, SixteenBitBigEndianAndItsBadCousins) {
  test::TempDir dir;
  WritePgm(dir / "ok.pgm", 3, 2, 2047, {0, 700, 2047, 1, 256, 1024}, false);
  const cv::Mat1w m = ReadPgm16(dir / "ok.pgm");
  ASSERT_EQ(m.size(), cv::Size(3, 2));
  EXPECT_EQ(m(0, 1), 700);
  EXPECT_EQ(m(0, 2), 2047);
  EXPECT_EQ(m(1, 1), 256);
  WritePgm(dir / "le.pgm", 3, 2, 2047, {0, 700, 2047, 1, 256, 1024}, true);
  std::string e = test::ErrorOf([&] { ReadPgm16(dir / "le.pgm"); });
  EXPECT_NE(e.find("le.pgm"), std::string::npos) << e;
  EXPECT_NE(e.find("little-endian"), std::string::npos) << e;
  WritePgm(dir / "eight.pgm", 3, 2, 255, {0, 7, 200, 1, 25, 100}, false);
  e = test::ErrorOf([&] { ReadPgm16(dir / "eight.pgm"); });
  EXPECT_NE(e.find("8-bit PGM"), std::string::npos) << e;
  test::WriteText(dir / "short.pgm", "P5\n3 2\n2047\n\x01\x02");
  e = test::ErrorOf([&] { ReadPgm16(dir / "short.pgm"); });
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  test::WriteText(dir / "p2.pgm", "P2\n3 2\n2047\n1 2 3 4 5 6\n");
  e = test::ErrorOf([&] { ReadPgm16(dir / "p2.pgm"); });
  EXPECT_NE(e.find("P5"), std::string::npos) << e;
}

// The shared capture, two board frames and the walls: what the dataset must hold, value by value.
TEST(Capture, HerreraFolderOfTheSharedKinect) {
  const std::string capture = test::SharedDataPath("kinect-v1-xw1120");
  test::TempDir dir;
  CaptureOptions o;
  o.board.cols = 10, o.board.rows = 7, o.board.square_mm = 40;
  o.stems = {"0000", "0002"};
  std::vector<std::string> notes;
  FindCaptureFormat("herrera")->Convert(capture, dir / "ds", o, &notes);
  const Dataset ds = LoadDataset(dir / "ds");
  EXPECT_EQ(ds.spec.board.cols, 10);
  EXPECT_EQ(ds.spec.depth.encoding, DepthEncoding::kKinectDisparity);
  EXPECT_EQ(ds.spec.depth.invalid, 2047);
  ASSERT_TRUE(ds.Sensor("left"));
  EXPECT_EQ(ds.Sensor("left")->files.size(), 2u);
  EXPECT_EQ(ds.Sensor("depth")->files.size(), 2u);
  EXPECT_EQ(ds.Sensor("wall")->files.size(), 5u);  // 0015-0019
  EXPECT_EQ(ds.spec.cameras.at("ir").width, 640);
  EXPECT_FALSE(ds.Sensor("ir"));  // a depth-only sensor
  // The disparity as the PGM holds it, the dead columns marked.
  const cv::Mat1w raw = ReadPgm16(capture + "/0002-d.pgm"), conv = ReadDepthMap(ds.Sensor("depth")->files.at("0002"));
  long differ = 0;
  for (int v = 0; v < raw.rows; ++v)
    for (int u = 0; u < raw.cols - 8; ++u) differ += raw(v, u) != conv(v, u);
  EXPECT_EQ(differ, 0);
  for (int v = 0; v < raw.rows; ++v) EXPECT_EQ(conv(v, raw.cols - 1), 2047);
  // The colour image byte for byte.
  EXPECT_EQ(test::ReadText(capture + "/0000-c1.jpg"), test::ReadText(ds.Sensor("left")->files.at("0000")));
}

TEST(Capture, HerreraBadFoldersAreNamed) {
  const std::string capture = test::SharedDataPath("kinect-v1-xw1120");
  test::TempDir dir;
  CaptureOptions o;
  o.board.cols = 9, o.board.rows = 6, o.board.square_mm = 40;  // the capture's board is 10x7
  o.stems = {"0000", "0002"};
  std::vector<std::string> notes;
  std::string e = test::ErrorOf([&] { FindCaptureFormat("herrera")->Convert(capture, dir / "ds", o, &notes); });
  EXPECT_NE(e.find("no colour image shows a 9x6 chessboard"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(dir / "ds"));  // nothing half-written
  fs::create_directory(dir / "colour_only");
  fs::copy_file(capture + "/0000-c1.jpg", dir / "colour_only/0000-c1.jpg");
  o.board.cols = 10, o.board.rows = 7;
  e = test::ErrorOf([&] { FindCaptureFormat("herrera")->Convert(dir / "colour_only", dir / "ds2", o, &notes); });
  EXPECT_NE(e.find("no disparity map"), std::string::npos) << e;
  e = test::ErrorOf([&] { FindCaptureFormat("herrera")->Convert(capture, capture, o, &notes); });
  EXPECT_NE(e.find("exists already"), std::string::npos) << e;
}

// A folder as kinect2_calibration records it, written here: sync frames become sNNNN with all three
// images, colour-only cNNNN; the grey IR and the tool's corner files are not taken.
TEST(Capture, IaiKinect2Recording) {
  test::TempDir dir;
  fs::create_directory(dir / "rec");
  const cv::Mat1b colour(108, 192, uchar(100));
  const cv::Mat1w ir(42, 51, uint16_t(4000)), depth(42, 51, uint16_t(1200));
  for (const char* n : {"0000_sync", "0001_sync"}) {
    cv::imwrite(dir / ("rec/" + std::string(n) + "_color.png"), colour);
    cv::imwrite(dir / ("rec/" + std::string(n) + "_ir.png"), ir);
    cv::imwrite(dir / ("rec/" + std::string(n) + "_grey_ir.png"), colour);
    cv::imwrite(dir / ("rec/" + std::string(n) + "_depth.png"), depth);
    test::WriteText(dir / ("rec/" + std::string(n) + "_color_points.yaml"), "%YAML:1.0\n");
  }
  cv::imwrite(dir / "rec/0007_color.png", colour);
  CaptureOptions o;
  o.board.cols = 5, o.board.rows = 7, o.board.square_mm = 30;
  std::vector<std::string> notes;
  FindCaptureFormat("iai_kinect2")->Convert(dir / "rec", dir / "ds", o, &notes);
  const Dataset ds = LoadDataset(dir / "ds");
  EXPECT_EQ(ds.spec.board.square_mm, 30);
  EXPECT_EQ(ds.spec.depth.encoding, DepthEncoding::kDepthMm);
  ASSERT_TRUE(ds.Sensor("left") && ds.Sensor("ir") && ds.Sensor("depth"));
  EXPECT_EQ(ds.Sensor("left")->files.size(), 3u);
  EXPECT_TRUE(ds.Sensor("left")->files.count("c0007"));
  EXPECT_TRUE(ds.Sensor("ir")->files.count("s0001"));
  EXPECT_EQ(ds.Sensor("ir")->type, "16-bit grey");
  EXPECT_EQ(ds.Sensor("depth")->files.size(), 2u);
  EXPECT_FALSE(fs::exists(dir / "ds/ir/s0000_grey.png"));
}

// Two pinhole cameras 60 mm apart see a 180-degree-symmetric 5x7 board in 12 poses; one camera's
// numbering is turned in every other frame (as a detector may do). Agreeing by geometry restores
// exactly those; a second pass changes nothing. A 9x6 board (not symmetric) is left alone.
TEST(BoardNumbering, SymmetricBoardAgreesAcrossCamerasByGeometry) {
  BoardSpec board;
  board.cols = 5, board.rows = 7, board.square_mm = 30;
  const cv::Matx33d K(600, 0, 320, 0, 600, 240, 0, 0, 1);
  const Eigen::Matrix4d T_ir_left = MakeTransform(RotationFromAxisAngle(Eigen::Vector3d(0.01, 0.02, -0.005)), Eigen::Vector3d(-60, 0, 2));
  std::vector<CornerObservation> obs, truth;
  for (int f = 0; f < 12; ++f) {
    const Eigen::Matrix4d T_left_board =
        MakeTransform(RotationFromAxisAngle(Eigen::Vector3d(0.3 * std::sin(f), 0.35 * std::cos(1.3 * f), 0.5 * std::sin(0.7 * f))),
                      Eigen::Vector3d(-60 + 10 * (f % 4), -90 + 12 * (f % 3), 700 + 40 * f));
    for (const char* cam : {"left", "ir"}) {
      CornerObservation o{cam, "f" + std::to_string(f), {}, {}};
      const Eigen::Matrix4d T = std::string(cam) == "left" ? T_left_board : T_ir_left * T_left_board;
      for (const auto& c : board.Corners()) {
        const Eigen::Vector3d p = ApplyTransform(T, c);
        o.points.emplace_back(K(0, 0) * p.x() / p.z() + K(0, 2), K(1, 1) * p.y() / p.z() + K(1, 2));
      }
      truth.push_back(o);
      if (std::string(cam) == "ir" && f % 2 == 1) std::reverse(o.points.begin(), o.points.end());
      obs.push_back(o);
    }
  }
  const std::map<std::string, cv::Size> sizes = {{"left", cv::Size(640, 480)}, {"ir", cv::Size(640, 480)}};
  const std::vector<std::string> notes = AgreeBoardNumbering(board, sizes, &obs);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("ir: the board looks the same turned by 180 degrees; 6 of 12 frames"), std::string::npos) << notes[0];
  for (size_t i = 0; i < obs.size(); ++i)
    for (size_t k = 0; k < obs[i].points.size(); ++k) ASSERT_LT((obs[i].points[k] - truth[i].points[k]).norm(), 1e-9) << obs[i].stem;
  EXPECT_TRUE(AgreeBoardNumbering(board, sizes, &obs).empty());
  BoardSpec odd = board;
  odd.cols = 6;  // 6 + 7 odd: the colours decide, nothing to agree on
  std::vector<CornerObservation> copy = obs;
  EXPECT_TRUE(AgreeBoardNumbering(odd, sizes, &copy).empty());
}

}  // namespace
}  // namespace rigcal
