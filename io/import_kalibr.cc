// `kalibr`: camchain.yaml as Kalibr writes it (and rigcal's export, io/export_kalibr.cc): cam0, cam1,
// ... each with `camera_model: pinhole`, `intrinsics: [fu, fv, pu, pv]`, `distortion_model`
// equidistant (k1..k4: rigcal's fisheye), radtan (k1 k2 p1 p2: rigcal's pinhole with k3 = 0) or none,
// `resolution: [w, h]`, and for every camera after the first `T_cn_cnm1`, mapping the previous
// camera's points into this one with its translation in METRES. Rig names: --cameras, else the
// camera's rostopic when it names left, right or ir (/left/image_raw), else left, right, ir in order.
#include <filesystem>
#include <map>
#include <set>

#include <Eigen/Dense>

#include "io/error.h"
#include "io/import_format.h"
#include "io/yaml_util.h"
#include "residuals/rigid.h"

namespace rigcal {
namespace {

Camera ReadCamera(const YAML::Node& n, const std::string& file, const std::string& cam) {
  const std::string model = n["camera_model"] ? n["camera_model"].as<std::string>() : "";
  if (model != "pinhole")
    throw Error(file, cam + ".camera_model is '" + model + "': only pinhole (with radtan, equidistant or none) is read");
  const std::vector<double> k = YamlNumbers(n, "intrinsics", 4, file);
  const std::vector<double> res = YamlNumbers(n, "resolution", 2, file);
  for (double v : res)
    if (!(v >= 1 && v <= kMaxImageSide) || v != static_cast<int>(v))
      throw Error(file, cam + ".resolution must be whole numbers in [1, " + std::to_string(kMaxImageSide) + "]");
  const std::string dist = n["distortion_model"] ? n["distortion_model"].as<std::string>() : "none";
  std::vector<double> d;
  CameraModelType type = CameraModelType::kPinhole;
  if (dist == "equidistant") {
    type = CameraModelType::kFisheye;
    d = YamlNumbers(n, "distortion_coeffs", 4, file);
  } else if (dist == "radtan") {
    d = YamlNumbers(n, "distortion_coeffs", 4, file);
    d.push_back(0.0);  // rigcal's pinhole has k3
  } else if (dist == "none") {
    d.assign(5, 0.0);
  } else {
    throw Error(file, cam + ".distortion_model is '" + dist + "': radtan, equidistant or none are read");
  }
  return Camera::Make(type, static_cast<int>(res[0]), static_cast<int>(res[1]), k[0], k[1], k[2], k[3], d);
}

Eigen::Matrix4d ReadTransform(const YAML::Node& n, const std::string& file, const std::string& key) {
  const YAML::Node rows = n["T_cn_cnm1"];
  if (!rows || !rows.IsSequence() || rows.size() != 4) throw Error(file, "'" + key + "' must be 4 rows of 4 numbers");
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r) {
    YAML::Node wrap;
    wrap["row"] = rows[r];
    const std::vector<double> v = YamlNumbers(wrap, "row", 4, file);
    for (int c = 0; c < 4; ++c) T(r, c) = v[c];
  }
  if (T.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) throw Error(file, "'" + key + "' does not end in the row 0 0 0 1");
  CheckRotation(T.block<3, 3>(0, 0), file, key);
  T.block<3, 1>(0, 3) *= 1e3;  // metres -> mm
  return T;
}

std::string NameFromTopic(const YAML::Node& n) {
  if (!n["rostopic"]) return "";
  const std::string topic = n["rostopic"].as<std::string>();
  for (const char* name : {"left", "right", "ir"})
    if (topic.rfind(std::string("/") + name + "/", 0) == 0) return name;
  return "";
}

class KalibrImport : public ImportFormat {
 public:
  std::string Name() const override { return "kalibr"; }
  std::string Description() const override {
    return "camchain.yaml (T_cn_cnm1 in metres; names from --cameras, the rostopic, or left, right, ir)";
  }
  RigCalibration Read(const std::string& path, const ImportOptions& o, std::vector<std::string>* notes) const override {
    std::error_code ec;
    const std::string file = std::filesystem::is_directory(path, ec) ? FileBeside(path, "camchain.yaml") : path;
    const YAML::Node root = LoadYamlFile(file, "Kalibr camchain");
    std::vector<std::string> keys;
    for (int i = 0; root["cam" + std::to_string(i)]; ++i) keys.push_back("cam" + std::to_string(i));
    if (keys.empty()) throw Error(file, "has no cam0");
    if (keys.size() > 3) throw Error(file, "has " + std::to_string(keys.size()) + " cameras; a rig has at most left, right and ir");
    if (!o.camera_names.empty() && o.camera_names.size() != keys.size())
      throw Error(file, "has " + std::to_string(keys.size()) + " cameras, --cameras names " + std::to_string(o.camera_names.size()));
    RigCalibration calib;
    std::map<std::string, Eigen::Matrix4d> T_cam_cam0;  // by rig name
    Eigen::Matrix4d T_prev_cam0 = Eigen::Matrix4d::Identity();
    const std::vector<std::string> order = {"left", "right", "ir"};
    std::set<std::string> used;
    for (size_t i = 0; i < keys.size(); ++i) {
      const YAML::Node n = root[keys[i]];
      if (!n.IsMap()) throw Error(file, keys[i] + " is not a mapping");
      std::string name = !o.camera_names.empty() ? o.camera_names[i] : NameFromTopic(n);
      if (name.empty()) name = order[i];
      if (name != "left" && name != "right" && name != "ir")
        throw Error(file, keys[i] + ": '" + name + "' is not a rig camera (left, right or ir)");
      if (!used.insert(name).second) throw Error(file, keys[i] + ": '" + name + "' names two cameras (--cameras sets the names)");
      calib.cameras[name] = ReadCamera(n, file, keys[i]);
      if (i > 0) T_prev_cam0 = ReadTransform(n, file, keys[i] + ".T_cn_cnm1") * T_prev_cam0;
      T_cam_cam0[name] = T_prev_cam0;
    }
    if (!calib.Has("left")) throw Error(file, "no camera is named left (the rig's frame); --cameras names them");
    for (const char* name : {"right", "ir"}) {
      if (!calib.Has(name)) continue;
      const Eigen::Matrix4d T_left_cam = T_cam_cam0.at("left") * InverseTransform(T_cam_cam0.at(name));
      (std::string(name) == "right" ? calib.T_left_right : calib.T_left_ir) = T_left_cam;
    }
    if (notes && calib.Has("ir")) notes->push_back("a camchain has no depth model: the ir camera comes without one");
    calib.provenance["method"] = "imported (kalibr)";
    calib.provenance["source"] = file;
    return Validated(calib, file);
  }
};

}  // namespace

std::unique_ptr<ImportFormat> MakeKalibrImport() { return std::make_unique<KalibrImport>(); }

}  // namespace rigcal
