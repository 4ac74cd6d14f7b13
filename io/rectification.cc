#include "io/rectification.h"

#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "io/atomic_file.h"
#include "io/error.h"
#include "io/yaml_util.h"
#include "residuals/rigid.h"

namespace rigcal {

cv::Mat CvCameraMatrix(const Camera& c) {
  return (cv::Mat_<double>(3, 3) << c.fx(), 0, c.cx(), 0, c.fy(), c.cy(), 0, 0, 1);
}

cv::Mat CvDistortion(const Camera& c) { return cv::Mat(c.Distortion(), true).reshape(1, 1); }

double Rectification::BaselineMm() const {
  // Rectified along x (CALIB_ZERO_DISPARITY, horizontal pair) P2(0, 3) = Tx f; vertical pairs use P2(1, 3).
  const double tx = P2.at<double>(0, 3), ty = P2.at<double>(1, 3);
  return std::hypot(tx, ty) / FocalPx();
}

Eigen::Matrix4d Rectification::RectFromLeft() const {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) T(r, c) = R1.at<double>(r, c);
  return T;
}

Rectification ComputeRectification(const RigCalibration& calib, double balance, double fov_scale) {
  if (!calib.Has("left") || !calib.Has("right") || !calib.T_left_right)
    throw Error("rectification needs a stereo pair (left, right and T_left_right)");
  if (!(balance >= 0 && balance <= 1)) throw Error("rectification balance must be in [0, 1]");
  if (!(fov_scale > 0)) throw Error("rectification fov_scale must be > 0");
  const Camera& a = calib.cameras.at("left");
  const Camera& b = calib.cameras.at("right");
  const Eigen::Matrix4d T_right_left = InverseTransform(*calib.T_left_right);
  cv::Mat R(3, 3, CV_64F), T(3, 1, CV_64F);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R.at<double>(i, j) = T_right_left(i, j);
    T.at<double>(i) = T_right_left(i, 3);
  }
  Rectification rect;
  rect.size = cv::Size(a.width, a.height);
  rect.balance = balance;
  rect.fov_scale = fov_scale;
  try {
    if (a.model == CameraModelType::kFisheye && b.model == CameraModelType::kFisheye) {
      cv::fisheye::stereoRectify(CvCameraMatrix(a), CvDistortion(a), CvCameraMatrix(b), CvDistortion(b), rect.size, R, T,
                                 rect.R1, rect.R2, rect.P1, rect.P2, rect.Q, cv::CALIB_ZERO_DISPARITY, rect.size, balance,
                                 fov_scale);
    } else if (a.model == CameraModelType::kPinhole && b.model == CameraModelType::kPinhole) {
      // cv::stereoRectify's alpha plays the balance's part: 0 keeps valid pixels only, 1 all of them.
      cv::stereoRectify(CvCameraMatrix(a), CvDistortion(a), CvCameraMatrix(b), CvDistortion(b), rect.size, R, T, rect.R1,
                        rect.R2, rect.P1, rect.P2, rect.Q, cv::CALIB_ZERO_DISPARITY, balance, rect.size);
    } else {
      throw Error("stereo rectification needs left and right of the same model");
    }
  } catch (const cv::Exception& e) {
    throw Error("left-right: stereoRectify failed: " + ShortOpenCvMessage(e.what()));
  }
  for (cv::Mat* m : {&rect.R1, &rect.R2, &rect.P1, &rect.P2, &rect.Q}) m->convertTo(*m, CV_64F);
  if (!cv::checkRange(rect.P1) || !cv::checkRange(rect.P2) || !(rect.FocalPx() > 0))
    throw Error("left-right: stereoRectify gave a non-finite or non-positive projection");
  return rect;
}

bool RectifyPoint(const Camera& cam, const cv::Mat& R, const cv::Mat& P, const Eigen::Vector2d& px, Eigen::Vector2d* out) {
  Eigen::Vector3d ray;
  if (!cam.Unproject(px, &ray)) return false;
  const double x = R.at<double>(0, 0) * ray.x() + R.at<double>(0, 1) * ray.y() + R.at<double>(0, 2) * ray.z();
  const double y = R.at<double>(1, 0) * ray.x() + R.at<double>(1, 1) * ray.y() + R.at<double>(1, 2) * ray.z();
  const double z = R.at<double>(2, 0) * ray.x() + R.at<double>(2, 1) * ray.y() + R.at<double>(2, 2) * ray.z();
  if (!(z > 0)) return false;
  *out = Eigen::Vector2d(P.at<double>(0, 0) * x / z + P.at<double>(0, 2), P.at<double>(1, 1) * y / z + P.at<double>(1, 2));
  return true;
}

void RectificationMaps(const Camera& cam, const cv::Mat& R, const cv::Mat& P, cv::Size size, cv::Mat* map1, cv::Mat* map2) {
  if (cam.model == CameraModelType::kFisheye)
    cv::fisheye::initUndistortRectifyMap(CvCameraMatrix(cam), CvDistortion(cam), R, P, size, CV_16SC2, *map1, *map2);
  else
    cv::initUndistortRectifyMap(CvCameraMatrix(cam), CvDistortion(cam), R, P, size, CV_16SC2, *map1, *map2);
}

void WriteRectification(const std::string& path, const Rectification& rect) {
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  fs << "image_width" << rect.size.width << "image_height" << rect.size.height;
  fs << "map_width" << rect.size.width << "map_height" << rect.size.height;
  fs << "balance" << rect.balance << "fov_scale" << rect.fov_scale;
  fs << "R1" << rect.R1 << "R2" << rect.R2 << "P1" << rect.P1 << "P2" << rect.P2 << "Q" << rect.Q;
  fs << "baseline_mm" << rect.BaselineMm();
  WriteFileAtomically(path, fs.releaseAndGetString());
}

Rectification ReadRectification(const std::string& path) {
  return GuardFileNodes(path, "rectification file", [&] {
    cv::FileStorage fs = OpenForReading(path, "rectification");
    Rectification rect;
    rect.size = cv::Size(ReadInt(fs["image_width"], path, "image_width", 1, kMaxImageSide),
                         ReadInt(fs["image_height"], path, "image_height", 1, kMaxImageSide));
    rect.balance = ReadNumberOr(fs["balance"], 0.0, path, "balance");
    rect.fov_scale = ReadNumberOr(fs["fov_scale"], 1.0, path, "fov_scale");
    const std::pair<const char*, cv::Mat*> mats[] = {{"R1", &rect.R1}, {"R2", &rect.R2}, {"P1", &rect.P1}, {"P2", &rect.P2}, {"Q", &rect.Q}};
    for (const auto& [key, m] : mats) {
      if (!fs[key].empty()) CheckMatrixNode(fs[key], path, key);
      fs[key] >> *m;
      if (m->empty()) throw Error(path, std::string("has no matrix ") + key);
      m->convertTo(*m, CV_64F);
    }
    if (rect.R1.size() != cv::Size(3, 3) || rect.P1.size() != cv::Size(4, 3) || rect.P2.size() != cv::Size(4, 3))
      throw Error(path, "R1 must be 3x3 and P1, P2 3x4");
    return rect;
  });
}

}  // namespace rigcal
