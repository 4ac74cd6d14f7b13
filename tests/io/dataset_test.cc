// The dataset loader: what it finds, and a test for every kind of bad input it must name.
#include "io/dataset.h"

#include <filesystem>

#include <sys/stat.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/calibration_input.h"
#include "io/corners_file.h"
#include "io/error.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

const char* const kRigYaml =
    "%YAML:1.0\n---\n"
    "board: { type: chessboard, cols: 9, rows: 6, square_mm: 40. }\n"
    "cameras:\n   left:  { model: fisheye }\n   right: { model: fisheye }\n   ir:    { model: pinhole }\n"
    "depth: { unit_mm: 1. }\n";

void WriteImage(const std::string& path, int w, int h, int type) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  cv::Mat m(h, w, type, cv::Scalar::all(100));
  ASSERT_TRUE(cv::imwrite(path, m));
}

// A small valid dataset: 3 stems, stem 002 lacks its right image; one wall map.
void MakeDataset(const test::TempDir& dir) {
  test::WriteText(dir / "dataset.yaml", kRigYaml);
  for (const char* stem : {"000", "001", "002"}) {
    WriteImage(dir / ("left/" + std::string(stem) + ".png"), 128, 80, CV_8UC1);
    if (std::string(stem) != "002") WriteImage(dir / ("right/" + std::string(stem) + ".png"), 128, 80, CV_8UC3);
    WriteImage(dir / ("ir/" + std::string(stem) + ".png"), 64, 48, CV_16UC1);
    WriteImage(dir / ("depth/" + std::string(stem) + ".png"), 64, 48, CV_16UC1);
  }
  WriteImage(dir / "wall/w000.png", 64, 48, CV_16UC1);
}

std::string LoadError(const std::string& root) {
  try {
    LoadDataset(root);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

bool HasProblem(const Dataset& ds, const std::string& a, const std::string& b) {
  for (const auto& p : ds.problems)
    if (p.find(a) != std::string::npos && p.find(b) != std::string::npos) return true;
  return false;
}

TEST(Dataset, FindsSensorsAndMatchesStems) {
  test::TempDir dir;
  MakeDataset(dir);
  const Dataset ds = LoadDataset(dir.path());
  EXPECT_TRUE(ds.problems.empty()) << ds.Summary();
  EXPECT_EQ(ds.board_stems, (std::vector<std::string>{"000", "001", "002"}));
  EXPECT_EQ(ds.Sensor("left")->files.size(), 3u);
  EXPECT_EQ(ds.Sensor("right")->files.size(), 2u);
  EXPECT_EQ(ds.Sensor("right")->files.count("002"), 0u);
  EXPECT_EQ(ds.Sensor("wall")->files.size(), 1u);
  EXPECT_EQ(ds.ImageSize("left"), cv::Size(128, 80));
  EXPECT_EQ(ds.ImageSize("ir"), cv::Size(64, 48));
  EXPECT_EQ(ds.spec.cameras.at("ir").model, CameraModelType::kPinhole);
  EXPECT_TRUE(ds.spec.has_depth);
  const std::string summary = ds.Summary();
  EXPECT_NE(summary.find("left: fisheye, 128x80, 3 images"), std::string::npos) << summary;
  EXPECT_NE(summary.find("right: fisheye, 128x80, 2 images"), std::string::npos) << summary;
  EXPECT_NE(summary.find("3 board maps (64x48), 1 wall maps"), std::string::npos) << summary;
}

TEST(Dataset, MissingFolderOrDatasetYaml) {
  test::TempDir dir;
  EXPECT_NE(LoadError(dir / "nope").find("no such directory"), std::string::npos);
  EXPECT_NE(LoadError(dir.path()).find("dataset.yaml: missing"), std::string::npos) << LoadError(dir.path());
}

void ExpectSpecError(const std::string& yaml, const std::string& fragment) {
  test::TempDir dir;
  test::WriteText(dir / "dataset.yaml", yaml);
  const std::string err = LoadError(dir.path());
  EXPECT_NE(err.find("dataset.yaml"), std::string::npos) << err;
  EXPECT_NE(err.find(fragment), std::string::npos) << "expected '" << fragment << "' in: " << err;
}

TEST(Dataset, RejectsBadDatasetYamlNamingTheProblem) {
  const std::string base = kRigYaml;
  ExpectSpecError(base + "extra_key: 1\n", "unknown key 'extra_key'");
  ExpectSpecError("%YAML:1.0\n---\nboard: { type: chessboard, cols: 9, rows: 6, square_mm: 40., colour: red }\n"
                  "cameras: { left: { model: fisheye, width: 10, height: 10 } }\n", "unknown key 'board.colour'");
  ExpectSpecError("%YAML:1.0\n---\nboard: { cols: 9, rows: 6, square_mm: 40. }\n"
                  "cameras: { left: { model: fisheye, widht: 10 } }\n", "unknown key 'cameras.left.widht'");
  ExpectSpecError("%YAML:1.0\n---\nboard: { cols: 9, rows: 6, square_mm: 40. }\n"
                  "cameras: { left: { model: omnidir } }\n", "'cameras.left.model' is 'omnidir': unknown camera model");
  ExpectSpecError("%YAML:1.0\n---\nboard: { cols: 9, rows: 6, square_mm: 40. }\n"
                  "cameras: { left: { model: fisheye }, center: { model: pinhole } }\n", "unknown key 'cameras.center'");
  ExpectSpecError("%YAML:1.0\n---\nboard: { cols: 9, rows: 6, square_mm: 40. }\n"
                  "cameras: { left: { model: fisheye, width: 10, height: 10 } }\ndepth: { unit_mm: 1. }\n",
                  "'depth' needs an 'ir' camera");
  ExpectSpecError("%YAML:1.0\n---\nboard: { cols: 1, rows: 6, square_mm: 40. }\ncameras: { left: { model: fisheye } }\n",
                  "'board.cols' is 1: expected a whole number in [2, 200]");
  // Sizes that would exhaust memory, a width that overflows an int, a key given twice, a bad
  // camera_matrix of a depth-only ir camera: each refused before anything is allocated.
  ExpectSpecError("%YAML:1.0\n---\nboard: { cols: 100000, rows: 100000, square_mm: 40. }\ncameras: { left: { model: fisheye } }\n",
                  "'board.cols' is 100000: expected a whole number in [2, 200]");
  ExpectSpecError("%YAML:1.0\n---\nboard: { cols: 9, rows: 6, square_mm: 40. }\n"
                  "cameras: { left: { model: fisheye, width: 99999999999, height: 10 } }\n",
                  "'cameras.left.width' is");
  ExpectSpecError("%YAML:1.0\n---\nboard: { cols: 9, rows: 6, square_mm: 40. }\n"
                  "cameras: { left: { model: fisheye, width: 64.5, height: 10 } }\n",
                  "'cameras.left.width' is 64.5: expected a whole number in [1, 20000]");
  ExpectSpecError("%YAML:1.0\n---\nboard:\n   cols: 9\n   rows: 6\n   cols: 8\n   square_mm: 40.\n"
                  "cameras: { left: { model: fisheye, width: 10, height: 10 } }\n",
                  "the key 'board.cols' is given twice");
  ExpectSpecError("%YAML:1.0\n---\nboard: { cols: 9, rows: 6, square_mm: 40. }\n"
                  "cameras: { left: { model: fisheye, width: 10, height: 10 }, ir: { model: pinhole, width: 64, height: 48, "
                  "camera_matrix: [ 0, 0, 32, 0, 580, 24, 0, 0, 1 ] } }\n",
                  "'cameras.ir.camera_matrix' needs positive, finite focal lengths");
  ExpectSpecError("%YAML:1.0\n---\nboard: { cols: 9, rows: 6 }\ncameras: { left: { model: fisheye } }\n",
                  "missing key 'board.square_mm'");
  ExpectSpecError("%YAML:1.0\n---\nboard: { cols: 9, rows: 6, square_mm: 40. }\ncameras: { right: { model: fisheye } }\n",
                  "needs a 'left' camera");
  ExpectSpecError("%YAML:1.0\n---\nboard: { cols: 9, rows: 6, square_mm: 40. }\ncameras: { left: { model: fisheye } }\n",
                  "camera 'left' has no images, so dataset.yaml must give its width and height");
  ExpectSpecError("board: [ unclosed", "dataset.yaml");
}

// A depth map without depth (all invalid, or one value everywhere: a saturated sensor's 65535) is a
// skipped frame, named; a dataset whose depth maps all are so is an error, not a calibration with an
// empty depth model (all 65535 once gave shift_u = 305748 px). The fixture's maps are constant (100).
TEST(Dataset, DepthMapsWithoutDepthAreNamedAndNoDepthAtAllIsAnError) {
  DepthMeasurement mm;
  EXPECT_EQ(DepthMapProblem(cv::Mat1w(4, 4, uint16_t(0)), mm), "no pixel has a measurement (every value is 0)");
  EXPECT_NE(DepthMapProblem(cv::Mat1w(4, 4, uint16_t(65535)), mm).find("the same value 65535 (saturated)"), std::string::npos);
  cv::Mat1w good(4, 4, uint16_t(900));
  good(1, 2) = 950;
  EXPECT_EQ(DepthMapProblem(good, mm), "");
  DepthMeasurement kinect;
  kinect.encoding = DepthEncoding::kKinectDisparity;
  kinect.invalid = 2047;
  EXPECT_NE(DepthMapProblem(cv::Mat1w(4, 4, uint16_t(2047)), kinect).find("invalid value 2047"), std::string::npos);
  test::TempDir dir;
  MakeDataset(dir);
  InputOptions io;
  io.write_corner_cache = false;
  try {
    InputFromDataset(LoadDataset(dir.path()), io);
    ADD_FAILURE() << "constant depth maps were accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("none of the 4 depth maps carries depth"), std::string::npos) << e.what();
  }
  cv::Mat1w ramp(48, 64);
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u) ramp(v, u) = static_cast<uint16_t>(800 + u + v);
  ASSERT_TRUE(cv::imwrite(dir / "depth/001.png", ramp));
  const CalibrationInput in = InputFromDataset(LoadDataset(dir.path()), io);
  ASSERT_EQ(in.board_depth.size(), 1u);
  EXPECT_EQ(in.board_depth[0].first, "001");
  int named = 0;
  for (const auto& p : in.problems) named += p.find("depth/000.png: every measured pixel has the same value 100") != std::string::npos;
  EXPECT_EQ(named, 1);
}

// Corners that cannot be a view of the board (all at one point; one far off the image) are named
// and left out before OpenCV sees them (it failed inside with "fabs(norm_u1) > 0 in InitExtrinsics").
TEST(Dataset, DegenerateCornerViewsAreNamedAndLeftOut) {
  test::TempDir dir;
  MakeDataset(dir);
  cv::Mat1w ramp(48, 64);
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u) ramp(v, u) = static_cast<uint16_t>(800 + u + v);
  ASSERT_TRUE(cv::imwrite(dir / "depth/000.png", ramp));
  BoardSpec board;
  board.cols = 9, board.rows = 6, board.square_mm = 40;
  auto view = [&](const std::string& stem, double scale, double shift_x) {
    CornerObservation o{"left", stem, {}, {}};
    for (int i = 0; i < board.NumCorners(); ++i)
      o.ids.push_back(i), o.points.emplace_back(10 + scale * (i % 9) + (i == 5 ? shift_x : 0.0), 10 + scale * (i / 9));
    return o;
  };
  WriteCorners(dir / "corners.yaml", board, {view("000", 8, 0), view("001", 0, 0), view("002", 8, 5000)});
  InputOptions io;
  io.write_corner_cache = false;
  const CalibrationInput in = InputFromDataset(LoadDataset(dir.path()), io);
  ASSERT_EQ(in.corners.size(), 1u);
  EXPECT_EQ(in.corners[0].stem, "000");
  auto named = [&](const std::string& what) {
    for (const auto& p : in.problems)
      if (p.find(what) != std::string::npos) return true;
    return false;
  };
  EXPECT_TRUE(named("(left, 001): all corners lie within 2 px of each other")) << in.problems.size();
  EXPECT_TRUE(named("(left, 002): a corner at (5050, 10) is outside the 128x80 image"));
}

TEST(Dataset, SkipsUnreadableAndEmptyImagesNamingTheFile) {
  test::TempDir dir;
  MakeDataset(dir);
  test::WriteText(dir / "left/003.png", "not a png at all");
  test::WriteText(dir / "right/003.png", "");
  const Dataset ds = LoadDataset(dir.path());
  EXPECT_TRUE(HasProblem(ds, "left/003.png", "cannot read image")) << ds.Summary();
  EXPECT_TRUE(HasProblem(ds, "right/003.png", "cannot read image")) << ds.Summary();
  EXPECT_EQ(ds.Sensor("left")->files.count("003"), 0u);
  EXPECT_EQ(ds.Sensor("left")->files.size(), 3u);  // the others still load
}

TEST(Dataset, SkipsImagesOfTheWrongSize) {
  test::TempDir dir;
  MakeDataset(dir);
  WriteImage(dir / "left/003.png", 100, 80, CV_8UC1);
  const Dataset ds = LoadDataset(dir.path());
  EXPECT_TRUE(HasProblem(ds, "left/003.png", "image is 100x80 but left images are 128x80")) << ds.Summary();
  EXPECT_EQ(ds.ImageSize("left"), cv::Size(128, 80));
}

TEST(Dataset, DepthMapsMustBe16BitSingleChannelAndNotEmpty) {
  test::TempDir dir;
  MakeDataset(dir);
  WriteImage(dir / "depth/003.png", 64, 48, CV_8UC1);
  WriteImage(dir / "depth/004.png", 64, 48, CV_16UC3);
  std::filesystem::create_directories(dir / "depth");
  ASSERT_TRUE(cv::imwrite(dir / "depth/005.png", cv::Mat(48, 64, CV_16UC1, cv::Scalar(0))));
  const Dataset ds = LoadDataset(dir.path());
  EXPECT_TRUE(HasProblem(ds, "depth/003.png", "depth map is 8-bit grey, must be 16-bit single channel")) << ds.Summary();
  EXPECT_TRUE(HasProblem(ds, "depth/004.png", "must be 16-bit single channel")) << ds.Summary();
  EXPECT_TRUE(HasProblem(ds, "depth/005.png", "no measurement")) << ds.Summary();
  EXPECT_EQ(ds.Sensor("depth")->files.size(), 3u);
  EXPECT_THROW(ReadDepthMap(dir / "depth/003.png"), Error);
  EXPECT_EQ(ReadDepthMap(dir / "depth/000.png").rows, 48);
}

// Reading frame after frame into one buffer (the streaming fuse): each image as cv::imread reads it
// (colour to grey as cvtColor makes it), the memory of two reads back reused, and the same errors
// naming the file, a folder and an empty file included.
TEST(Dataset, ReadingIntoABufferReusesItsMemoryAndNamesBadFiles) {
  test::TempDir dir;
  cv::Mat1b grey(30, 40);
  cv::Mat3b colour(30, 40);
  cv::Mat1w depth(30, 40);
  cv::RNG(3).fill(grey, cv::RNG::UNIFORM, 0, 256);
  cv::RNG(4).fill(colour, cv::RNG::UNIFORM, 0, 256);
  cv::RNG(5).fill(depth, cv::RNG::UNIFORM, 1, 9000);
  ASSERT_TRUE(cv::imwrite(dir / "g.png", grey) && cv::imwrite(dir / "c.png", colour) && cv::imwrite(dir / "d.png", depth));
  ImageReadBuffer b, db;
  cv::Mat out;
  cv::Mat1w d;
  std::vector<const uchar*> seen;
  for (int k = 0; k < 4; ++k) {
    ReadGreyImage(dir / "g.png", &b, &out);
    EXPECT_EQ(cv::norm(out, grey, cv::NORM_INF), 0.0);
    seen.push_back(out.data);
    ReadDepthMap(dir / "d.png", &db, &d);
    EXPECT_EQ(cv::norm(d, depth, cv::NORM_INF), 0.0);
  }
  EXPECT_EQ(seen[2], seen[0]);
  EXPECT_EQ(seen[3], seen[1]);
  cv::Mat expected;
  cv::cvtColor(colour, expected, cv::COLOR_BGR2GRAY);
  ReadGreyImage(dir / "c.png", &b, &out);
  EXPECT_EQ(cv::norm(out, expected, cv::NORM_INF), 0.0);
  test::WriteText(dir / "empty.png", "");
  std::filesystem::create_directories(dir / "folder.png");
  for (const char* bad : {"missing.png", "empty.png", "folder.png"}) {
    try {
      ReadGreyImage(dir / bad, &b, &out);
      ADD_FAILURE() << bad << " was read";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("cannot read image"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(ReadDepthMap(dir / "g.png", &db, &d), Error);  // 8-bit: not a depth map
}

TEST(Dataset, CornersOnlyDatasetWithStringStems) {
  test::TempDir dir;
  test::WriteText(dir / "dataset.yaml",
                  "%YAML:1.0\n---\nboard: { cols: 3, rows: 2, square_mm: 25. }\n"
                  "cameras: { left: { model: pinhole, width: 640, height: 480 }, right: { model: pinhole, width: 640, height: 480 } }\n");
  BoardSpec board;
  board.cols = 3;
  board.rows = 2;
  board.square_mm = 25;
  std::vector<CornerObservation> obs;
  CornerObservation full{"left", "000001", {0, 1, 2, 3, 4, 5}, {}};
  for (int i = 0; i < 6; ++i) full.points.emplace_back(100 + 10 * i, 200.5 - i);
  obs.push_back(full);
  CornerObservation partial{"right", "000001", {5, 0, 2}, {{1, 2}, {3, 4}, {5, 6}}};
  obs.push_back(partial);
  WriteCorners(dir / "corners.yaml", board, obs);
  const Dataset ds = LoadDataset(dir.path());
  EXPECT_TRUE(ds.problems.empty()) << ds.Summary();
  ASSERT_EQ(ds.corners.size(), 2u);
  EXPECT_EQ(ds.corners[0].stem, "000001");  // leading zeros survive the YAML round trip
  EXPECT_EQ(ds.corners[0].points[5], Eigen::Vector2d(150, 195.5));
  EXPECT_EQ(ds.corners[1].ids, (std::vector<int>{5, 0, 2}));
  EXPECT_EQ(ds.board_stems, (std::vector<std::string>{"000001"}));
  EXPECT_EQ(ds.ImageSize("right"), cv::Size(640, 480));
}

TEST(Dataset, BadCornerObservationsAreSkippedAndNamed) {
  test::TempDir dir;
  test::WriteText(dir / "dataset.yaml",
                  "%YAML:1.0\n---\nboard: { cols: 3, rows: 2, square_mm: 25. }\n"
                  "cameras: { left: { model: pinhole, width: 640, height: 480 } }\n");
  test::WriteText(dir / "corners.yaml",
                  "%YAML:1.0\n---\nobservations:\n"
                  "  - { camera: left, stem: \"a\", points: !!opencv-matrix { rows: 2, cols: 2, dt: d, data: [1, 2, 3, 4] } }\n"
                  "  - { camera: ir, stem: \"b\", ids: [0], points: !!opencv-matrix { rows: 1, cols: 2, dt: d, data: [1, 2] } }\n"
                  "  - { camera: left, stem: \"c\", ids: [0, 9], points: !!opencv-matrix { rows: 2, cols: 2, dt: d, data: [1, 2, 3, 4] } }\n"
                  "  - { camera: left, stem: \"d\", ids: [0, 1], points: !!opencv-matrix { rows: 2, cols: 2, dt: d, data: [1, .nan, 3, 4] } }\n"
                  "  - { camera: left, stem: \"e\", ids: [0, 1], points: !!opencv-matrix { rows: 2, cols: 2, dt: d, data: [1, 2, 3, 4] } }\n");
  const Dataset ds = LoadDataset(dir.path());
  ASSERT_EQ(ds.corners.size(), 1u) << ds.Summary();
  EXPECT_EQ(ds.corners[0].stem, "e");
  EXPECT_TRUE(HasProblem(ds, "corners.yaml", "2 points for 6 corner ids")) << ds.Summary();
  EXPECT_TRUE(HasProblem(ds, "corners.yaml", "camera 'ir' is not part of the rig"));
  EXPECT_TRUE(HasProblem(ds, "corners.yaml", "out of range or repeated"));
  EXPECT_TRUE(HasProblem(ds, "corners.yaml", "non-finite"));
}

TEST(Dataset, FoldersOfSensorsOutsideTheRigAreReported) {
  test::TempDir dir;
  test::WriteText(dir / "dataset.yaml",
                  "%YAML:1.0\n---\nboard: { cols: 9, rows: 6, square_mm: 40. }\ncameras: { left: { model: fisheye } }\n");
  WriteImage(dir / "left/000.png", 64, 48, CV_8UC1);
  WriteImage(dir / "depth/000.png", 64, 48, CV_16UC1);
  const Dataset ds = LoadDataset(dir.path());
  EXPECT_TRUE(HasProblem(ds, "depth", "not part of the rig"));
  EXPECT_EQ(ds.Sensor("depth"), nullptr);
}

// The same (camera, stem) twice in corners.yaml (it made staged and calibrate crash in Table 1): the
// first kept, the second skipped and named.
TEST(Dataset, SecondObservationOfAViewIsSkippedAndNamed) {
  test::TempDir dir;
  test::WriteText(dir / "dataset.yaml",
                  "%YAML:1.0\n---\nboard: { cols: 3, rows: 2, square_mm: 25. }\n"
                  "cameras: { left: { model: pinhole, width: 640, height: 480 } }\n");
  test::WriteText(dir / "corners.yaml",
                  "%YAML:1.0\n---\nobservations:\n"
                  "  - { camera: left, stem: \"e\", ids: [0, 1], points: !!opencv-matrix { rows: 2, cols: 2, dt: d, data: [1, 2, 3, 4] } }\n"
                  "  - { camera: left, stem: \"e\", ids: [0, 1], points: !!opencv-matrix { rows: 2, cols: 2, dt: d, data: [5, 6, 7, 8] } }\n");
  const Dataset ds = LoadDataset(dir.path());
  ASSERT_EQ(ds.corners.size(), 1u) << ds.Summary();
  EXPECT_EQ(ds.corners[0].points[0].x(), 1.0) << "the first kept";
  EXPECT_TRUE(HasProblem(ds, "observation 1", "a second observation of (left, e)")) << ds.Summary();
}

// Files that are not regular files: a FIFO as dataset.yaml or corners.yaml is an error naming it (it
// used to block forever); a FIFO, a dangling link or a symlink loop among the images is that frame's
// problem, named, and the rest loads.
TEST(Dataset, FifosAndLinkLoopsNeverBlockOrAbort) {
  test::TempDir dir;
  MakeDataset(dir);
  ASSERT_EQ(::mkfifo((dir / "left/003.png").c_str(), 0600), 0);
  std::filesystem::create_symlink(dir / "left/loop_b.png", dir / "left/loop_a.png");
  std::filesystem::create_symlink(dir / "left/loop_a.png", dir / "left/loop_b.png");
  std::filesystem::create_symlink(dir / "left/nowhere.png", dir / "left/dangling.png");
  const Dataset ds = LoadDataset(dir.path());
  EXPECT_TRUE(HasProblem(ds, "left/003.png", "not a regular file")) << ds.Summary();
  EXPECT_TRUE(HasProblem(ds, "left/loop_a.png", "cannot be read")) << ds.Summary();
  EXPECT_TRUE(HasProblem(ds, "left/dangling.png", "; skipped")) << ds.Summary();
  EXPECT_EQ(ds.sensors.at("left").files.size(), 3u) << "the good images load";

  test::TempDir fifo;
  ASSERT_EQ(::mkfifo((fifo / "dataset.yaml").c_str(), 0600), 0);
  EXPECT_NE(LoadError(fifo.path()).find("not a regular file"), std::string::npos) << LoadError(fifo.path());
  std::filesystem::remove(dir / "left/003.png");
  ASSERT_EQ(::mkfifo((dir / "corners.yaml").c_str(), 0600), 0);
  try {
    ReadCorners(dir / "corners.yaml", BoardSpec(), {"left"}, nullptr);
    ADD_FAILURE() << "a FIFO read as corners.yaml";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("corners.yaml"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rigcal
