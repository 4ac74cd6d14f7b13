// The parts that corners.yaml and spheres.yaml share: an observation's camera and stem, and its
// points as an N x 2 !!opencv-matrix (pixels).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace rigcal {

// A string or an integer node as text ("" otherwise): stems may be written as numbers.
std::string NodeString(const cv::FileNode& n);
// The node's N x 2 matrix as doubles; empty when it is missing, malformed (rows x cols not backed by
// its data: io/yaml_util.h CheckMatrixNode) or not N x 2.
cv::Mat ReadPointMatrix(const cv::FileNode& n, const std::string& file);
// The matrix's rows as points; false when any is not finite (all are appended still).
bool AppendPoints(const cv::Mat& m, std::vector<Eigen::Vector2d>* points);
// Points as the N x 2 matrix the files hold.
cv::Mat PointMatrix(const std::vector<Eigen::Vector2d>& points);

}  // namespace rigcal
