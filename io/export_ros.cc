// `ros`: one camera_info YAML per camera (left.yaml, right.yaml, ir.yaml), as
// camera_calibration_parsers reads them: `plumb_bob` (k1 k2 p1 p2 k3) for pinhole, `equidistant`
// (k1..k4, OpenCV's fisheye) for fisheye. The stereo pair carries the rectification as ROS's stereo
// convention expects: R = R1 / R2, P = P1 / P2, with the right P's P(0,3) = -fx' B and B in METRES
// (rigcal's P2 is in mm). The ir camera (not rectified) gets R = I and P = [K | 0].
#include <sstream>

#include "io/error.h"
#include "io/export_format.h"
#include "io/rectification.h"

namespace rigcal {
namespace {

std::vector<double> Values(const cv::Mat& m) {
  std::vector<double> v;
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) v.push_back(m.at<double>(r, c));
  return v;
}

std::string CameraInfo(const std::string& name, const Camera& cam, const cv::Mat& R, const cv::Mat& P) {
  std::ostringstream s;
  const std::vector<double> d = cam.Distortion();
  s << "image_width: " << cam.width << "\nimage_height: " << cam.height << "\ncamera_name: " << name << "\n"
    << "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [" << NumList(Values(CvCameraMatrix(cam))) << "]\n"
    << "distortion_model: " << (cam.model == CameraModelType::kFisheye ? "equidistant" : "plumb_bob") << "\n"
    << "distortion_coefficients:\n  rows: 1\n  cols: " << d.size() << "\n  data: [" << NumList(d) << "]\n"
    << "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [" << NumList(Values(R)) << "]\n"
    << "projection_matrix:\n  rows: 3\n  cols: 4\n  data: [" << NumList(Values(P)) << "]\n";
  return s.str();
}

class RosExport : public ExportFormat {
 public:
  std::string Name() const override { return "ros"; }
  std::string Description() const override {
    return "camera_info YAML per camera (plumb_bob / equidistant), stereo R and P, P's baseline in metres";
  }
  std::map<std::string, std::string> Files(const RigCalibration& c, std::vector<std::string>*) const override {
    if (!c.Has("left")) throw Error("the ros format needs a left camera");
    std::map<std::string, std::string> files;
    auto unrectified = [&](const std::string& name) {
      const Camera& cam = c.cameras.at(name);
      cv::Mat P = cv::Mat::zeros(3, 4, CV_64F);
      CvCameraMatrix(cam).copyTo(P(cv::Rect(0, 0, 3, 3)));
      files[name + ".yaml"] = CameraInfo(name, cam, cv::Mat::eye(3, 3, CV_64F), P);
    };
    if (c.Has("right") && c.T_left_right) {
      const Rectification rect = ComputeRectification(c);
      cv::Mat P2 = rect.P2.clone();
      P2.at<double>(0, 3) *= 1e-3, P2.at<double>(1, 3) *= 1e-3, P2.at<double>(2, 3) *= 1e-3;  // mm -> m
      files["left.yaml"] = CameraInfo("left", c.cameras.at("left"), rect.R1, rect.P1);
      files["right.yaml"] = CameraInfo("right", c.cameras.at("right"), rect.R2, P2);
    } else {
      unrectified("left");
    }
    if (c.Has("ir")) unrectified("ir");
    return files;
  }
};

}  // namespace

std::unique_ptr<ExportFormat> MakeRosExport() { return std::make_unique<RosExport>(); }

}  // namespace rigcal
