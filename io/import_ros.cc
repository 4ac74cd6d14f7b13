// `ros`: camera_info YAML files (left.yaml, right.yaml, ir.yaml in one folder), as
// camera_calibration_parsers writes them and rigcal's export does (io/export_ros.cc): `plumb_bob` (k1
// k2 p1 p2 k3: rigcal's pinhole), `rational_polynomial` only with k4..k6 = 0, `equidistant` (k1..k4:
// rigcal's fisheye). The stereo transform comes from ROS's stereo convention: R_i rotates camera i
// into the rectified frame and the right P = K' [I | t] with t = (Tx / fx', Ty / fy', 0) in METRES,
// so X_right = R2^T (R1 X_left + t). An unrectified camera_info (ir: R = I, P = [K | 0]) carries no
// transform to left: that camera is left out, and said so.
#include <cmath>
#include <filesystem>

#include <Eigen/Dense>

#include "io/error.h"
#include "io/import_format.h"
#include "io/yaml_util.h"

namespace rigcal {
namespace {

struct CameraInfo {
  Camera cam;
  Eigen::Matrix3d R;
  Eigen::Matrix<double, 3, 4> P;
};

std::vector<double> Data(const YAML::Node& root, const std::string& key, int count, const std::string& file) {
  const YAML::Node m = root[key];
  if (!m || !m.IsMap()) throw Error(file, "missing key '" + key + "' (a matrix with rows, cols and data)");
  try {
    return YamlNumbers(m, "data", count, file);
  } catch (const Error& e) {
    throw Error(file, key + ": " + std::string(e.what()).substr(file.size() + 2));
  }
}

int Side(const YAML::Node& root, const std::string& key, const std::string& file) {
  const YAML::Node v = root[key];
  int n = 0;
  if (!v || !v.IsScalar() || !YAML::convert<int>::decode(v, n) || n < 1 || n > kMaxImageSide)
    throw Error(file, "'" + key + "' must be a whole number in [1, " + std::to_string(kMaxImageSide) + "]");
  return n;
}

CameraInfo ReadCameraInfo(const std::string& file) {
  const YAML::Node root = LoadYamlFile(file, "ROS camera_info");
  const int w = Side(root, "image_width", file), h = Side(root, "image_height", file);
  const std::vector<double> K = Data(root, "camera_matrix", 9, file);
  const std::string model = root["distortion_model"] ? root["distortion_model"].as<std::string>() : "";
  const std::vector<double> d = Data(root, "distortion_coefficients", -1, file);
  CameraModelType type = CameraModelType::kPinhole;
  std::vector<double> dist;
  if (model == "equidistant") {
    if (d.size() != 4) throw Error(file, "equidistant distortion needs 4 coefficients, has " + std::to_string(d.size()));
    type = CameraModelType::kFisheye;
    dist = d;
  } else if (model == "plumb_bob" || model == "rational_polynomial") {
    if (d.size() != 5 && d.size() != 8)
      throw Error(file, model + " distortion needs 5 or 8 coefficients, has " + std::to_string(d.size()));
    for (size_t i = 5; i < d.size(); ++i)
      if (d[i] != 0) throw Error(file, "rational_polynomial with k4..k6 not 0: rigcal's pinhole has k1 k2 p1 p2 k3 only");
    dist.assign(d.begin(), d.begin() + 5);
  } else {
    throw Error(file, "distortion_model '" + model + "': plumb_bob, rational_polynomial or equidistant are read");
  }
  if (K[1] != 0 || K[3] != 0 || K[6] != 0 || K[7] != 0 || K[8] != 1)
    throw Error(file, "camera_matrix is not [fx 0 cx; 0 fy cy; 0 0 1] (skew is not modelled)");
  CameraInfo ci;
  ci.cam = Camera::Make(type, w, h, K[0], K[4], K[2], K[5], dist);
  const std::vector<double> R = Data(root, "rectification_matrix", 9, file), P = Data(root, "projection_matrix", 12, file);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) ci.R(r, c) = R[3 * r + c];
    for (int c = 0; c < 4; ++c) ci.P(r, c) = P[4 * r + c];
  }
  CheckRotation(ci.R, file, "rectification_matrix");
  return ci;
}

class RosImport : public ImportFormat {
 public:
  std::string Name() const override { return "ros"; }
  std::string Description() const override {
    return "camera_info YAML files left.yaml [right.yaml] [ir.yaml] of one folder (stereo from R and P, P in metres)";
  }
  RigCalibration Read(const std::string& path, const ImportOptions&, std::vector<std::string>* notes) const override {
    const std::string left_file = FileBeside(path, "left.yaml");
    RigCalibration calib;
    const CameraInfo left = ReadCameraInfo(left_file);
    calib.cameras["left"] = left.cam;
    const std::string right_file = FileBeside(path, "right.yaml");
    std::error_code ec;
    if (std::filesystem::exists(right_file, ec)) {
      const CameraInfo right = ReadCameraInfo(right_file);
      const double fx = right.P(0, 0), fy = right.P(1, 1);
      if (!(fx > 0) || !(fy > 0)) throw Error(right_file, "projection_matrix has no positive focal length");
      const Eigen::Vector3d t(right.P(0, 3) / fx, right.P(1, 3) / fy, 0.0);  // metres
      if (t.norm() == 0)
        throw Error(right_file, "projection_matrix has no baseline (P(0,3) = P(1,3) = 0): not the right camera of a stereo pair");
      Eigen::Matrix4d T_right_left = Eigen::Matrix4d::Identity();
      T_right_left.block<3, 3>(0, 0) = right.R.transpose() * left.R;
      T_right_left.block<3, 1>(0, 3) = right.R.transpose() * t * 1e3;
      calib.cameras["right"] = right.cam;
      Eigen::Matrix4d T_left_right = Eigen::Matrix4d::Identity();
      T_left_right.block<3, 3>(0, 0) = T_right_left.block<3, 3>(0, 0).transpose();
      T_left_right.block<3, 1>(0, 3) = -T_left_right.block<3, 3>(0, 0) * T_right_left.block<3, 1>(0, 3);
      calib.T_left_right = T_left_right;
    }
    if (notes && std::filesystem::exists(FileBeside(path, "ir.yaml"), ec))
      notes->push_back(FileBeside(path, "ir.yaml") +
                       ": camera_info carries no transform between unrectified cameras; the ir camera is left out "
                       "(rigcal calibrate --initial estimates it from the dataset)");
    calib.provenance["method"] = "imported (ros)";
    calib.provenance["source"] = left_file;
    return Validated(calib, left_file);
  }
};

}  // namespace

std::unique_ptr<ImportFormat> MakeRosImport() { return std::make_unique<RosImport>(); }

}  // namespace rigcal
