// `opencv`: intrinsics.yml (M1 D1 M2 D2) and extrinsics.yml (R T) as OpenCV's
// samples/cpp/stereo_calib.cpp writes them (and rigcal's export, io/export_opencv.cc): X_right =
// R X_left + T, T in the board's unit, which is mm for rigcal's export and the square size for the
// sample (it calibrates with squareSize = 1 unless told otherwise; --t_unit_mm scales it). A D of 4
// coefficients is fisheye (cv::fisheye), of 5, 8, 12 or 14 pinhole (extra ones must be 0: rigcal's
// pinhole has k1 k2 p1 p2 k3). The files carry no image size: --width and --height give it.
#include <cmath>

#include <opencv2/core.hpp>

#include "io/calibration_file.h"
#include "io/error.h"
#include "io/import_format.h"
#include "io/yaml_util.h"
#include "residuals/rigid.h"

namespace rigcal {
namespace {

Camera ReadCamera(const cv::FileStorage& fs, const std::string& file, const std::string& mk, const std::string& dk,
                  const ImportOptions& o) {
  const cv::Mat M = ReadMatNode(fs[mk], file, mk), D = ReadMatNode(fs[dk], file, dk);
  if (M.rows != 3 || M.cols != 3) throw Error(file, "'" + mk + "' is not 3x3");
  if (M.at<double>(0, 1) != 0 || M.at<double>(1, 0) != 0 || M.at<double>(2, 0) != 0 || M.at<double>(2, 1) != 0 ||
      M.at<double>(2, 2) != 1)
    throw Error(file, "'" + mk + "' is not [fx 0 cx; 0 fy cy; 0 0 1] (skew is not modelled)");
  std::vector<double> d(D.begin<double>(), D.end<double>());
  CameraModelType type = CameraModelType::kPinhole;
  if (d.size() == 4) {
    type = CameraModelType::kFisheye;
  } else if (d.size() == 5 || d.size() == 8 || d.size() == 12 || d.size() == 14) {
    for (size_t i = 5; i < d.size(); ++i)
      if (d[i] != 0) throw Error(file, "'" + dk + "' has coefficients beyond k3 that are not 0: rigcal's pinhole has k1 k2 p1 p2 k3");
    d.resize(5);
  } else {
    throw Error(file, "'" + dk + "' has " + std::to_string(d.size()) + " coefficients: 4 (fisheye) or 5, 8, 12, 14 (pinhole) are read");
  }
  return Camera::Make(type, o.width, o.height, M.at<double>(0, 0), M.at<double>(1, 1), M.at<double>(0, 2), M.at<double>(1, 2), d);
}

class OpenCvImport : public ImportFormat {
 public:
  std::string Name() const override { return "opencv"; }
  std::string Description() const override {
    return "intrinsics.yml + extrinsics.yml of stereo_calib.cpp in one folder (needs --width, --height; T in mm or --t_unit_mm)";
  }
  RigCalibration Read(const std::string& path, const ImportOptions& o, std::vector<std::string>*) const override {
    const std::string in_file = FileBeside(path, "intrinsics.yml"), ex_file = FileBeside(path, "extrinsics.yml");
    if (!(o.width >= 1 && o.width <= kMaxImageSide && o.height >= 1 && o.height <= kMaxImageSide))
      throw Error(in_file, "OpenCV's stereo files carry no image size: give --width and --height (1-" +
                               std::to_string(kMaxImageSide) + " px)");
    if (!(o.t_unit_mm > 0) || !std::isfinite(o.t_unit_mm)) throw Error("--t_unit_mm must be a positive number");
    RigCalibration calib;
    {
      const cv::FileStorage fs = OpenForReading(in_file, "OpenCV intrinsics");
      calib.cameras["left"] = ReadCamera(fs, in_file, "M1", "D1", o);
      calib.cameras["right"] = ReadCamera(fs, in_file, "M2", "D2", o);
    }
    const cv::FileStorage fs = OpenForReading(ex_file, "OpenCV extrinsics");
    const cv::Mat R = ReadMatNode(fs["R"], ex_file, "R"), T = ReadMatNode(fs["T"], ex_file, "T");
    if (R.rows != 3 || R.cols != 3) throw Error(ex_file, "'R' is not 3x3");
    if (T.total() != 3) throw Error(ex_file, "'T' does not have 3 values");
    Eigen::Matrix4d T_right_left = Eigen::Matrix4d::Identity();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) T_right_left(r, c) = R.at<double>(r, c);
      T_right_left(r, 3) = T.at<double>(r) * o.t_unit_mm;
    }
    CheckRotation(T_right_left.block<3, 3>(0, 0), ex_file, "R");
    calib.T_left_right = InverseTransform(T_right_left);
    calib.provenance["method"] = "imported (opencv)";
    calib.provenance["source"] = in_file;
    return Validated(calib, ex_file);
  }
};

}  // namespace

std::unique_ptr<ImportFormat> MakeOpenCvImport() { return std::make_unique<OpenCvImport>(); }

}  // namespace rigcal
