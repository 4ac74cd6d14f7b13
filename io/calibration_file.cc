#include "io/calibration_file.h"
#include "io/yaml_util.h"

#include <cmath>

#include <glog/logging.h>

#include "io/atomic_file.h"
#include "io/error.h"
#include "residuals/rigid.h"

namespace rigcal {

namespace {

const char* const kCameraNames[] = {"left", "right", "ir"};

void WriteCamera(cv::FileStorage& fs, const std::string& name, const Camera& cam) {
  cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx(), 0, cam.cx(), 0, cam.fy(), cam.cy(), 0, 0, 1);
  const std::vector<double> dist = cam.Distortion();
  cv::Mat D(1, static_cast<int>(dist.size()), CV_64F);
  for (size_t i = 0; i < dist.size(); ++i) D.at<double>(0, static_cast<int>(i)) = dist[i];
  fs << name << "{";
  fs << "model" << CameraModelName(cam.model);
  fs << "image_width" << cam.width << "image_height" << cam.height;
  fs << "camera_matrix" << K << "distortion_coefficients" << D;
  fs << "}";
}

Camera ReadCamera(const cv::FileNode& node, const std::string& file, const std::string& name) {
  if (!node.isMap()) throw Error(file, "'" + name + "' is not a map");
  Camera cam;
  const std::string model = node["model"].empty() ? "" : static_cast<std::string>(node["model"]);
  if (!ParseCameraModel(model, &cam.model))
    throw Error(file, "'" + name + ".model' is '" + model + "', expected fisheye or pinhole");
  if (node["image_width"].empty() || node["image_height"].empty())
    throw Error(file, "'" + name + "' lacks image_width or image_height");
  cam.width = ReadInt(node["image_width"], file, name + ".image_width", 1, kMaxImageSide);
  cam.height = ReadInt(node["image_height"], file, name + ".image_height", 1, kMaxImageSide);
  cv::Mat K = ReadMatNode(node["camera_matrix"], file, name + ".camera_matrix");
  if (K.rows != 3 || K.cols != 3) throw Error(file, "'" + name + ".camera_matrix' is not 3x3");
  cv::Mat D = ReadMatNode(node["distortion_coefficients"], file, name + ".distortion_coefficients");
  const int nd = NumDistortion(cam.model);
  if (static_cast<int>(D.total()) != nd)
    throw Error(file, "'" + name + ".distortion_coefficients' has " + std::to_string(D.total()) +
                          " values, the " + model + " model has " + std::to_string(nd));
  std::vector<double> dist(D.begin<double>(), D.end<double>());
  cam = Camera::Make(cam.model, cam.width, cam.height, K.at<double>(0, 0), K.at<double>(1, 1),
                     K.at<double>(0, 2), K.at<double>(1, 2), dist);
  if (std::abs(K.at<double>(0, 1)) > 1e-12)
    throw Error(file, "'" + name + ".camera_matrix' has a skew term; rigcal's models have none");
  const std::string problem = cam.Validate();
  if (!problem.empty()) throw Error(file, "'" + name + "': " + problem);
  return cam;
}


void WriteDepthBlock(cv::FileStorage& fs, const DepthCalibration& d) {
  const DepthModel& model = d.Model();
  fs << "depth" << "{";
  fs << "model" << model.Name();
  fs << "encoding" << DepthEncodingName(d.measurement.encoding);
  fs << "unit_mm" << d.measurement.unit_mm << "invalid" << d.measurement.invalid;
  fs << "shift_u" << d.shift_u_px << "shift_v" << d.shift_v_px;
  size_t i = 0;
  for (const DepthParamKey& k : model.FileKeys(d.measurement.encoding)) {
    if (k.names.size() == 1) {
      fs << k.key << d.params[i++];
      continue;
    }
    cv::Mat row(1, static_cast<int>(k.names.size()), CV_64F);
    for (int j = 0; j < row.cols; ++j) row.at<double>(0, j) = d.params[i++];
    fs << k.key << row;
  }
  if (!d.distortion_map.empty()) fs << "distortion_map" << cv::Mat(d.distortion_map);
  fs << "}";
}

double ReadDepthNumber(const cv::FileNode& n, const std::string& file, const std::string& key) {
  if (n.empty() || (!n.isReal() && !n.isInt())) throw Error(file, "'depth." + key + "' is missing or not a number");
  const double x = static_cast<double>(n);
  if (!std::isfinite(x)) throw Error(file, "'depth." + key + "' is not finite");
  return x;
}

DepthCalibration ReadDepthBlock(const cv::FileNode& dn, const std::string& path) {
  if (!dn.isMap()) throw Error(path, "'depth' is not a map");
  DepthCalibration d;
  d.model = dn["model"].empty() ? "polynomial" : static_cast<std::string>(dn["model"]);
  const DepthModel* model = FindDepthModel(d.model);
  if (!model) throw Error(path, "'depth.model' is '" + d.model + "': not a depth model rigcal knows (" + [] {
    std::string s;
    for (const auto& n : DepthModelNames()) s += (s.empty() ? "" : ", ") + n;
    return s;
  }() + ")");
  const std::string enc = dn["encoding"].empty() ? "depth_mm" : static_cast<std::string>(dn["encoding"]);
  if (!ParseDepthEncoding(enc, &d.measurement.encoding))
    throw Error(path, "'depth.encoding' is '" + enc + "', expected depth_mm or kinect_disparity");
  d.measurement.unit_mm = ReadDepthNumber(dn["unit_mm"], path, "unit_mm");
  if (!dn["invalid"].empty()) d.measurement.invalid = static_cast<int>(ReadDepthNumber(dn["invalid"], path, "invalid"));
  d.shift_u_px = ReadDepthNumber(dn["shift_u"], path, "shift_u");
  d.shift_v_px = ReadDepthNumber(dn["shift_v"], path, "shift_v");
  d.params.clear();
  for (const DepthParamKey& k : model->FileKeys(d.measurement.encoding)) {
    if (k.names.size() == 1) {
      d.params.push_back(ReadDepthNumber(dn[k.key], path, k.key));
      continue;
    }
    const cv::Mat v = ReadMatNode(dn[k.key], path, "depth." + k.key);
    if (v.total() != k.names.size())
      throw Error(path, "'depth." + k.key + "' must have " + std::to_string(k.names.size()) + " values");
    for (size_t j = 0; j < k.names.size(); ++j) d.params.push_back(v.at<double>(static_cast<int>(j)));
  }
  if (!dn["distortion_map"].empty()) {
    cv::Mat D = ReadMatNode(dn["distortion_map"], path, "depth.distortion_map");
    D.convertTo(d.distortion_map, CV_32F);
  }
  const std::string problem = d.Validate();
  if (!problem.empty()) throw Error(path, "'depth': " + problem);
  return d;
}

}  // namespace

cv::Mat ToCvMat(const Eigen::Matrix4d& T) {
  cv::Mat M(4, 4, CV_64F);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M.at<double>(r, c) = T(r, c);
  return M;
}

cv::Mat ReadMatNode(const cv::FileNode& node, const std::string& file, const std::string& key, bool nan_allowed) {
  if (node.empty()) throw Error(file, "missing key '" + key + "'");
  CheckMatrixNode(node, file, key);
  cv::Mat m;
  try {
    node >> m;
  } catch (const cv::Exception& e) {
    throw Error(file, "'" + key + "' is not a matrix");
  }
  if (m.empty()) throw Error(file, "'" + key + "' is not a matrix or is empty");
  cv::Mat d;
  m.convertTo(d, CV_64F);
  for (auto it = d.begin<double>(); it != d.end<double>(); ++it)
    if (std::isinf(*it) || (std::isnan(*it) && !nan_allowed)) throw Error(file, "'" + key + "' has non-finite values");
  return d;
}

Eigen::Matrix4d ReadTransformNode(const cv::FileNode& node, const std::string& file, const std::string& key) {
  cv::Mat M = ReadMatNode(node, file, key);
  if (M.rows != 4 || M.cols != 4) throw Error(file, "'" + key + "' is not 4x4");
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = M.at<double>(r, c);
  const std::string problem = CheckRigid(T, 1e-6);
  if (!problem.empty()) throw Error(file, "'" + key + "': " + problem);
  return T;
}

Eigen::Matrix4d RigCalibration::CameraFromLeft(const std::string& camera) const {
  if (camera == "left") return Eigen::Matrix4d::Identity();
  const std::optional<Eigen::Matrix4d>& T = camera == "right" ? T_left_right : T_left_ir;
  if (!T) throw Error("the rig has no " + camera + " camera");
  return InverseTransform(*T);
}

const DepthModel& DepthCalibration::Model() const {
  const DepthModel* m = FindDepthModel(model);
  CHECK(m) << "unknown depth model '" << model << "' (readers validate names)";
  return *m;
}

std::string DepthCalibration::Validate() const {
  const DepthModel* m = FindDepthModel(model);
  if (!m) return "unknown depth model '" + model + "'";
  if (!m->Supports(measurement.encoding))
    return std::string("the ") + m->Name() + " model does not work on " + DepthEncodingName(measurement.encoding) + " input";
  if (static_cast<int>(params.size()) != m->NumFileParams(measurement.encoding))
    return std::string("the ") + m->Name() + " model has " + std::to_string(m->NumFileParams(measurement.encoding)) +
           " parameters, not " + std::to_string(params.size());
  for (double p : params)
    if (!std::isfinite(p)) return "depth model parameters are not finite";
  if (!std::isfinite(shift_u_px) || !std::isfinite(shift_v_px) || std::abs(shift_u_px) > 1000 || std::abs(shift_v_px) > 1000)
    return "the depth shift must be finite and within +-1000 px";
  if (!(measurement.unit_mm > 0) || !std::isfinite(measurement.unit_mm)) return "depth.unit_mm must be positive";
  if (!std::isfinite(shift_u_px) || !std::isfinite(shift_v_px)) return "depth shift is not finite";
  if (!distortion_map.empty() && !cv::checkRange(distortion_map)) return "depth.distortion_map has non-finite values";
  return "";
}

std::string RigCalibration::Validate() const {
  for (const auto& [name, cam] : cameras) {
    if (name != "left" && name != "right" && name != "ir") return "unknown camera '" + name + "'";
    const std::string p = cam.Validate();
    if (!p.empty()) return name + ": " + p;
  }
  if (!Has("left")) return "a rig needs a left camera (the reference frame)";
  if (Has("right") != T_left_right.has_value()) return "T_left_right must be given exactly when there is a right camera";
  if (Has("ir") != T_left_ir.has_value()) return "T_left_ir must be given exactly when there is an ir camera";
  // A stereo pair without a baseline cannot be rectified or triangulated (its Q would hold Inf and NaN).
  if (T_left_right && !(T_left_right->topRightCorner<3, 1>().norm() >= 1e-3))
    return "T_left_right has no baseline (|t| below 0.001 mm): the stereo pair cannot be rectified";
  if (depth && !Has("ir")) return "depth needs an ir camera";
  if (depth) {
    const std::string p = depth->Validate();
    if (!p.empty()) return "depth: " + p;
  }
  return "";
}

void WriteCalibrationKeys(cv::FileStorage& fs, const RigCalibration& calib) {
  for (const char* name : kCameraNames) {
    auto it = calib.cameras.find(name);
    if (it != calib.cameras.end()) WriteCamera(fs, name, it->second);
  }
  if (calib.T_left_right) fs << "T_left_right" << ToCvMat(*calib.T_left_right);
  if (calib.T_left_ir) fs << "T_left_ir" << ToCvMat(*calib.T_left_ir);
  if (calib.depth) WriteDepthBlock(fs, *calib.depth);
  if (!calib.uncertainty.empty()) {
    fs << "uncertainty" << "{";
    for (const auto& [block, u] : calib.uncertainty) {
      fs << block << "{";
      fs << "names" << "[";
      for (const auto& n : u.names) fs << n;
      fs << "]";
      if (!u.stddev.empty()) fs << "stddev" << cv::Mat(u.stddev, true).reshape(1, 1);
      fs << "determined" << (u.determined ? 1 : 0);
      fs << "note" << u.note;
      fs << "}";
    }
    fs << "}";
  }
  if (calib.covariance) {
    const CovarianceMatrix& c = *calib.covariance;
    cv::Mat M(static_cast<int>(c.matrix.rows()), static_cast<int>(c.matrix.cols()), CV_64F);
    for (int r = 0; r < M.rows; ++r)
      for (int k = 0; k < M.cols; ++k) M.at<double>(r, k) = c.matrix(r, k);
    fs << "covariance" << "{" << "names" << "[";
    for (const auto& n : c.names) fs << n;
    fs << "]" << "matrix" << M << "note" << c.note << "}";
  }
  if (!calib.provenance.empty()) {
    fs << "provenance" << "{";
    for (const auto& [k, v] : calib.provenance) fs << k << v;
    fs << "}";
  }
}

void WriteCalibration(const std::string& path, const RigCalibration& calib,
                      const std::function<void(cv::FileStorage&)>& extra) {
  const std::string problem = calib.Validate();
  if (!problem.empty()) throw Error(path, "refusing to write an inconsistent calibration: " + problem);
  std::string text;
  try {
    cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    WriteCalibrationKeys(fs, calib);
    if (extra) extra(fs);
    text = fs.releaseAndGetString();
  } catch (const cv::Exception& e) {
    throw Error(path, std::string("cannot format calibration: ") + e.what());
  }
  WriteFileAtomically(path, text);
}

RigCalibration ReadCalibration(const std::string& path) {
  return GuardFileNodes(path, "calibration file", [&] {
    const cv::FileStorage fs = OpenForReading(path, "calibration file");  // keys given twice refused
    RigCalibration calib;
    for (const char* name : kCameraNames) {
      if (!fs[name].empty()) calib.cameras[name] = ReadCamera(fs[name], path, name);
    }
    if (!fs["T_left_right"].empty()) calib.T_left_right = ReadTransformNode(fs["T_left_right"], path, "T_left_right");
    if (!fs["T_left_ir"].empty()) calib.T_left_ir = ReadTransformNode(fs["T_left_ir"], path, "T_left_ir");
    const cv::FileNode dn = fs["depth"];
    if (!dn.empty()) calib.depth = ReadDepthBlock(dn, path);
    const cv::FileNode un = fs["uncertainty"];
    if (un.isMap()) {
      for (const auto& block : un) {
        Uncertainty u;
        for (const auto& n : block["names"]) u.names.push_back(static_cast<std::string>(n));
        cv::Mat s;
        if (!block["stddev"].empty()) CheckMatrixNode(block["stddev"], path, "uncertainty.stddev");
        block["stddev"] >> s;
        if (!s.empty()) {
          s.convertTo(s, CV_64F);
          u.stddev.assign(s.begin<double>(), s.end<double>());
        }
        u.determined = static_cast<int>(block["determined"]) != 0;
        u.note = static_cast<std::string>(block["note"]);
        calib.uncertainty[block.name()] = u;
      }
    }
    const cv::FileNode cn = fs["covariance"];
    if (!cn.empty()) {
      if (!cn.isMap()) throw Error(path, "'covariance' is not a map");
      CovarianceMatrix c;
      for (const auto& n : cn["names"]) c.names.push_back(static_cast<std::string>(n));
      // NaN rows and columns: parameters the data do not determine (docs/conventions.md).
      const cv::Mat M = ReadMatNode(cn["matrix"], path, "covariance.matrix", true);
      if (M.rows != M.cols || M.rows != static_cast<int>(c.names.size()))
        throw Error(path, "'covariance.matrix' must be N x N with N = the number of covariance.names");
      c.matrix.resize(M.rows, M.cols);
      for (int r = 0; r < M.rows; ++r)
        for (int k = 0; k < M.cols; ++k) c.matrix(r, k) = M.at<double>(r, k);
      c.note = cn["note"].isString() ? static_cast<std::string>(cn["note"]) : "";
      calib.covariance = c;
    }
    const cv::FileNode pn = fs["provenance"];
    if (pn.isMap()) {
      for (const auto& kv : pn) calib.provenance[kv.name()] = kv.isString() ? static_cast<std::string>(kv) : "";
    }
    const std::string problem = calib.Validate();
    if (!problem.empty()) throw Error(path, problem);
    return calib;
  });
}

}  // namespace rigcal

#include <iomanip>
#include <sstream>

namespace rigcal {

namespace {

std::string StddevOf(const RigCalibration& calib, const std::string& block, const std::string& name) {
  auto it = calib.uncertainty.find(block);
  if (it == calib.uncertainty.end()) return "";
  const Uncertainty& u = it->second;
  for (size_t i = 0; i < u.names.size() && i < u.stddev.size(); ++i) {
    if (u.names[i] == name) {
      std::ostringstream s;
      s << std::setprecision(3) << " +- " << u.stddev[i];
      return s.str();
    }
  }
  return "";
}

void DescribeTransform(std::ostringstream& out, const std::string& name, const Eigen::Matrix4d& T) {
  const Eigen::Vector3d t = T.topRightCorner<3, 1>();
  const Eigen::Vector3d rpy = RollPitchYawDeg(T.topLeftCorner<3, 3>());
  out << name << " (maps " << name.substr(name.rfind('_') + 1) << " points into left):\n"
      << "  translation [mm]: " << t.x() << " " << t.y() << " " << t.z() << "  (|t| = " << t.norm() << ")\n"
      << "  rotation [deg]: angle " << RotationAngleDeg(T.topLeftCorner<3, 3>()) << ", roll " << rpy.x()
      << " pitch " << rpy.y() << " yaw " << rpy.z() << "\n";
}

}  // namespace

std::string DescribeCalibration(const RigCalibration& calib) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(4);
  // What the joint found wrong with itself comes first (provenance.verdict, solver/calibrate.cc).
  auto verdict = calib.provenance.find("verdict");
  if (verdict != calib.provenance.end() && verdict->second.rfind("passed", 0) != 0) out << "WARNING: " << verdict->second << "\n";
  for (const char* name : {"left", "right", "ir"}) {
    auto it = calib.cameras.find(name);
    if (it == calib.cameras.end()) continue;
    const Camera& c = it->second;
    out << name << ": " << CameraModelName(c.model) << " " << c.width << "x" << c.height << "\n"
        << "  fx " << c.fx() << StddevOf(calib, name, "fx") << " px, fy " << c.fy() << StddevOf(calib, name, "fy")
        << " px\n  cx " << c.cx() << StddevOf(calib, name, "cx") << " px, cy " << c.cy()
        << StddevOf(calib, name, "cy") << " px\n  distortion";
    const std::vector<double> d = c.Distortion();
    const char* const fisheye_names[] = {"k1", "k2", "k3", "k4"};
    const char* const pinhole_names[] = {"k1", "k2", "p1", "p2", "k3"};
    for (size_t i = 0; i < d.size(); ++i)
      out << " " << (c.model == CameraModelType::kFisheye ? fisheye_names[i] : pinhole_names[i]) << "="
          << std::setprecision(6) << d[i] << std::setprecision(4);
    out << "\n";
  }
  if (calib.T_left_right) DescribeTransform(out, "T_left_right", *calib.T_left_right);
  if (calib.T_left_ir) DescribeTransform(out, "T_left_ir", *calib.T_left_ir);
  if (calib.depth) {
    const DepthCalibration& d = *calib.depth;
    const DepthModel& model = d.Model();
    const DepthEncoding enc = d.measurement.encoding;
    out << "depth: " << DepthEncodingName(enc);
    if (enc == DepthEncoding::kDepthMm) out << ", unit " << d.measurement.unit_mm << " mm";
    out << ", invalid value " << d.measurement.invalid << ", model " << model.Name() << "\n"
        << "  shift [px]: u " << d.shift_u_px << StddevOf(calib, "depth", "shift_u") << ", v " << d.shift_v_px
        << StddevOf(calib, "depth", "shift_v") << "\n  parameters:" << std::setprecision(6);
    const std::vector<std::string> names = model.FileParamNames(enc);
    for (size_t i = 0; i < names.size(); ++i) out << " " << names[i] << "=" << d.params[i];
    out << std::setprecision(4) << "\n";
    if (model.HasPattern() && !d.distortion_map.empty()) {
      double lo, hi;
      cv::minMaxLoc(d.distortion_map, &lo, &hi);
      const cv::Scalar mean = cv::mean(d.distortion_map);
      out << "  D: " << d.distortion_map.cols << "x" << d.distortion_map.rows << ", min " << lo << ", max " << hi
          << ", mean " << mean[0] << "\n";
      // What the pattern does at a distance: the corrected depth with D against without it.
      const DepthCorrector corr = d.Corrector();
      out << "  largest effect of D:";
      for (double z : {1000.0, 3000.0}) {
        double m, a, b;
        double worst = 0;
        if (corr.Measured(0.0, z, &m))
          for (double dv : {lo, hi})
            if (corr.Corrected(dv, m, &a) && corr.Corrected(0.0, m, &b)) worst = std::max(worst, std::abs(a - b));
        out << " " << worst << " mm at " << z / 1000 << " m" << (z < 2000 ? "," : "");
      }
      out << "\n";
    } else if (model.HasPattern()) {
      out << "  D: none (no spatial correction)\n";
    }
  }
  for (const auto& [block, u] : calib.uncertainty)
    if (!u.determined) out << "warning: " << block << " is not determined by the data: " << u.note << "\n";
  for (const auto& [k, v] : calib.provenance) out << "provenance." << k << ": " << v << "\n";
  return out.str();
}

}  // namespace rigcal
