// `opencv`: intrinsics.yml (M1 D1 M2 D2) and extrinsics.yml (R T R1 R2 P1 P2 Q) as OpenCV's
// samples/cpp/stereo_calib.cpp writes them. Its convention: R, T map left-camera points into the
// right camera, X_right = R X_left + T (rigcal's T_right_left), T in mm (the board's unit); R1 R2 P1
// P2 Q from the same rectification `rigcal rectify` uses (io/rectification.h). A fisheye camera's D
// has its 4 coefficients (cv::fisheye); the sample itself reads pinhole ones.
#include <opencv2/core.hpp>

#include "io/error.h"
#include "io/export_format.h"
#include "io/rectification.h"

namespace rigcal {
namespace {

cv::Mat ToCv(const Eigen::MatrixXd& m) {
  cv::Mat out(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_64F);
  for (int r = 0; r < m.rows(); ++r)
    for (int c = 0; c < m.cols(); ++c) out.at<double>(r, c) = m(r, c);
  return out;
}

std::string Write(const std::function<void(cv::FileStorage&)>& body) {
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  body(fs);
  return fs.releaseAndGetString();
}

class OpenCvExport : public ExportFormat {
 public:
  std::string Name() const override { return "opencv"; }
  std::string Description() const override {
    return "intrinsics.yml + extrinsics.yml as OpenCV's stereo_calib.cpp writes them (R, T: left to right, mm)";
  }
  std::map<std::string, std::string> Files(const RigCalibration& c, std::vector<std::string>*) const override {
    if (!c.Has("left") || !c.Has("right") || !c.T_left_right) throw Error("the opencv format needs a left and a right camera");
    const Rectification rect = ComputeRectification(c);
    const Eigen::Matrix4d T_right_left = c.CameraFromLeft("right");
    std::map<std::string, std::string> files;
    files["intrinsics.yml"] = Write([&](cv::FileStorage& fs) {
      fs << "M1" << CvCameraMatrix(c.cameras.at("left")) << "D1" << CvDistortion(c.cameras.at("left"));
      fs << "M2" << CvCameraMatrix(c.cameras.at("right")) << "D2" << CvDistortion(c.cameras.at("right"));
    });
    files["extrinsics.yml"] = Write([&](cv::FileStorage& fs) {
      fs << "R" << ToCv(T_right_left.block<3, 3>(0, 0)) << "T" << ToCv(T_right_left.block<3, 1>(0, 3));
      fs << "R1" << rect.R1 << "R2" << rect.R2 << "P1" << rect.P1 << "P2" << rect.P2 << "Q" << rect.Q;
    });
    return files;
  }
};

}  // namespace

std::unique_ptr<ExportFormat> MakeOpenCvExport() { return std::make_unique<OpenCvExport>(); }

}  // namespace rigcal
