// `herrera`: a capture folder of Herrera et al.'s Kinect calibration toolbox: NNNN-c1.jpg colour
// images (any size; c2, c3 ... of further colour cameras are not read), NNNN-d.pgm raw Kinect
// disparity (P5, 16-bit big-endian, 2047 = none); a -d.pgm without a -c1 image is a wall (a flat
// surface filling the view). The rightmost 8 columns of a Kinect v1 disparity map carry no
// measurement: the conversion marks them 2047. Writes left/ (the colour images as they are), depth/
// and wall/ (16-bit PNG) and dataset.yaml: a colour camera and a depth-only sensor with raw disparity
// (docs/conventions.md, "Depth-only sensors").
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "io/atomic_file.h"
#include "io/capture_format.h"
#include "io/dataset.h"
#include "io/detect.h"
#include "io/error.h"
#include "io/pgm.h"

namespace fs = std::filesystem;

namespace rigcal {
namespace {

constexpr int kInvalid = 2047;
constexpr int kDeadColumns = 8;

struct Frame {
  std::string colour, depth;  // paths; colour empty for a wall
};

std::map<std::string, Frame> ListFrames(const std::string& capture, std::vector<std::string>* notes) {
  std::map<std::string, Frame> frames;
  std::error_code ec;
  if (!fs::is_directory(capture, ec)) throw Error(capture, "not a capture folder (no such directory)");
  std::set<std::string> other_cameras;
  for (const auto& e : fs::directory_iterator(capture, ec)) {
    const std::string name = e.path().filename().string();
    const size_t dash = name.find('-');
    if (dash == std::string::npos || !e.is_regular_file(ec)) continue;
    const std::string stem = name.substr(0, dash), rest = name.substr(dash + 1);
    if (rest == "d.pgm") frames[stem].depth = e.path().string();
    else if (rest.rfind("c1.", 0) == 0) frames[stem].colour = e.path().string();
    else if (rest.size() > 1 && rest[0] == 'c' && std::isdigit(static_cast<unsigned char>(rest[1]))) other_cameras.insert(rest.substr(0, 2));
  }
  for (const auto& c : other_cameras) notes->push_back(capture + ": images of colour camera " + c + " are not read (rigcal takes c1 as left)");
  return frames;
}

class HerreraCapture : public CaptureFormat {
 public:
  std::string Name() const override { return "herrera"; }
  std::string Description() const override {
    return "Herrera et al.'s toolbox folder: NNNN-c1.jpg colour, NNNN-d.pgm raw disparity (16-bit big-endian), -d.pgm alone = wall";
  }
  void Convert(const std::string& capture, const std::string& out, const CaptureOptions& o, std::vector<std::string>* notes) const override {
    const std::map<std::string, Frame> frames = ListFrames(capture, notes);
    int colour_frames = 0, depth_frames = 0;
    for (const auto& [stem, f] : frames) colour_frames += !f.colour.empty(), depth_frames += !f.depth.empty();
    if (colour_frames > 0 && depth_frames == 0)
      throw Error(capture, std::to_string(colour_frames) + " colour images (NNNN-c1.*) but no disparity map (NNNN-d.pgm): nothing to calibrate the depth with");
    if (colour_frames == 0) throw Error(capture, "no colour image (NNNN-c1.jpg): not a Herrera toolbox capture folder");
    ConversionFolder dir(out);
    for (const char* sub : {"left", "depth", "wall"}) MakeDirectories(dir / sub);
    cv::Size colour_size, depth_size;
    int boards = 0, found = 0, walls = 0;
    for (const auto& [stem, f] : frames) {
      const bool wall = f.colour.empty();
      if (wall ? !o.walls : !Wanted(o, stem)) continue;
      if (!wall) {
        const cv::Mat img = cv::imread(f.colour, cv::IMREAD_GRAYSCALE);
        if (img.empty()) {
          notes->push_back(f.colour + ": cannot be read as an image; frame " + stem + " skipped");
          continue;
        }
        if (colour_size.area() > 0 && img.size() != colour_size) {
          notes->push_back(f.colour + ": " + std::to_string(img.cols) + "x" + std::to_string(img.rows) + ", the other colour images are " +
                           std::to_string(colour_size.width) + "x" + std::to_string(colour_size.height) + "; frame " + stem + " skipped");
          continue;
        }
        colour_size = img.size();
        found += DetectChessboard(img, o.board).found;
      }
      cv::Mat1w d;
      if (!f.depth.empty()) {
        try {
          d = ReadPgm16(f.depth);
        } catch (const Error& e) {
          notes->push_back(std::string(e.what()) + "; frame " + stem + (wall ? " (a wall)" : "") + " " + (wall ? "skipped" : "has no depth"));
        }
        if (!d.empty() && depth_size.area() > 0 && d.size() != depth_size) {
          notes->push_back(f.depth + ": a disparity map of another size than the others; frame " + stem + " has no depth");
          d.release();
        }
      }
      if (wall && d.empty()) continue;
      if (!d.empty()) {
        depth_size = d.size();
        long masked = 0;
        for (int v = 0; v < d.rows; ++v)
          for (int u = std::max(0, d.cols - kDeadColumns); u < d.cols; ++u) masked += d(v, u) != kInvalid, d(v, u) = kInvalid;
        if (masked > 0) notes->push_back(f.depth + ": " + std::to_string(masked) + " values in the rightmost 8 columns (no measurement on a Kinect v1) set to 2047");
        WriteImageAtomically(dir / ((wall ? "wall/" : "depth/") + stem + ".png"), d);
      }
      if (!wall) {
        std::error_code ec;
        fs::copy_file(f.colour, dir / ("left/" + stem + fs::path(f.colour).extension().string()), ec);
        if (ec) throw Error(f.colour, "cannot be copied into the dataset (" + ec.message() + ")");
        ++boards;
      } else {
        ++walls;
      }
    }
    if (boards == 0) throw Error(capture, "no board frame left to convert (--stems, or every colour image failed)");
    if (depth_size.area() == 0) throw Error(capture, "no disparity map could be read (see the messages above)");
    if (found == 0)
      throw Error(capture, "no colour image shows a " + std::to_string(o.board.cols) + "x" + std::to_string(o.board.rows) +
                               " chessboard (inner corners): do --cols and --rows match the board?");
    if (found < boards) notes->push_back(std::to_string(boards - found) + " of " + std::to_string(boards) + " colour images show no complete board");
    std::ostringstream ir;
    ir << "ir:   { model: pinhole, width: " << depth_size.width << ", height: " << depth_size.height << " }";
    WriteFileAtomically(dir / "dataset.yaml",
                        DatasetYaml(o.board, {"left: { model: pinhole }", ir.str()}, "depth: { encoding: kinect_disparity, invalid: 2047 }"));
    dir.Commit();
    notes->push_back("converted " + std::to_string(boards) + " board frames and " + std::to_string(walls) + " walls of " + capture + " into " + out);
  }
};

}  // namespace

std::unique_ptr<CaptureFormat> MakeHerreraCapture() { return std::make_unique<HerreraCapture>(); }

}  // namespace rigcal
