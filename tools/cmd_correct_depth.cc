// rigcal correct-depth CALIB DEPTH... --out DIR: Z' = Z + f(Z) D(u, v) for each depth map.
#include <filesystem>
#include <iostream>
#include <mutex>

#include <gflags/gflags.h>
#include <glog/logging.h>

#include "io/atomic_file.h"
#include "io/calibration_file.h"
#include "io/dataset.h"
#include "io/error.h"
#include "io/parallel.h"
#include "solver/apply/apply.h"
#include "tools/command.h"

DECLARE_string(out);
DECLARE_int32(threads);

namespace rigcal {
namespace {

int RunCorrectDepth(const std::vector<std::string>& args) {
  if (args.size() < 2) return UsageError("correct-depth", "expects CALIB and at least one DEPTH map");
  if (FLAGS_out.empty()) return UsageError("correct-depth", "--out DIR is required");
  const RigCalibration calib = ReadCalibration(args[0]);
  if (!calib.depth) throw Error(args[0], "the calibration has no depth model");
  const std::vector<std::string> maps(args.begin() + 1, args.end());
  {
    std::vector<std::string> inputs = maps;
    inputs.push_back(args[0]);
    for (const auto& m : maps)
      RefuseToOverwrite((std::filesystem::path(FLAGS_out) / std::filesystem::path(m).filename()).replace_extension(".png").string(), inputs);
  }
  MakeDirectories(FLAGS_out);
  std::mutex out_mutex;
  const int failed = ForEachInputFile("correct-depth", maps, [&](int i) {
    const std::string out = (std::filesystem::path(FLAGS_out) / std::filesystem::path(maps[i]).filename()).replace_extension(".png").string();
    const cv::Mat1w raw = ReadDepthMap(maps[i]);
    CheckDepthMapSize(calib, raw.size());
    const CorrectedDepth c = CorrectDepthMap(*calib.depth, raw);
    WriteImageAtomically(out, c.depth);
    if (c.out_of_range > 0) {
      std::lock_guard<std::mutex> lock(out_mutex);
      std::cerr << maps[i] << ": " << c.out_of_range << " pixels left the 16-bit range after correction; written as 0\n";
    }
  });
  std::cout << "corrected " << maps.size() - failed << " of " << maps.size() << " depth maps into " << FLAGS_out << "\n";
  return failed > 0 ? 1 : 0;
}

const CommandRegistrar kRegister({"correct-depth", "apply the calibration's depth model (e.g. Z' = Z + f(Z) D(u, v)) to depth maps",
                                  "usage: rigcal correct-depth CALIB DEPTH... --out DIR\n\n"
                                  "Raw values (depth in the calibration's unit, or Kinect disparity) become corrected depth.\n"
                                  "Writes DIR/<name>.png, 16-bit millimetres; no measurement is 0. A map that\n"
                                  "cannot be read or has the wrong size is reported and skipped (exit status 1).",
                                  {"out", "threads"}, RunCorrectDepth});

}  // namespace
}  // namespace rigcal
