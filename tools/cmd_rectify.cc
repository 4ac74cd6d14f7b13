// rigcal rectify CALIB [IMAGES...] --out DIR: the stereo pair's rectification, and rectified images.
#include <filesystem>
#include <iostream>

#include <gflags/gflags.h>
#include <glog/logging.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/atomic_file.h"
#include "io/calibration_file.h"
#include "io/error.h"
#include "io/rectification.h"
#include "tools/command.h"

DEFINE_double(balance, 0.0, "rectification balance in [0, 1]: 0 keeps valid pixels only, 1 the whole field of view "
                            "(fisheye: cv::fisheye::stereoRectify's balance; pinhole: cv::stereoRectify's alpha)");
DEFINE_double(fov_scale, 1.0, "fisheye rectification: divides the new focal length (> 1 widens the view)");
DEFINE_string(camera, "", "rectify: which camera the images are from (left or right); by default their folder's name");
DECLARE_string(out);
DECLARE_int32(threads);

namespace rigcal {
namespace {

int RunRectify(const std::vector<std::string>& args) {
  if (args.empty()) return UsageError("rectify", "expects CALIB and optionally images");
  if (FLAGS_out.empty()) return UsageError("rectify", "--out DIR is required");
  if (!FLAGS_camera.empty() && FLAGS_camera != "left" && FLAGS_camera != "right")
    return UsageError("rectify", "--camera must be left or right");
  const RigCalibration calib = ReadCalibration(args[0]);
  Rectification rect;
  try {
    rect = ComputeRectification(calib, FLAGS_balance, FLAGS_fov_scale);
  } catch (const Error& e) {
    throw Error(args[0], e.what());
  }
  const std::vector<std::string> images(args.begin() + 1, args.end());
  // Which camera each image is from: --camera, else its folder (left/ or right/ as in a dataset).
  std::vector<std::string> camera(images.size());
  for (size_t i = 0; i < images.size(); ++i) {
    camera[i] = FLAGS_camera.empty() ? std::filesystem::path(images[i]).parent_path().filename().string() : FLAGS_camera;
    if (camera[i] != "left" && camera[i] != "right")
      return UsageError("rectify", images[i] + " is not in a folder named left or right; say which with --camera");
  }
  MakeDirectories(FLAGS_out);
  const std::string rect_path = (std::filesystem::path(FLAGS_out) / "rectification.yaml").string();
  // Written last, and not at all when every image failed: a failed run leaves an earlier
  // rectification.yaml as it was.
  auto write_rectification = [&] {
    WriteRectification(rect_path, rect);
    std::cout << "wrote " << rect_path << ": " << rect.size.width << "x" << rect.size.height << ", f " << rect.FocalPx()
              << " px, baseline " << rect.BaselineMm() << " mm\n";
  };
  if (images.empty()) {
    write_rectification();
    return 0;
  }
  std::map<std::string, std::pair<cv::Mat, cv::Mat>> maps;
  for (const char* name : {"left", "right"}) {
    if (std::find(camera.begin(), camera.end(), name) == camera.end()) continue;
    const bool is_left = std::string(name) == "left";
    RectificationMaps(calib.cameras.at(name), is_left ? rect.R1 : rect.R2, is_left ? rect.P1 : rect.P2, rect.size,
                      &maps[name].first, &maps[name].second);
    MakeDirectories((std::filesystem::path(FLAGS_out) / name).string());
  }
  const int failed = ForEachInputFile("rectify", images, [&](int i) {
    const cv::Mat img = cv::imread(images[i], cv::IMREAD_UNCHANGED);
    if (img.empty()) throw Error(images[i], "cannot be read as an image");
    const Camera& cam = calib.cameras.at(camera[i]);
    if (img.cols != cam.width || img.rows != cam.height)
      throw Error(images[i], "is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) + " but the " + camera[i] +
                                 " camera is " + std::to_string(cam.width) + "x" + std::to_string(cam.height));
    cv::Mat out;
    cv::remap(img, out, maps[camera[i]].first, maps[camera[i]].second, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    const std::filesystem::path name = std::filesystem::path(images[i]).filename();
    WriteImageAtomically((std::filesystem::path(FLAGS_out) / camera[i] / name).replace_extension(".png").string(), out);
  });
  if (failed < static_cast<int>(images.size())) write_rectification();
  std::cout << "rectified " << images.size() - failed << " of " << images.size() << " images into " << FLAGS_out << "\n";
  return failed > 0 ? 1 : 0;
}

const CommandRegistrar kRegister({"rectify", "the stereo pair's rectification (R1 R2 P1 P2 Q) and rectified images",
                                  "usage: rigcal rectify CALIB [IMAGES...] --out DIR [--balance B] [--fov_scale F]\n\n"
                                  "Writes DIR/rectification.yaml (OpenCV FileStorage: image and map sizes, balance,\n"
                                  "fov_scale, R1, R2, P1, P2, Q, baseline_mm) and DIR/left/<name>.png, DIR/right/<name>.png.\n"
                                  "An image's camera is its folder's name (left/ or right/, as in a dataset) or --camera.\n"
                                  "An image that cannot be read or has the wrong size is reported and skipped (exit status 1).",
                                  {"out", "threads", "balance", "fov_scale", "camera"}, RunRectify});

}  // namespace
}  // namespace rigcal
