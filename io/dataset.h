// Loads a dataset folder (CONTRACT.md): dataset.yaml, the image folders matched by stem, corners.yaml.
// Dataset-level problems (missing or malformed dataset.yaml, unknown keys or models, depth without
// ir, a camera with neither images nor a size) throw rigcal::Error naming the file. Frame-level
// problems (unreadable or empty image, wrong size, depth map that is not 16-bit single channel)
// skip that frame of that sensor and are listed in Dataset::problems with the file named.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "io/corners_file.h"
#include "io/spheres_file.h"
#include "residuals/board.h"
#include "residuals/camera_models.h"
#include "residuals/depth_model.h"

namespace rigcal {

struct CameraSpec {
  CameraModelType model = CameraModelType::kPinhole;
  int width = 0;  // from dataset.yaml, else from the images
  int height = 0;
  std::vector<double> camera_matrix;  // optional start (a depth-only ir camera): 9 values, row major
};

struct DatasetSpec {
  BoardSpec board;
  std::map<std::string, CameraSpec> cameras;  // "left", "right", "ir"
  bool has_depth = false;
  DepthMeasurement depth;  // depth: { unit_mm, encoding, invalid } (residuals/depth_model.h)
  double sphere_radius_mm = 0.0;  // a sphere target's radius (issue 28); 0: no sphere frames
};

// Reads and checks dataset.yaml alone.
DatasetSpec ReadDatasetSpec(const std::string& path);

// The frames of one sensor folder: stem -> file, with the common image size.
struct SensorFrames {
  std::map<std::string, std::string> files;
  int width = 0;
  int height = 0;
  std::string type;  // e.g. "8-bit grey", "16-bit grey", "8-bit colour"
};

struct Dataset {
  std::string root;
  DatasetSpec spec;
  // Keys: camera names, "depth" and "wall"; only sensors of the rig (wall needs depth).
  std::map<std::string, SensorFrames> sensors;
  // Per sensor, files found but left out (unreadable, wrong size or type; `problems` names each).
  std::map<std::string, int> skipped;
  bool has_corners_file = false;
  std::vector<CornerObservation> corners;
  bool has_spheres_file = false;
  std::vector<SphereObservation> spheres;  // spheres.yaml (a sphere target); its stems are sphere frames
  std::vector<std::string> board_stems;  // every stem of a board sensor or of corners.yaml, sorted
  std::vector<std::string> problems;     // skipped frames and observations, each naming its file

  const SensorFrames* Sensor(const std::string& name) const {
    auto it = sensors.find(name);
    return it == sensors.end() ? nullptr : &it->second;
  }
  // Image size of a camera (from dataset.yaml or its images); 0x0 when unknown.
  cv::Size ImageSize(const std::string& camera) const;
  // A human-readable summary (what `rigcal info` prints).
  std::string Summary() const;
};

struct LoadOptions {
  bool read_images = true;  // decode every image to check it (false: trust file names)
  int threads = 0;          // 0 = all cores
};

Dataset LoadDataset(const std::string& root, const LoadOptions& options = {});
// Every file the dataset consists of (dataset.yaml, corners.yaml when present, each sensor's files):
// what no command may overwrite.
std::vector<std::string> DatasetFiles(const Dataset& ds);

// Reads a grey image: 8 or 16 bit single channel (colour is converted); 16 bits stay as they are; throws rigcal::Error naming the file.
cv::Mat ReadGreyImage(const std::string& path);
// Reads a depth map: must be 16-bit single channel; throws rigcal::Error naming the file.
cv::Mat1w ReadDepthMap(const std::string& path);

// What reading images frame after frame keeps between frames: the file's bytes and a decoded image,
// so that a stream of images of one size and type is read without allocating (docs/apply.md,
// "Streaming"). The same checks and errors as the functions above. The image handed out by one read
// lends its memory to the next but one: copy it to keep it beyond that.
struct ImageReadBuffer {
  std::vector<uchar> bytes;
  cv::Mat decoded;
};
void ReadGreyImage(const std::string& path, ImageReadBuffer* buffer, cv::Mat* grey);
// A .pgm is read whole as ReadDepthMap reads it (io/pgm.h), without the buffer.
void ReadDepthMap(const std::string& path, ImageReadBuffer* buffer, cv::Mat1w* depth);

}  // namespace rigcal
