// `iai_kinect2`: a folder recorded by iai_kinect2's kinect2_calibration (record color / ir / sync):
// NNNN_color.png (colour-only frames), NNNN_ir.png with NNNN_depth.png (IR frames), and
// NNNN_sync_color.png, NNNN_sync_ir.png, NNNN_sync_depth.png (both at one moment). IR is 16-bit
// (512x424 on a Kinect v2), depth in millimetres on the IR grid (0 = none); *_grey_ir.png and the
// *_points.yaml corner files are the tool's own and not read (rigcal detects again). Stems: sNNNN for
// sync frames, cNNNN colour-only, iNNNN IR-only. Writes left/, ir/, depth/ and dataset.yaml (a colour
// camera, an IR camera whose depth comes from the same sensor: no shift between them is expected).
#include <filesystem>
#include <map>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "io/atomic_file.h"
#include "io/capture_format.h"
#include "io/dataset.h"
#include "io/error.h"

namespace fs = std::filesystem;

namespace rigcal {
namespace {

struct Frame {
  std::string colour, ir, depth;
};

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

class IaiKinect2Capture : public CaptureFormat {
 public:
  std::string Name() const override { return "iai_kinect2"; }
  std::string Description() const override {
    return "kinect2_calibration's recordings: NNNN[_sync]_color.png, NNNN[_sync]_ir.png (16-bit), NNNN[_sync]_depth.png (mm)";
  }
  void Convert(const std::string& capture, const std::string& out, const CaptureOptions& o, std::vector<std::string>* notes) const override {
    std::error_code ec;
    if (!fs::is_directory(capture, ec)) throw Error(capture, "not a capture folder (no such directory)");
    std::map<std::string, Frame> frames;
    for (const auto& e : fs::directory_iterator(capture, ec)) {
      const std::string name = e.path().filename().string();
      if (!e.is_regular_file(ec) || EndsWith(name, "_grey_ir.png")) continue;
      const bool sync = name.find("_sync_") != std::string::npos;
      const std::string number = name.substr(0, name.find('_'));
      const std::string stem = (sync ? "s" : "") + number;
      if (EndsWith(name, "_color.png")) frames[stem].colour = e.path().string();
      else if (EndsWith(name, "_ir.png")) frames[stem].ir = e.path().string();
      else if (EndsWith(name, "_depth.png")) frames[stem].depth = e.path().string();
    }
    std::map<std::string, Frame> named;  // colour-only frames become cNNNN, IR-only iNNNN
    for (auto& [stem, f] : frames) {
      if (stem[0] == 's') named[stem] = f;
      else if (!f.colour.empty() && f.ir.empty()) named["c" + stem] = f;
      else if (f.colour.empty() && !f.ir.empty()) named["i" + stem] = f;
      else named["s" + stem] = f;
    }
    if (named.empty()) throw Error(capture, "no NNNN_color.png, NNNN_ir.png or NNNN_sync_*.png: not a kinect2_calibration recording");
    ConversionFolder dir(out);
    for (const char* sub : {"left", "ir", "depth"}) MakeDirectories(dir / sub);
    int taken = 0, with_depth = 0, colour = 0, ir = 0;
    cv::Size ir_size;
    for (const auto& [stem, f] : named) {
      if (!Wanted(o, stem)) continue;
      auto copy = [&](const std::string& from, const std::string& to) {
        fs::copy_file(from, dir / to, ec);
        if (ec) throw Error(from, "cannot be copied into the dataset (" + ec.message() + ")");
      };
      if (!f.ir.empty()) {
        const cv::Mat img = cv::imread(f.ir, cv::IMREAD_UNCHANGED);
        if (img.empty() || img.channels() != 1) {
          notes->push_back(f.ir + ": not a single-channel image; its IR is left out");
        } else {
          ir_size = img.size();
          copy(f.ir, "ir/" + stem + ".png");
          ++ir;
        }
      }
      if (!f.depth.empty()) {
        const cv::Mat d = cv::imread(f.depth, cv::IMREAD_UNCHANGED);
        if (d.type() != CV_16UC1) {
          notes->push_back(f.depth + ": not a 16-bit depth map; its depth is left out");
        } else {
          copy(f.depth, "depth/" + stem + ".png");
          ++with_depth;
        }
      }
      if (!f.colour.empty()) {
        copy(f.colour, "left/" + stem + ".png");
        ++colour;
      }
      ++taken;
    }
    if (taken == 0) throw Error(capture, "no frame left to convert (--stems?)");
    if (ir == 0) throw Error(capture, "no IR image could be taken: iai_kinect2's depth needs its IR camera");
    std::vector<std::string> cams;
    if (colour > 0) cams.push_back("left: { model: pinhole }");
    cams.push_back("ir:   { model: pinhole }");
    WriteFileAtomically(dir / "dataset.yaml", DatasetYaml(o.board, cams, with_depth > 0 ? "depth: { unit_mm: 1., invalid: 0 }" : ""));
    dir.Commit();
    notes->push_back("converted " + std::to_string(taken) + " frames (" + std::to_string(colour) + " colour, " + std::to_string(ir) + " IR, " +
                     std::to_string(with_depth) + " depth) of " + capture + " into " + out);
  }
};

}  // namespace

std::unique_ptr<CaptureFormat> MakeIaiKinect2Capture() { return std::make_unique<IaiKinect2Capture>(); }

}  // namespace rigcal
