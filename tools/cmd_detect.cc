// rigcal detect DATASET: find board corners in every image and cache them as DATASET/corners.yaml.
#include <filesystem>
#include <iostream>
#include <map>

#include <gflags/gflags.h>
#include <glog/logging.h>

#include "io/detect.h"
#include "io/error.h"
#include "tools/command.h"

DEFINE_string(detector, "sb", "corner detector: sb (findChessboardCornersSB) or classic (findChessboardCorners); both refined by cornerSubPix");
DEFINE_bool(refine, true, "refine corners with cornerSubPix (window a third of the corner spacing)");
DECLARE_int32(threads);

namespace rigcal {
namespace {

int RunDetect(const std::vector<std::string>& args) {
  if (args.size() != 1) return UsageError("detect", "expects exactly one DATASET folder");
  DetectOptions options;
  if (!ParseDetector(FLAGS_detector, &options.detector)) return UsageError("detect", "--detector must be sb or classic");
  options.refine = FLAGS_refine;
  const Dataset ds = LoadDataset(args[0]);
  for (const auto& p : ds.problems) LOG(WARNING) << p;
  int last = -1;
  DatasetDetection det = DetectDataset(ds, options, FLAGS_threads, [&](int done, int total) {
    const int tenth = done * 10 / total;
    if (tenth > last) {
      last = tenth;
      LOG(INFO) << "detect: " << done << "/" << total << " images";
    }
  });
  for (const auto& p : det.problems) LOG(WARNING) << p;
  const std::string path = (std::filesystem::path(args[0]) / "corners.yaml").string();
  KeepCornersOfUnreadableCameras(path, ds, &det);
  for (const auto& n : det.notes) std::cout << n << "\n";
  // No board in any image is a failed detection, not a result: an earlier corners.yaml stays.
  if (det.corners.empty())
    throw Error(args[0], "no complete " + std::to_string(ds.spec.board.cols) + "x" + std::to_string(ds.spec.board.rows) +
                             " board in any of " + std::to_string(det.images) + " images; " + path + " is not written");
  WriteCorners(path, ds.spec.board, det.corners);
  std::map<std::string, int> per_camera;
  for (const auto& o : det.corners) per_camera[o.camera]++;
  std::cout << "wrote " << path << ": " << det.corners.size() << " boards in " << det.images << " images";
  for (const auto& [cam, n] : per_camera) std::cout << ", " << cam << " " << n;
  std::cout << "; " << det.problems.size() << " images without a complete board\n";
  if (det.ambiguous > 0)
    std::cout << det.ambiguous << " boards are symmetric (cols + rows even): their corner 0 was taken nearest the image's top-left\n";
  return 0;
}

const CommandRegistrar kRegister({"detect", "find board corners in a dataset's images and cache them as corners.yaml",
                                  "usage: rigcal detect DATASET\n\n"
                                  "Detects the chessboard of dataset.yaml in every left, right and ir image, brings the\n"
                                  "corners into the board frame's order (CONTRACT.md) and writes DATASET/corners.yaml.\n"
                                  "Images without a complete board are reported and left out.",
                                  {"detector", "refine", "threads"}, RunDetect});

}  // namespace
}  // namespace rigcal
