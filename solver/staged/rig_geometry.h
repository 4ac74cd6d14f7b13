// What the staged procedure and the joint refinement share, below both: the board pose from a
// camera's corners, the paper's Table 1 figures of any calibration, and conversions from OpenCV's
// calibration outputs (rotation vectors, camera matrices) into rigcal's types.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "io/calibration.h"
#include "io/calibration_input.h"

namespace rigcal {

// One row of the paper's Table 1, in pixels.
struct Table1Row {
  std::string model;        // stereo camera model
  bool ok = false;
  std::string problem;      // when !ok
  double delta_lr = NAN;    // stereo calibration RMS reprojection error
  double delta_li = NAN;    // IR against rectified left RMS
  double delta_lri = NAN;   // Eq. 7: stereo-triangulated corners reprojected into IR vs IR corners (mean)
  double delta_y = NAN;     // Eq. 6: mean |y_L - y_R| of corners after rectification
  int stereo_views = 0, ir_views = 0;
};

// Table 1 figures (Delta_LRI, Delta_||y) of any calibration against the corners, with its own
// rectification (fisheye or pinhole stereoRectify). Delta_LR / Delta_LI are left to the caller.
void Table1Geometry(const RigCalibration& calib, const CalibrationInput& in, Table1Row* row);

// Board pose in a camera from its corners (unprojected through the camera's model, then solvePnP).
// `pts` are all board corners in index order.
bool BoardPoseFromCorners(const Camera& cam, const BoardSpec& board, const std::vector<Eigen::Vector2d>& pts,
                          Eigen::Matrix4d* T_cam_board);

// The median angle between each view's transform (from the two cameras' own board poses) and their
// mean above which the two cameras' corners cannot be of one rigid pair. Measured
// (RigGeometry.* in tests/solver/staged/staged_test.cc): 8 of OpenCV's sample pairs 0.15 deg, and 29.7 deg
// with one camera's corners reversed; the default rig at 1 px corner noise stays below the limit.
constexpr double kMaxViewDisagreementDeg = 10.0;
// Throws rigcal::Error naming the pair and the likely cause when the median disagreement exceeds it.
void CheckViewsAgree(const std::string& name, const std::vector<Eigen::Matrix3d>& R_views, const Eigen::Matrix3d& R_mean);

// T_left_cam (maps points of camera `name` into left) from the views' board poses in both cameras,
// each from its own corners through its own model: rotations averaged as quaternions, translations
// as the mean. `rms` gets the camera's corner RMS through left's poses and the result, `used` the
// views with both poses (empty: the identity is returned).
Eigen::Matrix4d RigFromBoardPoses(const CalibrationInput& in, const Camera& left, const std::string& name, const Camera& cam,
                                  const std::vector<std::string>& views, double* rms, std::vector<std::string>* used);

// A 4x4 transform from OpenCV's R (3x3 or a rotation vector) and t.
Eigen::Matrix4d TransformFromCv(const cv::Mat& R, const cv::Mat& t);
// A camera from OpenCV's camera matrix and distortion coefficients; throws std::runtime_error for
// non-finite or non-positive results (a failed OpenCV step).
Camera CameraFromCv(CameraModelType model, cv::Size size, const cv::Mat& K, const cv::Mat& D);
// Board corners as OpenCV object points, and pixels as OpenCV points.
std::vector<cv::Point3d> BoardObjectPoints(const BoardSpec& board);
std::vector<cv::Point2d> ToCvPoints(const std::vector<Eigen::Vector2d>& pts);

}  // namespace rigcal
