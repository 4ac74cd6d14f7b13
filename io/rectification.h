// The stereo pair's rectification (cv::fisheye::stereoRectify for fisheye cameras, cv::stereoRectify
// for pinhole), the rectification maps, and the rectification file. The rectified left frame is
// `R1 * left`: a point p_left is p_rect = R1 p_left, projected with P1.
#pragma once

#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "io/calibration.h"

namespace rigcal {

struct Rectification {
  cv::Mat R1, R2, P1, P2, Q;  // CV_64F, OpenCV's meaning
  cv::Size size;              // of the rectified images (the left image's size)
  double balance = 0.0;       // the options it was computed with
  double fov_scale = 1.0;

  double FocalPx() const { return P1.at<double>(0, 0); }
  // Baseline in mm: P2(0, 3) = -f B for a right camera to the right of the left one.
  double BaselineMm() const;
  // T_rect_left as a 4x4 transform (rotation R1, no translation).
  Eigen::Matrix4d RectFromLeft() const;
};

// Throws rigcal::Error when the calibration has no stereo pair, the models differ or OpenCV fails.
// balance in [0, 1] (fisheye only: 0 keeps valid pixels only, 1 keeps the whole field); fov_scale > 0.
Rectification ComputeRectification(const RigCalibration& calib, double balance = 0.0, double fov_scale = 1.0);

// A distorted pixel of `cam` into the rectified image given by R and P (false when it has no ray
// or falls behind the rectified camera).
bool RectifyPoint(const Camera& cam, const cv::Mat& R, const cv::Mat& P, const Eigen::Vector2d& px, Eigen::Vector2d* out);

// cv::initUndistortRectifyMap (or the fisheye one) for `cam` into R, P at rect.size, as CV_16SC2 maps
// for cv::remap.
void RectificationMaps(const Camera& cam, const cv::Mat& R, const cv::Mat& P, cv::Size size, cv::Mat* map1, cv::Mat* map2);

// OpenCV FileStorage: image_width, image_height, map_width, map_height, balance, fov_scale, R1, R2,
// P1, P2, Q, baseline_mm. Written atomically.
void WriteRectification(const std::string& path, const Rectification& rect);
Rectification ReadRectification(const std::string& path);

// OpenCV's camera matrix and distortion row vector of a camera.
cv::Mat CvCameraMatrix(const Camera& c);
cv::Mat CvDistortion(const Camera& c);

}  // namespace rigcal
