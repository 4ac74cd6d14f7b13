// Reads and writes the calibration file of CONTRACT.md (OpenCV FileStorage YAML). Writing is atomic.
#pragma once

#include <functional>
#include <string>

#include <opencv2/core/persistence.hpp>

#include "io/calibration.h"

namespace rigcal {

// Writes `calib` to `path`. `extra`, when given, appends further top-level keys (ground truth
// files add board poses and wall planes this way). Throws rigcal::Error naming the path.
void WriteCalibration(const std::string& path, const RigCalibration& calib,
                      const std::function<void(cv::FileStorage&)>& extra = {});
// Writes the calibration's keys into an open FileStorage (used by WriteCalibration).
void WriteCalibrationKeys(cv::FileStorage& fs, const RigCalibration& calib);

// Reads a calibration file. Unknown keys are accepted (ground truth files carry more). Throws
// rigcal::Error naming the path and the problem for missing or malformed keys.
RigCalibration ReadCalibration(const std::string& path);

// Small readers shared by the file formats, throwing rigcal::Error with `file` and the key named.
Eigen::Matrix4d ReadTransformNode(const cv::FileNode& node, const std::string& file, const std::string& key);
// NaN is refused unless `nan_allowed` (a covariance's undetermined rows); infinities always.
cv::Mat ReadMatNode(const cv::FileNode& node, const std::string& file, const std::string& key, bool nan_allowed = false);
cv::Mat ToCvMat(const Eigen::Matrix4d& T);

}  // namespace rigcal

namespace rigcal {
// The calibration in human units: focal lengths and principal points in px, translations in mm,
// rotations in degrees (angle and roll/pitch/yaw), depth shift, W and D's range, uncertainties.
std::string DescribeCalibration(const RigCalibration& calib);
}  // namespace rigcal
