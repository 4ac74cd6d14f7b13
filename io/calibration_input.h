// What the solvers work on, independent of where it came from: the rig's description, corner
// observations per camera and stem, and the depth maps of board and wall frames. Built from a
// dataset folder (detecting corners when corners.yaml is absent) or straight from the simulator
// (studies never touch the disk).
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "io/corners_file.h"
#include "io/dataset.h"
#include "io/detect.h"
#include "io/spheres_file.h"

namespace rigcal {

struct SimulatedDataset;

struct CalibrationInput {
  DatasetSpec spec;
  std::map<std::string, cv::Size> image_sizes;  // per camera
  std::vector<CornerObservation> corners;       // complete boards (partial observations are dropped)
  std::vector<std::pair<std::string, cv::Mat1w>> board_depth;  // (stem, raw depth map)
  std::vector<std::pair<std::string, cv::Mat1w>> wall_depth;
  // A sphere target (spec.sphere_radius_mm > 0): outline points per camera and stem, and the depth
  // map of each sphere frame.
  std::vector<SphereObservation> spheres;
  std::vector<std::pair<std::string, cv::Mat1w>> sphere_depth;
  std::vector<std::string> problems;             // frames left out, each naming its file and why
  std::vector<std::string> notes;                // what was done to the data (images stretched, boards renumbered)
  std::string source;                            // dataset folder or "simulation <scenario> seed N"
  // A fresh detection to cache as corners.yaml once the command has succeeded (CommitCornerCache).
  std::string pending_cache_path;
  std::vector<CornerObservation> pending_cache;

  const CornerObservation* Find(const std::string& camera, const std::string& stem) const;
  // Stems with complete boards in all the given cameras, sorted.
  std::vector<std::string> StemsWith(const std::vector<std::string>& cameras) const;
  bool HasCamera(const std::string& camera) const { return spec.cameras.count(camera) > 0; }
};

// Why a raw depth map carries no depth ("" when it does): no pixel with a measurement, or one value
// everywhere (a saturated or stuck sensor: all 65535 made a shift of 305748 px once).
std::string DepthMapProblem(const cv::Mat1w& raw, const DepthMeasurement& m);

struct InputOptions {
  DetectOptions detect;
  bool use_corner_cache = true;  // read corners.yaml when present, else detect (and write it)
  bool write_corner_cache = true;
  int threads = 0;
};

// Throws rigcal::Error for dataset-level problems; frame-level ones end up in `problems`. A fresh
// detection is not written: the command calls CommitCornerCache when it has succeeded.
CalibrationInput InputFromDataset(const Dataset& ds, const InputOptions& options = {});
// Writes the detection InputFromDataset made (if any) as the dataset's corners.yaml, atomically.
void CommitCornerCache(const CalibrationInput& in);
// From simulated data in memory: its noisy observations (observation level) or detections in its
// rendered images (image level).
CalibrationInput InputFromSimulation(const SimulatedDataset& sim, const InputOptions& options = {});

}  // namespace rigcal
