// Chessboard corner detection with OpenCV, brought into the board frame's corner order of
// CONTRACT.md (corner 0 has the black outer square; index i + j * cols), whatever order the detector
// returned.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "residuals/board.h"

namespace rigcal {

enum class Detector {
  kSectorBased,  // cv::findChessboardCornersSB (CALIB_CB_EXHAUSTIVE on a retry)
  kClassic,      // cv::findChessboardCorners
};
bool ParseDetector(const std::string& name, Detector* d);
const char* DetectorName(Detector d);

// Defaults chosen by measurement on the default scenario's rendered images (docs/detection.md):
// SB then cornerSubPix with a window of a third of the corner spacing (at most 7) was the most
// accurate and as fast as SB alone.
struct DetectOptions {
  Detector detector = Detector::kSectorBased;
  bool refine = true;  // cv::cornerSubPix after the detector
};

struct Detection {
  bool found = false;
  std::string preprocessing;             // what was done to the image before it was found ("" when nothing)
  std::string problem;                   // why not found
  std::vector<Eigen::Vector2d> points;   // all cols*rows corners in index order when found
  bool order_ambiguous = false;          // board symmetric under 180 deg (cols + rows even)
};

// 8 bits for the detector. A 16-bit image that uses under a quarter of its range (a projector-lit or
// ToF IR stream: dark, with saturated speckles) is stretched from its 0.5th to its 99.5th percentile,
// and `note` says so; other 16-bit images are divided by 257 as before.
cv::Mat GreyTo8Bit(const cv::Mat& grey, std::string* note);

// On GreyTo8Bit's image; `preprocessing` says what that did.
Detection DetectChessboard(const cv::Mat& grey, const BoardSpec& board, const DetectOptions& options = {});

// Reorders corners given in OpenCV's row-major order (cols per row, any start) into the board
// frame's order: keeps right-handed orderings (the board's front faces the camera), then picks the
// one whose corner 0 has the black square (CONTRACT.md). When colour cannot decide (cols + rows
// even) the ordering whose corner 0 lies nearest the image's top-left is chosen, which agrees
// across cameras of a rig that are not rolled against each other. Returns false when no ordering
// is consistent.
bool NormalizeCornerOrder(const cv::Mat& grey, const BoardSpec& board, std::vector<Eigen::Vector2d>* points,
                          bool* ambiguous);

}  // namespace rigcal

#include <functional>

#include "io/corners_file.h"
#include "io/dataset.h"

namespace rigcal {

struct DatasetDetection {
  std::vector<CornerObservation> corners;  // complete boards only, in board-frame order
  std::vector<std::string> problems;       // "<file>: <why>; left out of the corner steps"
  int images = 0;
  int ambiguous = 0;  // boards whose order was decided by position (cols + rows even)
  // What detection did to the images, per camera ("ir: 40 of 40 16-bit images stretched ..."), for the
  // log and the report.
  std::vector<std::string> notes;
  std::map<std::string, int> images_of, unreadable_of;  // per camera: images, and those that could not be read
};

// What detection did to the images, one line per camera and kind ("ir: 30 of 30 images: 16-bit values
// stretched ..."): cameras[i] is the camera of detections[i].
std::vector<std::string> DetectionNotes(const std::vector<std::string>& cameras, const std::vector<Detection>& detections);

// A camera none of whose images could be read (zero-byte files, a copy that failed) has nothing new
// to say about its corners: its observations in the cache at `cache_path`, if any, are added to
// `det` and a note says so, so that writing the cache does not lose them.
void KeepCornersOfUnreadableCameras(const std::string& cache_path, const Dataset& ds, DatasetDetection* det);

// Detects the board in every image of every camera of the dataset, on all cores. A failing image is
// reported and skipped; it never stops the run. `progress(done, total)` may be empty.
DatasetDetection DetectDataset(const Dataset& ds, const DetectOptions& options, int threads = 0,
                               const std::function<void(int, int)>& progress = {});

}  // namespace rigcal
