// The bad-input table (docs/robustness.md): each case gives rigcal one defect through the command
// line, and the answer must be a clear one: the exit status the case expects (1 error, 2 usage, 0
// when the bad frame is skipped and named), the words that name the file or key and the problem, no
// crash, no hang, no OpenCV-internal or "internal error" message, no output file from a command that
// failed, and every input file as it was.
#include <sys/stat.h>

#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tests/test_util.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

// Two small datasets made once: `ds`, the default rig at observation level with 14 board and 3 wall
// frames (corners.yaml, depth and wall maps, ground_truth.yaml as the calibration), and `img`, six
// of OpenCV's sample stereo pairs (640x480 JPEG, 9x6 board) as a pinhole pair.
class BadInput : public ::testing::Test {
 public:
  static std::string Base() { return base_->path(); }
  static void SetUpTestSuite() {
    base_ = new test::TempDir();
    std::string sc = test::ReadText(test::ScenarioPath("default"));
    sc.replace(sc.find("count: 30"), 9, "count: 14");
    sc.replace(sc.find("count: 8,"), 9, "count: 3,");
    test::WriteText(*base_ / "small.yaml", sc);
    const auto r = test::Run(test::RigcalBinary() + " simulate --scenario " + (*base_ / "small.yaml") +
                             " --level observations --seed 3 --out " + (*base_ / "ds"));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const std::string data = "/usr/share/doc/opencv-doc/examples/data";
    ASSERT_TRUE(fs::exists(data + "/left01.jpg")) << "opencv-doc is not installed (scripts/setup.sh --tests installs it)";
    fs::create_directories(*base_ / "img/left");
    fs::create_directories(*base_ / "img/right");
    for (int i = 1; i <= 6; ++i) {
      const std::string stem = "0" + std::to_string(i);
      fs::copy_file(data + "/left" + stem + ".jpg", *base_ / ("img/left/" + stem + ".jpg"));
      fs::copy_file(data + "/right" + stem + ".jpg", *base_ / ("img/right/" + stem + ".jpg"));
    }
    test::WriteText(*base_ / "img/dataset.yaml",
                    "%YAML:1.0\n---\nboard: { type: chessboard, cols: 9, rows: 6, square_mm: 25. }\n"
                    "cameras:\n   left: { model: pinhole }\n   right: { model: pinhole }\n");
  }
  static void TearDownTestSuite() {
    delete base_;
    base_ = nullptr;
  }

 protected:
  static test::TempDir* base_;
};
test::TempDir* BadInput::base_ = nullptr;

// `detect` on a dataset whose left images have all become zero-byte files had replaced a good
// corners.yaml and lost every left corner: a camera none of whose images can be read keeps its
// cached boards, and the command says so.
TEST_F(BadInput, DetectKeepsTheCornersOfACameraWhoseImagesAreAllUnreadable) {
  test::TempDir dir;
  fs::copy(*base_ / "img", dir / "img", fs::copy_options::recursive);
  auto r = test::Run(test::RigcalBinary() + " detect " + (dir / "img"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto left_boards = [&] {
    const std::string t = test::ReadText(dir / "img/corners.yaml");
    int n = 0;
    for (size_t at = t.find("camera: left"); at != std::string::npos; at = t.find("camera: left", at + 1)) ++n;
    return n;
  };
  const int before = left_boards();
  ASSERT_GE(before, 5);  // of 6
  for (const auto& e : fs::directory_iterator(dir / "img/left")) test::WriteText(e.path().string(), "");
  // Without a size in dataset.yaml the camera has nothing to take it from: refused, saying why.
  r = test::Run(test::RigcalBinary() + " detect " + (dir / "img"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("camera 'left' has no usable image (6 left out, named above)"), std::string::npos) << r.output;
  EXPECT_EQ(left_boards(), before);
  test::WriteText(dir / "img/dataset.yaml",
                  "%YAML:1.0\n---\nboard: { type: chessboard, cols: 9, rows: 6, square_mm: 25. }\n"
                  "cameras:\n   left: { model: pinhole, width: 640, height: 480 }\n   right: { model: pinhole }\n");
  r = test::Run(test::RigcalBinary() + " detect " + (dir / "img"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("left: none of its 6 images could be read; its " + std::to_string(before) + " boards"), std::string::npos)
      << r.output;
  EXPECT_EQ(left_boards(), before);
}

// Text edits of the copy's files.
void Replace(const std::string& path, const std::string& from, const std::string& to) {
  std::string t = test::ReadText(path);
  const size_t p = t.find(from);
  ASSERT_NE(p, std::string::npos) << path << " has no '" << from << "'";
  t.replace(p, from.size(), to);
  test::WriteText(path, t);
}
void WriteDepth(const std::string& path, const cv::Mat& m) { ASSERT_TRUE(cv::imwrite(path, m)) << path; }

struct Case {
  std::string name;
  std::string base;                                  // "ds", "img" or "" (no dataset)
  std::function<void(const std::string& dir)> make;  // the defect, in dir (the copy is dir/ds)
  std::string command;                               // {ds} {calib} {out} {dir} are replaced
  int exit = 1;
  std::vector<std::string> words;                    // all must be in the output
};

std::string Fill(std::string s, const std::string& dir) {
  const std::map<std::string, std::string> vars = {
      {"{ds}", dir + "/ds"}, {"{calib}", dir + "/calib.yaml"}, {"{out}", dir + "/out"}, {"{dir}", dir}};
  for (const auto& [k, v] : vars)
    for (size_t p; (p = s.find(k)) != std::string::npos;) s.replace(p, k.size(), v);
  return s;
}

// path -> contents of every regular file under `root` (symlinks and FIFOs by their kind only).
std::map<std::string, std::string> Snapshot(const std::string& root) {
  std::map<std::string, std::string> files;
  if (!fs::exists(root)) return files;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    std::error_code ec;
    const auto st = fs::symlink_status(e.path(), ec);
    if (fs::is_regular_file(st))
      files[e.path().string()] = test::ReadText(e.path().string());
    else if (!fs::is_directory(st))
      files[e.path().string()] = "(special)";
  }
  return files;
}

const char* const kNeverInOutput[] = {"internal error", "terminate called", "Segmentation fault", "Assertion", "bad_alloc",
                                      "OpenCV(", "core dumped", "Aborted"};

std::vector<Case> Cases();

TEST_F(BadInput, EveryCaseGetsAClearAnswer) {
  const std::vector<Case> cases = Cases();
  EXPECT_GE(cases.size(), 100u);
  std::cout << cases.size() << " cases\n";
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    test::TempDir dir;
    if (!c.base.empty()) fs::copy(*base_ / c.base, dir / "ds", fs::copy_options::recursive);
    if (c.base == "ds") fs::copy_file(*base_ / "ds/ground_truth.yaml", dir / "calib.yaml");
    if (c.make) c.make(dir.path());
    const auto before = Snapshot(dir.path());
    const auto r = test::Run("timeout 60 " + test::RigcalBinary() + " " + Fill(c.command, dir.path()));
    EXPECT_NE(r.exit_code, 124) << "hung: " << r.output;
    EXPECT_EQ(r.exit_code, c.exit) << r.output;
    for (const auto& w : c.words) EXPECT_NE(r.output.find(Fill(w, dir.path())), std::string::npos) << "'" << w << "' not in:\n" << r.output;
    for (const char* w : kNeverInOutput) EXPECT_EQ(r.output.find(w), std::string::npos) << "'" << w << "' in:\n" << r.output;
    const auto after = Snapshot(dir.path());
    for (const auto& [path, text] : before) {
      ASSERT_TRUE(after.count(path)) << path << " was removed";
      EXPECT_TRUE(after.at(path) == text) << path << " was changed";
    }
    if (r.exit_code != 0) {
      for (const auto& [path, text] : after) EXPECT_TRUE(before.count(path)) << path << " was written by a command that failed";
    }
  }
}

// The copy's files the cases edit (relative to the case folder).
const std::string yaml = "/ds/dataset.yaml";
const std::string corners = "/ds/corners.yaml";

std::vector<Case> Cases() {
  std::vector<Case> k;
  auto dataset_edit = [&](const std::string& name, const std::string& from, const std::string& to, std::vector<std::string> words,
                          const std::string& base = "ds") {
    k.push_back({name, base, [=](const std::string& d) { Replace(d + yaml, from, to); }, "info {ds}", 1, words});
  };
  // --- dataset.yaml ---------------------------------------------------------------------------
  k.push_back({"no dataset folder", "", nullptr, "info {dir}/nothing", 1, {"nothing"}});
  k.push_back({"no dataset.yaml", "ds", [&](const std::string& d) { fs::remove(d + yaml); }, "info {ds}", 1, {"dataset.yaml", "missing"}});
  k.push_back({"empty dataset.yaml", "ds", [&](const std::string& d) { test::WriteText(d + yaml, ""); }, "info {ds}", 1, {"dataset.yaml"}});
  k.push_back({"dataset.yaml not YAML", "ds", [&](const std::string& d) { test::WriteText(d + yaml, "\x01\x02{{{[[["); }, "info {ds}", 1, {"dataset.yaml"}});
  k.push_back({"dataset.yaml a folder", "ds", [&](const std::string& d) { fs::remove(d + yaml); fs::create_directory(d + yaml); }, "info {ds}", 1,
               {"dataset.yaml", "not a regular file"}});
  k.push_back({"dataset.yaml a FIFO", "ds", [&](const std::string& d) { fs::remove(d + yaml); mkfifo((d + yaml).c_str(), 0600); }, "info {ds}", 1,
               {"dataset.yaml", "FIFO"}});
  k.push_back({"dataset.yaml a symlink loop", "ds", [&](const std::string& d) { fs::remove(d + yaml); fs::create_symlink(d + yaml, d + yaml); },
               "info {ds}", 1, {"dataset.yaml"}});
  dataset_edit("duplicate key", "   rows: 6\n", "   rows: 6\n   rows: 7\n", {"dataset.yaml", "given twice"});
  dataset_edit("unknown key", "   rows: 6\n", "   rowz: 6\n   rows: 6\n", {"dataset.yaml", "rowz"});
  dataset_edit("board cols 1", "cols: 9", "cols: 1", {"dataset.yaml", "cols"});
  dataset_edit("board cols 100000", "cols: 9", "cols: 100000", {"dataset.yaml", "cols"});
  dataset_edit("board cols not whole", "cols: 9", "cols: 9.5", {"dataset.yaml", "cols"});
  dataset_edit("board cols text", "cols: 9", "cols: nine", {"dataset.yaml", "cols"});
  dataset_edit("square 0", "square_mm: 40.", "square_mm: 0.", {"dataset.yaml", "square_mm"});
  dataset_edit("square negative", "square_mm: 40.", "square_mm: -40.", {"dataset.yaml", "square_mm"});
  dataset_edit("square NaN", "square_mm: 40.", "square_mm: .nan", {"dataset.yaml", "square_mm"});
  dataset_edit("board type unknown", "type: chessboard", "type: charuco", {"dataset.yaml", "charuco"});
  dataset_edit("camera model unknown", "model: fisheye", "model: omni", {"dataset.yaml", "omni"});
  dataset_edit("unknown camera", "   ir:\n", "   depthcam:\n", {"dataset.yaml", "depthcam"});
  dataset_edit("width 0", "width: 640", "width: 0", {"dataset.yaml", "width"});
  dataset_edit("width 1e9", "width: 640", "width: 1000000000", {"dataset.yaml", "width"});
  dataset_edit("width 99999999999", "width: 640", "width: 99999999999", {"dataset.yaml", "width"});
  dataset_edit("height negative", "height: 480", "height: -480", {"dataset.yaml", "height"});
  dataset_edit("unit_mm 0", "unit_mm: 1.", "unit_mm: 0.", {"dataset.yaml", "unit_mm"});
  dataset_edit("unit_mm negative", "unit_mm: 1.", "unit_mm: -1.", {"dataset.yaml", "unit_mm"});
  dataset_edit("depth encoding unknown", "unit_mm: 1.", "unit_mm: 1.\n   encoding: kinect_v2", {"dataset.yaml", "kinect_v2"});
  dataset_edit("invalid value 70000", "unit_mm: 1.", "unit_mm: 1.\n   invalid: 70000", {"dataset.yaml", "invalid"});
  dataset_edit("camera_matrix 8 values", "      height: 480\n", "      height: 480\n      camera_matrix: [ 1, 0, 0, 0, 1, 0, 0, 0 ]\n",
               {"dataset.yaml", "camera_matrix"});
  dataset_edit("no board", "board:", "boardx:", {"dataset.yaml"});
  dataset_edit("no cameras", "cameras:", "camerasx:", {"dataset.yaml"});
  // Shapes of what the fuzz harnesses found (docs/robustness.md; the inputs themselves are in
  // tests/fuzz/corpus/*/finding-*, read by FuzzFindings.*): OpenCV's parser threw std::length_error
  // on a key with NUL bytes, and FileNode asserted on a value or list where a mapping belongs.
  k.push_back({"dataset.yaml with a NUL byte", "ds", [&](const std::string& d) { Replace(d + yaml, "cameras:", std::string("cameras:\n   :\xa4\x36", 10) + std::string(1, '\0') + "@"); },
               "info {ds}", 1, {"dataset.yaml", "binary"}});
  k.push_back({"calibration camera a list", "ds", [](const std::string& d) { test::WriteText(d + "/c.yaml", "%YAML:1.0\n---\nleft: [ 1, 2 ]\n"); },
               "show {dir}/c.yaml", 1, {"c.yaml", "'left' is not a map"}});
  k.push_back({"corners observation a number", "ds", [&](const std::string& d) { test::WriteText(d + corners, "%YAML:1.0\n---\nobservations: [ 3, 4 ]\n"); },
               "info {ds}", 0, {"corners.yaml", "observation 0"}});
  k.push_back({"scenario board_frames a number", "", [](const std::string& d) {
                 test::WriteText(d + "/sc.yaml", test::ReadText(test::ScenarioPath("default")));
                 Replace(d + "/sc.yaml", "board_frames: { layout: random, count: 30,", "board_frames: 3\nunused: { count: 30,");
               }, "simulate --scenario {dir}/sc.yaml --out {out}", 1, {"sc.yaml"}});
  k.push_back({"study set a number", "", [](const std::string& d) {
                 test::WriteText(d + "/s.yaml", "%YAML:1.0\n---\nname: s\nscenario: " + test::ScenarioPath("pinhole-stereo") + "\nset: 3\n");
               }, "study --spec {dir}/s.yaml --out {out}", 1, {"s.yaml", "set must be a map"}});
  // --- images and depth maps -------------------------------------------------------------------
  k.push_back({"image not an image", "img", [](const std::string& d) { test::WriteText(d + "/ds/left/03.jpg", "not a jpeg"); }, "info {ds}", 0,
               {"03.jpg"}});
  k.push_back({"image of zero bytes", "img", [](const std::string& d) { test::WriteText(d + "/ds/left/03.jpg", ""); }, "info {ds}", 0, {"03.jpg"}});
  k.push_back({"image of another size", "img",
               [](const std::string& d) { cv::imwrite(d + "/ds/left/03.jpg", cv::Mat(240, 320, CV_8UC1, cv::Scalar(128))); }, "info {ds}", 0,
               {"03.jpg", "320x240"}});
  k.push_back({"image a symlink loop", "img",
               [](const std::string& d) { fs::remove(d + "/ds/left/03.jpg"); fs::create_symlink(d + "/ds/left/03.jpg", d + "/ds/left/03.jpg"); },
               "info {ds}", 0, {"03.jpg"}});
  k.push_back({"image a folder", "img", [](const std::string& d) { fs::remove(d + "/ds/left/03.jpg"); fs::create_directory(d + "/ds/left/03.jpg"); },
               "info {ds}", 0, {"03.jpg"}});
  k.push_back({"no left images at all", "img", [](const std::string& d) { fs::remove_all(d + "/ds/left"); }, "staged {ds} --out {out}", 1, {"left"}});
  k.push_back({"all images blank", "img",
               [](const std::string& d) {
                 for (int i = 1; i <= 6; ++i) cv::imwrite(d + "/ds/left/0" + std::to_string(i) + ".jpg", cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)));
               },
               "staged {ds} --out {out}", 1, {"left"}});
  k.push_back({"wrong board size", "img", [&](const std::string& d) { Replace(d + yaml, "cols: 9, rows: 6", "cols: 7, rows: 5"); },
               "staged {ds} --out {out}", 1, {"7x5"}});
  k.push_back({"depth map 8-bit", "ds", [](const std::string& d) { cv::imwrite(d + "/ds/depth/001.png", cv::Mat(480, 640, CV_8UC1, cv::Scalar(9))); },
               "info {ds}", 0, {"001.png"}});
  k.push_back({"depth map of another size", "ds",
               [](const std::string& d) { WriteDepth(d + "/ds/depth/001.png", cv::Mat(240, 320, CV_16UC1, cv::Scalar(1000))); }, "info {ds}", 0,
               {"001.png"}});
  k.push_back({"depth map not an image", "ds", [](const std::string& d) { test::WriteText(d + "/ds/depth/001.png", "PNG?"); }, "info {ds}", 0,
               {"001.png"}});
  k.push_back({"depth map all zero", "ds", [](const std::string& d) { WriteDepth(d + "/ds/depth/001.png", cv::Mat(480, 640, CV_16UC1, cv::Scalar(0))); },
               "staged {ds} --out {out}", 0, {"001.png"}});
  k.push_back({"depth map all 65535", "ds",
               [](const std::string& d) { WriteDepth(d + "/ds/depth/001.png", cv::Mat(480, 640, CV_16UC1, cv::Scalar(65535))); },
               "staged {ds} --out {out}", 0, {"001.png"}});
  k.push_back({"every depth map constant", "ds",
               [](const std::string& d) {
                 for (const auto& e : fs::directory_iterator(d + "/ds/depth")) WriteDepth(e.path().string(), cv::Mat(480, 640, CV_16UC1, cv::Scalar(1500)));
                 for (const auto& e : fs::directory_iterator(d + "/ds/wall")) WriteDepth(e.path().string(), cv::Mat(480, 640, CV_16UC1, cv::Scalar(1500)));
               },
               "staged {ds} --out {out}", 1, {"depth"}});
  k.push_back({"wall map not an image", "ds", [](const std::string& d) { test::WriteText(d + "/ds/wall/w001.png", ""); }, "info {ds}", 0, {"w001.png"}});
  // --- corners.yaml ----------------------------------------------------------------------------
  // `info` reads corners.yaml as every command does; the view given twice also goes through staged
  // (it once crashed Table 1's geometry there).
  auto corners_case = [&](const std::string& name, std::function<void(const std::string&)> make, int exit, std::vector<std::string> words,
                          const std::string& command = "info {ds}") { k.push_back({name, "ds", make, command, exit, words}); };
  corners_case("corners.yaml not YAML", [&](const std::string& d) { test::WriteText(d + corners, "%YAML:1.0\n---\nobservations: [ {{{ \n"); }, 1,
               {"corners.yaml"});
  corners_case("corners.yaml empty", [&](const std::string& d) { test::WriteText(d + corners, ""); }, 1, {"corners.yaml"});
  corners_case("corners.yaml a FIFO", [&](const std::string& d) { fs::remove(d + corners); mkfifo((d + corners).c_str(), 0600); }, 1,
               {"corners.yaml", "FIFO"});
  corners_case("a view given twice", [&](const std::string& d) {
    const std::string t = test::ReadText(d + corners);
    const size_t a = t.find("\n   -\n"), b = t.find("\n   -\n", a + 1);
    test::WriteText(d + corners, t.substr(0, b) + t.substr(a, b - a) + t.substr(b));
  }, 0, {"corners.yaml", "a second observation of (left, 000); skipped"}, "staged {ds} --out {out}");
  corners_case("unknown camera", [&](const std::string& d) { Replace(d + corners, "camera: left", "camera: middle"); }, 0, {"corners.yaml", "middle"});
  corners_case("NaN corner", [&](const std::string& d) { Replace(d + corners, "data: [ ", "data: [ .nan, "); }, 0, {"corners.yaml"});
  corners_case("wrong point count", [&](const std::string& d) { Replace(d + corners, "rows: 54", "rows: 53"); }, 0, {"corners.yaml"});
  corners_case("duplicate key", [&](const std::string& d) { Replace(d + corners, "      camera: left\n", "      camera: left\n      camera: right\n"); },
               1, {"corners.yaml", "given twice"});
  // --- calibration files (every command that reads one) ----------------------------------------
  auto calib_edit = [&](const std::string& name, const std::string& from, const std::string& to, std::vector<std::string> words) {
    for (const char* cmd : {"show {calib}", "rectify {calib} --out {out}", "export {calib} --format ros --out {out}"})
      k.push_back({name + " (" + std::string(cmd).substr(0, std::string(cmd).find(' ')) + ")", "ds",
                   [=](const std::string& d) { Replace(d + "/calib.yaml", from, to); }, cmd, 1, words});
  };
  calib_edit("fx 0", "data: [ 480.,", "data: [ 0.,", {"calib.yaml", "focal"});
  calib_edit("fx 1e-300", "data: [ 480.,", "data: [ 1e-300,", {"calib.yaml", "focal"});
  calib_edit("fx NaN", "data: [ 480.,", "data: [ .nan,", {"calib.yaml"});
  calib_edit("width 0", "image_width: 1280", "image_width: 0", {"calib.yaml", "image_width"});
  calib_edit("width 1e9", "image_width: 1280", "image_width: 1000000000", {"calib.yaml", "image_width"});
  calib_edit("model unknown", "model: fisheye", "model: omni", {"calib.yaml", "omni"});
  calib_edit("duplicate key", "   model: fisheye\n", "   model: fisheye\n   model: pinhole\n", {"calib.yaml", "given twice"});
  k.push_back({"k1 1e6", "ds", [](const std::string& d) {
                 const std::string t = test::ReadText(d + "/calib.yaml");
                 const size_t p = t.find("distortion_coefficients"), q = t.find("data: [ ", p) + 8;
                 test::WriteText(d + "/calib.yaml", t.substr(0, q) + "1e6, " + t.substr(t.find(',', q) + 1));
               }, "show {calib}", 1, {"calib.yaml", "distortion"}});
  k.push_back({"T_left_right no baseline", "ds", [](const std::string& d) {
                 const std::string t = test::ReadText(d + "/calib.yaml");
                 const size_t p = t.find("T_left_right"), q = t.find("data: [ ", p);
                 test::WriteText(d + "/calib.yaml", t.substr(0, q) + "data: [ 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1. ]" +
                                                       t.substr(t.find(']', q) + 1));
               }, "rectify {calib} --out {out}", 1, {"calib.yaml", "baseline"}});
  k.push_back({"T_left_ir not a rotation", "ds", [](const std::string& d) {
                 const std::string t = test::ReadText(d + "/calib.yaml");
                 const size_t p = t.find("T_left_ir"), q = t.find("data: [ ", p);
                 test::WriteText(d + "/calib.yaml", t.substr(0, q) + "data: [ 2., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1. ]" +
                                                       t.substr(t.find(']', q) + 1));
               }, "show {calib}", 1, {"calib.yaml", "T_left_ir"}});
  k.push_back({"shift 1e9", "ds", [](const std::string& d) { Replace(d + "/calib.yaml", "shift_u: 3.", "shift_u: 1e9"); }, "show {calib}", 1,
               {"calib.yaml", "shift"}});
  k.push_back({"D of another size", "ds", [](const std::string& d) { Replace(d + "/calib.yaml", "      rows: 480\n      cols: 640\n", "      rows: 1\n      cols: 2\n"); },
               "show {calib}", 1, {"calib.yaml"}});
  k.push_back({"calibration missing", "ds", nullptr, "show {dir}/none.yaml", 1, {"none.yaml", "missing"}});
  k.push_back({"calibration a folder", "ds", nullptr, "show {ds}", 1, {"not a regular file"}});
  k.push_back({"calibration a FIFO", "ds", [](const std::string& d) { mkfifo((d + "/fifo.yaml").c_str(), 0600); }, "show {dir}/fifo.yaml", 1,
               {"fifo.yaml", "FIFO"}});
  k.push_back({"calibration not YAML", "ds", [](const std::string& d) { test::WriteText(d + "/bad.yaml", "%YAML:1.0\n---\nleft: [ {"); },
               "show {dir}/bad.yaml", 1, {"bad.yaml"}});
  // --- commands on data that does not fit the calibration --------------------------------------
  k.push_back({"correct-depth map of another size", "ds",
               [](const std::string& d) { WriteDepth(d + "/small.png", cv::Mat(240, 320, CV_16UC1, cv::Scalar(1000))); },
               "correct-depth {calib} {dir}/small.png --out {out}", 1, {"small.png", "320x240"}});
  k.push_back({"register map of another size", "ds",
               [](const std::string& d) { WriteDepth(d + "/small.png", cv::Mat(240, 320, CV_16UC1, cv::Scalar(1000))); },
               "register {calib} {dir}/small.png --out {out}", 1, {"small.png", "320x240"}});
  k.push_back({"fuse folder without right/", "ds",
               [](const std::string& d) {
                 fs::create_directories(d + "/frames/left");
                 fs::create_directories(d + "/frames/depth");
               },
               "fuse {calib} {dir}/frames --out {out}", 1, {"frames", "right/"}});
  k.push_back({"fuse no stem with all three images", "ds",
               [](const std::string& d) {
                 for (const char* sub : {"left", "right", "depth"}) fs::create_directories(d + "/frames/" + sub);
                 cv::imwrite(d + "/frames/left/a.png", cv::Mat(800, 1280, CV_8UC1, cv::Scalar(9)));
                 cv::imwrite(d + "/frames/right/b.png", cv::Mat(800, 1280, CV_8UC1, cv::Scalar(9)));
               },
               "fuse {calib} {dir}/frames --out {out}", 1, {"a.png", "no right image", "no stem has a left, a right and a depth image"}});
  k.push_back({"fuse calibration without a stereo pair", "ds",
               [](const std::string& d) {
                 const auto r = test::Run(test::RigcalBinary() + " simulate --scenario " + std::string(RIGCAL_SOURCE_DIR) +
                                          "/datasets/scenarios/kinect-v1.yaml --level observations --seed 1 --out " + d + "/kinect");
                 ASSERT_EQ(r.exit_code, 0) << r.output;
                 for (const char* sub : {"left", "right", "depth"}) fs::create_directories(d + "/frames/" + sub);
               },
               "fuse {dir}/kinect/ground_truth.yaml {dir}/frames --out {out}", 1, {"ground_truth.yaml", "no right camera"}});
  k.push_back({"correct-depth missing map", "ds", nullptr, "correct-depth {calib} {dir}/none.png --out {out}", 1, {"none.png"}});
  k.push_back({"rectify image of unknown camera", "ds",
               [](const std::string& d) { cv::imwrite(d + "/x.png", cv::Mat(800, 1280, CV_8UC1, cv::Scalar(9))); },
               "rectify {calib} {dir}/x.png --out {out}", 2, {"x.png", "--camera"}});
  k.push_back({"rectify image of another size", "ds",
               [](const std::string& d) { cv::imwrite(d + "/x.png", cv::Mat(100, 100, CV_8UC1, cv::Scalar(9))); },
               "rectify {calib} {dir}/x.png --camera left --out {out}", 1, {"x.png", "100x100"}});
  k.push_back({"check of another rig", "img", [](const std::string& d) { fs::copy_file(BadInput::Base() + "/ds/ground_truth.yaml", d + "/calib.yaml"); },
               "check {calib} {ds}", 1, {"calibration"}});
  k.push_back({"calibrate --initial of another rig", "img",
               [](const std::string& d) { fs::copy_file(BadInput::Base() + "/ds/ground_truth.yaml", d + "/calib.yaml"); },
               "calibrate {ds} --initial {calib} --out {out}", 1, {"calib.yaml"}});
  // --- outputs that are inputs -----------------------------------------------------------------
  k.push_back({"calibrate --out dataset.yaml", "ds", nullptr, "calibrate {ds} --out {ds}/dataset.yaml", 1, {"is an input of this command"}});
  k.push_back({"staged --out corners.yaml", "ds", nullptr, "staged {ds} --out {ds}/corners.yaml", 1, {"is an input of this command"}});
  k.push_back({"calibrate report onto calibration", "ds", nullptr, "calibrate {ds} --out {out} --report {out}", 1, {"is an input"}});
  k.push_back({"correct-depth into the maps' folder", "ds", nullptr, "correct-depth {calib} {ds}/depth/000.png --out {ds}/depth", 1,
               {"is an input of this command"}});
  k.push_back({"import onto its own file", "ds", [](const std::string& d) {
                 test::Run(test::RigcalBinary() + " export " + d + "/calib.yaml --format kalibr --out " + d + "/k");
               }, "import {dir}/k/camchain.yaml --format kalibr --out {dir}/k/camchain.yaml", 1, {"camchain.yaml"}});
  // --- usage ------------------------------------------------------------------------------------
  k.push_back({"unknown command", "", nullptr, "frobnicate", 2, {"unknown command"}});
  k.push_back({"calibrate without --out", "ds", nullptr, "calibrate {ds}", 2, {"--out"}});
  k.push_back({"flag of another command", "ds", nullptr, "info {ds} --seed 3", 2, {"--seed is not a flag of this command"}});
  k.push_back({"bad loss", "ds", nullptr, "calibrate {ds} --out {out} --corner_loss tukey", 2, {"huber or cauchy"}});
  k.push_back({"depth_step 0", "ds", nullptr, "calibrate {ds} --out {out} --depth_step_px 0", 2, {"depth_step"}});
  k.push_back({"herrera on mm depth", "ds", nullptr, "calibrate {ds} --out {out} --depth_model herrera", 2, {"herrera"}});
  k.push_back({"unknown depth model", "ds", nullptr, "calibrate {ds} --out {out} --depth_model cubic", 2, {"--depth_model"}});
  k.push_back({"unknown hold", "ds", nullptr, "calibrate {ds} --out {out} --hold lens", 2, {"lens"}});
  k.push_back({"start unknown", "ds", nullptr, "calibrate {ds} --out {out} --start magic", 2, {"--start"}});
  k.push_back({"export format unknown", "ds", nullptr, "export {calib} --format colmap --out {out}", 2, {"--format"}});
  k.push_back({"import format unknown", "ds", nullptr, "import {calib} --format colmap --out {out}", 2, {"--format"}});
  k.push_back({"check tolerance negative", "ds", nullptr, "check {calib} {ds} --tolerance -1", 2, {"--tolerance"}});
  k.push_back({"simulate unknown scenario", "", nullptr, "simulate --scenario {dir}/none.yaml --out {out}", 1, {"none.yaml"}});
  k.push_back({"study --realizations 1e9", "", [](const std::string& d) {
                 test::WriteText(d + "/s.yaml", "%YAML:1.0\n---\nname: s\nscenario: " + test::ScenarioPath("pinhole-stereo") + "\nrealizations: 2\n");
               }, "study --spec {dir}/s.yaml --out {out} --realizations 1000000000", 2, {"realizations"}});
  k.push_back({"study --shard 0/3", "", [](const std::string& d) {
                 test::WriteText(d + "/s.yaml", "%YAML:1.0\n---\nname: s\nscenario: " + test::ScenarioPath("pinhole-stereo") + "\nrealizations: 2\n");
               }, "study --spec {dir}/s.yaml --out {out} --shard 0/3", 2, {"--shard"}});
  // --- study specs and scenarios ---------------------------------------------------------------
  auto spec_case = [&](const std::string& name, const std::string& body, std::vector<std::string> words) {
    k.push_back({name, "", [=](const std::string& d) {
                   test::WriteText(d + "/s.yaml", "%YAML:1.0\n---\nname: s\nscenario: " + test::ScenarioPath("pinhole-stereo") + "\n" + body);
                 }, "study --spec {dir}/s.yaml --out {out}", 1, words});
  };
  spec_case("unknown setting", "set: { colour: 3 }\n", {"s.yaml", "colour"});
  spec_case("realizations 0", "realizations: 0\n", {"s.yaml", "realizations"});
  spec_case("realizations 1e12", "realizations: 1000000000000\n", {"s.yaml", "realizations"});
  spec_case("sweep product huge", "sweep:\n   pixel_noise_px: [ 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0 ]\n   board_frames: [ 5, 6, 7, 8, 9, 10, 11, 12, 13, 14 ]\nrealizations: 200000\n",
            {"s.yaml"});
  spec_case("empty sweep list", "sweep:\n   pixel_noise_px: [ ]\n", {"s.yaml", "pixel_noise_px"});
  spec_case("setting of the wrong kind", "set: { method: 3 }\n", {"s.yaml", "method"});
  spec_case("method unknown", "set: { method: magic }\n", {"s.yaml", "magic"});
  spec_case("negative noise", "set: { pixel_noise_px: -1 }\n", {"s.yaml", "pixel_noise_px"});
  spec_case("duplicate key", "realizations: 2\nrealizations: 3\n", {"s.yaml", "given twice"});
  k.push_back({"study spec scenario missing", "", [](const std::string& d) {
                 test::WriteText(d + "/s.yaml", "%YAML:1.0\n---\nname: s\nscenario: " + d + "/none.yaml\n");
               }, "study --spec {dir}/s.yaml --out {out}", 1, {"none.yaml"}});
  auto scenario_case = [&](const std::string& name, const std::string& from, const std::string& to, std::vector<std::string> words) {
    k.push_back({name, "", [=](const std::string& d) {
                   test::WriteText(d + "/sc.yaml", test::ReadText(test::ScenarioPath("default")));
                   Replace(d + "/sc.yaml", from, to);
                 }, "simulate --scenario {dir}/sc.yaml --out {out}", 1, words});
  };
  scenario_case("scenario board count negative", "count: 30", "count: -3", {"sc.yaml", "count"});
  scenario_case("scenario board count huge", "count: 30", "count: 1000000000", {"sc.yaml", "count"});
  scenario_case("scenario supersample 1000", "supersample: 4", "supersample: 1000", {"sc.yaml", "supersample"});
  scenario_case("scenario ir width 1e9", "width: 640", "width: 1000000000", {"sc.yaml", "width"});
  scenario_case("scenario fx negative", "fx: 570.3", "fx: -570.3", {"sc.yaml"});
  scenario_case("scenario distance range reversed", "distance_mm: [ 500., 2000. ]", "distance_mm: [ 2000., 500. ]", {"sc.yaml", "distance_mm"});
  scenario_case("scenario depth range reversed", "range_mm: [ 400., 4000. ]", "range_mm: [ 4000., 400. ]", {"sc.yaml", "range_mm"});
  scenario_case("scenario noise NaN", "noise_mm_at_1m: 0.8", "noise_mm_at_1m: .nan", {"sc.yaml", "noise_mm_at_1m"});
  scenario_case("scenario duplicate key", "   shift_v: 0.\n", "   shift_v: 0.\n   shift_v: 1.\n", {"sc.yaml", "given twice"});
  // --- imports ----------------------------------------------------------------------------------
  auto import_case = [&](const std::string& name, const std::string& file, const std::string& text, const std::string& format,
                         std::vector<std::string> words, const std::string& flags = "") {
    k.push_back({name, "", [=](const std::string& d) { test::WriteText(d + "/" + file, text); },
                 "import {dir}/" + file + " --format " + format + " --out {out}" + flags, 1, words});
  };
  import_case("kalibr omni", "camchain.yaml", "cam0:\n  camera_model: omni\n  intrinsics: [1, 2, 3, 4, 5]\n", "kalibr", {"camchain.yaml", "omni"});
  import_case("kalibr no cam0", "camchain.yaml", "cam9:\n  camera_model: pinhole\n", "kalibr", {"camchain.yaml", "cam0"});
  import_case("kalibr not YAML", "camchain.yaml", "cam0: [ {", "kalibr", {"camchain.yaml", "not valid YAML"});
  import_case("kalibr intrinsics 3", "camchain.yaml",
              "cam0:\n  camera_model: pinhole\n  intrinsics: [1, 2, 3]\n  resolution: [640, 480]\n", "kalibr", {"camchain.yaml", "intrinsics"});
  import_case("ros missing", "left.yaml", "", "ros", {"left.yaml"});
  import_case("ros skew", "left.yaml",
              "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [500, 3, 320, 0, 500, 240, 0, 0, 1]\n"
              "distortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0, 0, 0, 0, 0]\n"
              "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\nprojection_matrix:\n  rows: 3\n  cols: 4\n"
              "  data: [500, 0, 320, 0, 0, 500, 240, 0, 0, 0, 1, 0]\n",
              "ros", {"left.yaml", "skew"});
  import_case("opencv without size", "intrinsics.yml", "%YAML:1.0\n---\nM1: [ 1 ]\n", "opencv", {"intrinsics.yml", "--width"});
  import_case("opencv M1 not a matrix", "intrinsics.yml", "%YAML:1.0\n---\nM1: 3\n", "opencv", {"intrinsics.yml", "M1"}, " --width 640 --height 480");
  return k;
}

}  // namespace
}  // namespace rigcal
