// rigcal convert CAPTURE --format FORMAT --out DATASET: another tool's capture folder as a rigcal
// dataset folder (io/capture_format.h; formats in docs/real-data.md), for calibrate, check and staged.
#include <iostream>
#include <sstream>

#include <gflags/gflags.h>
#include <glog/logging.h>

#include "io/capture_format.h"
#include "io/error.h"
#include "tools/command.h"

DEFINE_int32(cols, 0, "convert: the board's inner corners along a row (the capture does not record the board)");
DEFINE_int32(rows, 0, "convert: the board's inner corners along a column");
DEFINE_double(square_mm, 0.0, "convert: the board's square size, mm");
DEFINE_string(stems, "", "convert: comma-separated frames to take, e.g. 0000,0002 (default: all; walls are always taken)");
DEFINE_bool(walls, true, "convert: take the wall frames (depth without a colour image) too");
DECLARE_string(format);
DECLARE_string(out);

namespace rigcal {
namespace {

int RunConvert(const std::vector<std::string>& args) {
  if (args.size() != 1) return UsageError("convert", "expects exactly one CAPTURE folder");
  const CaptureFormat* format = FindCaptureFormat(FLAGS_format);
  if (!format) {
    std::string names;
    for (const auto& n : CaptureFormatNames()) names += (names.empty() ? "" : ", ") + n;
    return UsageError("convert", "--format must be one of " + names);
  }
  if (FLAGS_out.empty()) return UsageError("convert", "--out DATASET (a new folder) is required");
  if (FLAGS_cols < 2 || FLAGS_rows < 2 || FLAGS_cols > 100 || FLAGS_rows > 100 || !(FLAGS_square_mm > 0 && FLAGS_square_mm < 1e4))
    return UsageError("convert", "--cols and --rows (inner corners, 2-100) and --square_mm (mm) describe the board and are required");
  CaptureOptions o;
  o.board.cols = FLAGS_cols, o.board.rows = FLAGS_rows, o.board.square_mm = FLAGS_square_mm;
  for (std::stringstream s(FLAGS_stems); s.good();) {
    std::string stem;
    std::getline(s, stem, ',');
    if (!stem.empty()) o.stems.push_back(stem);
  }
  o.walls = FLAGS_walls;
  std::vector<std::string> notes;
  format->Convert(args[0], FLAGS_out, o, &notes);
  for (size_t i = 0; i + 1 < notes.size(); ++i) LOG(WARNING) << "convert " << format->Name() << ": " << notes[i];
  if (!notes.empty()) std::cout << notes.back() << "\n";
  return 0;
}

std::string Help() {
  std::string s =
      "usage: rigcal convert CAPTURE --format FORMAT --cols C --rows R --square_mm S --out DATASET\n\n"
      "Writes another tool's capture folder as a rigcal dataset folder (a new folder, written whole or not at\n"
      "all), for rigcal calibrate, check and staged. --stems takes some frames only (e.g. the even ones for\n"
      "calibration and the odd ones for rigcal check). Formats:\n";
  for (const auto& n : CaptureFormatNames()) s += "  " + n + ": " + FindCaptureFormat(n)->Description() + "\n";
  return s + "Conventions per format: docs/real-data.md.";
}

const CommandRegistrar kRegister({"convert", "turn a capture folder of Herrera's toolbox or iai_kinect2 into a dataset", Help(),
                                  {"format", "out", "cols", "rows", "square_mm", "stems", "walls"}, RunConvert});

}  // namespace
}  // namespace rigcal
