// rigcal register CALIB DEPTH... --out DIR: depth maps corrected and registered into the rectified
// left view, with the matching disparity.
#include <chrono>
#include <filesystem>
#include <iostream>

#include <gflags/gflags.h>
#include <glog/logging.h>

#include "io/atomic_file.h"
#include "io/calibration_file.h"
#include "io/dataset.h"
#include "io/error.h"
#include "io/rectification.h"
#include "solver/apply/apply.h"
#include "tools/command.h"

DEFINE_double(max_step, 0.05, "register: neighbouring depths further apart than this fraction are a discontinuity");
DEFINE_bool(fill_holes, true, "register: fill single missing depth pixels inside a surface before resampling");
DECLARE_double(balance);
DECLARE_double(fov_scale);
DECLARE_string(out);
DECLARE_int32(threads);

namespace rigcal {
namespace {

int RunRegister(const std::vector<std::string>& args) {
  if (args.size() < 2) return UsageError("register", "expects CALIB and at least one DEPTH map");
  if (FLAGS_out.empty()) return UsageError("register", "--out DIR is required");
  const RigCalibration calib = ReadCalibration(args[0]);
  RegistrationOptions options;
  options.max_step = FLAGS_max_step;
  options.fill_holes = FLAGS_fill_holes;
  std::optional<DepthRegistration> reg;
  try {
    if (!calib.depth) throw Error("the calibration has no depth model");
    if (!calib.Has("right")) throw Error("the calibration has no right camera: the rectified left view needs the stereo pair");
    reg.emplace(calib, ComputeRectification(calib, FLAGS_balance, FLAGS_fov_scale), options);
  } catch (const Error& e) {
    throw Error(args[0], e.what());
  }
  const std::filesystem::path out(FLAGS_out);
  {
    std::vector<std::string> inputs(args.begin() + 1, args.end());
    inputs.push_back(args[0]);
    RefuseToOverwrite((out / "rectification.yaml").string(), inputs);
    for (size_t i = 1; i < args.size(); ++i) {
      const std::filesystem::path name = std::filesystem::path(args[i]).filename();
      RefuseToOverwrite((out / "depth" / name).replace_extension(".png").string(), inputs);
      RefuseToOverwrite((out / "disparity" / name).replace_extension(".tiff").string(), inputs);
    }
  }
  MakeDirectories((out / "depth").string());
  MakeDirectories((out / "disparity").string());
  const std::vector<std::string> maps(args.begin() + 1, args.end());
  const auto t0 = std::chrono::steady_clock::now();
  const int failed = ForEachInputFile("register", maps, [&](int i) {
    const std::filesystem::path name = std::filesystem::path(maps[i]).filename();
    thread_local cv::Mat1f depth_mm;  // reused from frame to frame
    reg->Register(ReadDepthMap(maps[i]), &depth_mm);
    cv::Mat1w depth(depth_mm.size(), uint16_t(0));
    for (int y = 0; y < depth.rows; ++y)
      for (int x = 0; x < depth.cols; ++x)
        if (depth_mm(y, x) > 0) depth(y, x) = cv::saturate_cast<uint16_t>(std::round(depth_mm(y, x)));
    WriteImageAtomically((out / "depth" / name).replace_extension(".png").string(), depth);
    WriteImageAtomically((out / "disparity" / name).replace_extension(".tiff").string(), reg->Disparity(depth_mm));
  });
  // The rectification is written last, and not when every map failed: a failed run leaves an
  // earlier rectification.yaml as it was.
  if (failed < static_cast<int>(maps.size())) WriteRectification((out / "rectification.yaml").string(), reg->rect());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "registered " << maps.size() - failed << " of " << maps.size() << " depth maps into " << FLAGS_out << " ("
            << reg->OutputSize().width << "x" << reg->OutputSize().height << ", " << maps.size() / seconds
            << " maps/s with reading and writing)\n";
  return failed > 0 ? 1 : 0;
}

const CommandRegistrar kRegister({"register", "register corrected depth maps into the rectified left view, with disparity",
                                  "usage: rigcal register CALIB DEPTH... --out DIR [--balance B] [--fov_scale F]\n\n"
                                  "Each depth map is corrected by the calibration's depth model, taken through the shift and the IR model\n"
                                  "into 3D, moved into the rectified left camera (T_left_ir, R1) and projected with P1.\n"
                                  "The depth image is resampled as a surface (two triangles per 2x2 pixels, the nearest\n"
                                  "surface wins, no triangle across a step larger than --max_step).\n"
                                  "Writes DIR/rectification.yaml, DIR/depth/<name>.png (16-bit, millimetres,\n"
                                  "0 = none) and DIR/disparity/<name>.tiff (32-bit float, f B / Z in px, 0 = none).\n"
                                  "A map that cannot be read or has the wrong size is reported and skipped (exit status 1).",
                                  {"out", "threads", "balance", "fov_scale", "max_step", "fill_holes"}, RunRegister});

}  // namespace
}  // namespace rigcal
