// `iai_kinect2`: the calibration files kinect2_calibration writes into a folder (and kinect2_bridge
// reads from data/<serial>/): calib_color.yaml and calib_ir.yaml (cameraMatrix, distortionCoefficients
// with 5 coefficients, or 8 for its `rational` model, whose last three must be 0 here), calib_pose.yaml
// (rotation, translation of cv::stereoCalibrate(board, ir, colour): X_colour = R X_ir + T, T in
// METRES) and calib_depth.yaml (depthShift, mm, added to the raw depth). The files carry no image
// size: a Kinect v2's colour is 1920x1080 and its IR / depth 512x424 (--width / --height give the
// colour's if it differs). rigcal's rig: left = colour, ir = the IR camera whose grid the depth map is
// on (no shift), depth in mm with the polynomial model W = (depthShift, 0, 0) and D = 1 everywhere.
#include <cmath>
#include <filesystem>

#include <opencv2/core.hpp>

#include "io/calibration_file.h"
#include "io/error.h"
#include "io/import_format.h"
#include "io/yaml_util.h"
#include "residuals/rigid.h"

namespace rigcal {
namespace {

constexpr int kIrWidth = 512, kIrHeight = 424;

cv::Mat Key(const cv::FileStorage& fs, const std::string& file, const std::string& key) {
  if (fs[key].empty()) throw Error(file, "the key '" + key + "' is missing (kinect2_calibration writes it)");
  cv::Mat m = ReadMatNode(fs[key], file, key);
  m.convertTo(m, CV_64F);
  for (auto it = m.begin<double>(); it != m.end<double>(); ++it)
    if (!std::isfinite(*it)) throw Error(file, "'" + key + "' holds a value that is not a finite number");
  return m;
}

Camera ReadCamera(const std::string& file, int w, int h) {
  const cv::FileStorage fs = OpenForReading(file, "iai_kinect2 camera calibration");
  const cv::Mat K = Key(fs, file, "cameraMatrix"), D = Key(fs, file, "distortionCoefficients");
  if (K.rows != 3 || K.cols != 3) throw Error(file, "'cameraMatrix' is not 3x3");
  if (K.at<double>(0, 1) != 0 || K.at<double>(1, 0) != 0 || K.at<double>(2, 2) != 1 || !(K.at<double>(0, 0) > 0 && K.at<double>(1, 1) > 0))
    throw Error(file, "'cameraMatrix' is not [fx 0 cx; 0 fy cy; 0 0 1]");
  std::vector<double> d(D.begin<double>(), D.end<double>());
  if (d.size() != 5 && d.size() != 8) throw Error(file, "'distortionCoefficients' has " + std::to_string(d.size()) + " values: 5 or 8 are read");
  for (size_t i = 5; i < d.size(); ++i)
    if (d[i] != 0) throw Error(file, "'distortionCoefficients' of the rational model (k4 k5 k6 not 0): rigcal's pinhole has k1 k2 p1 p2 k3");
  d.resize(5);
  return Camera::Make(CameraModelType::kPinhole, w, h, K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2), K.at<double>(1, 2), d);
}

class IaiKinect2Import : public ImportFormat {
 public:
  std::string Name() const override { return "iai_kinect2"; }
  std::string Description() const override {
    return "the folder of kinect2_calibration's calib_color / calib_ir / calib_pose / calib_depth .yaml (Kinect v2 sizes unless --width/--height)";
  }
  RigCalibration Read(const std::string& path, const ImportOptions& o, std::vector<std::string>* notes) const override {
    const int w = o.width > 0 ? o.width : 1920, h = o.height > 0 ? o.height : 1080;
    RigCalibration calib;
    calib.cameras["left"] = ReadCamera(FileBeside(path, "calib_color.yaml"), w, h);
    calib.cameras["ir"] = ReadCamera(FileBeside(path, "calib_ir.yaml"), kIrWidth, kIrHeight);
    const std::string pose = FileBeside(path, "calib_pose.yaml");
    {
      const cv::FileStorage fs = OpenForReading(pose, "iai_kinect2 pose");
      const cv::Mat R = Key(fs, pose, "rotation"), T = Key(fs, pose, "translation");
      if (R.rows != 3 || R.cols != 3 || T.total() != 3) throw Error(pose, "'rotation' must be 3x3 and 'translation' 3 values");
      Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) M(r, c) = R.at<double>(r, c);
        M(r, 3) = T.at<double>(r) * 1e3;  // metres -> mm
      }
      CheckRotation(M.block<3, 3>(0, 0), pose, "rotation");
      calib.T_left_ir = M;
    }
    DepthCalibration depth;
    depth.measurement.encoding = DepthEncoding::kDepthMm;
    depth.measurement.unit_mm = 1.0;
    depth.measurement.invalid = 0;
    depth.model = "polynomial";
    const std::string dfile = FileBeside(path, "calib_depth.yaml");
    double shift_mm = 0.0;
    std::error_code ec;
    if (std::filesystem::exists(dfile, ec)) {
      const cv::FileStorage fs = OpenForReading(dfile, "iai_kinect2 depth calibration");
      if (fs["depthShift"].empty()) throw Error(dfile, "the key 'depthShift' is missing");
      shift_mm = ReadNumber(fs["depthShift"], dfile, "depthShift");
    } else {
      if (notes) notes->push_back(dfile + " is missing: no depth correction (depthShift 0)");
    }
    depth.params = {shift_mm, 0.0, 0.0};
    depth.distortion_map = cv::Mat1f(kIrHeight, kIrWidth, 1.0f);  // D = 1: f(Z) D = depthShift everywhere
    calib.depth = depth;
    calib.provenance["method"] = "imported (iai_kinect2)";
    calib.provenance["source"] = pose;
    return Validated(calib, pose);
  }
};

}  // namespace

std::unique_ptr<ImportFormat> MakeIaiKinect2Import() { return std::make_unique<IaiKinect2Import>(); }

}  // namespace rigcal
