// `json`: calibration.json, the whole calibration for scripts, units in the keys: cameras (model,
// size, fx_px ... and distortion in the model's order), transforms as 4x4 matrices mapping the named
// camera's points into left (T_left_right, T_left_ir; translation in mm, as the calibration file),
// depth (shift, model and parameters, measurement encoding and unit, D as rows of numbers), and the
// sigmas where the calibration has them.
#include <cmath>
#include <sstream>

#include "io/export_format.h"

namespace rigcal {
namespace {

std::string Json(double v) { return std::isfinite(v) ? Num(v) : "null"; }

std::string Matrix(const Eigen::Matrix4d& T) {
  std::ostringstream s;
  s << "[";
  for (int r = 0; r < 4; ++r) {
    s << (r ? ", " : "") << "[";
    for (int k = 0; k < 4; ++k) s << (k ? ", " : "") << Json(T(r, k));
    s << "]";
  }
  return s.str() + "]";
}

std::string Quote(const std::string& x) {
  std::string out = "\"";
  for (char ch : x) {
    if (ch == '"' || ch == '\\') out += '\\';
    if (static_cast<unsigned char>(ch) >= 0x20) out += ch;
  }
  return out + "\"";
}

class JsonExport : public ExportFormat {
 public:
  std::string Name() const override { return "json"; }
  std::string Description() const override { return "calibration.json: the whole calibration for scripts, units in the keys"; }
  std::map<std::string, std::string> Files(const RigCalibration& c, std::vector<std::string>*) const override {
    std::ostringstream s;
    s << "{\n  \"cameras\": {";
    bool first = true;
    for (const auto& [name, cam] : c.cameras) {
      s << (first ? "" : ",") << "\n    " << Quote(name) << ": {\"model\": " << Quote(CameraModelName(cam.model))
        << ", \"width_px\": " << cam.width << ", \"height_px\": " << cam.height << ", \"fx_px\": " << Json(cam.fx())
        << ", \"fy_px\": " << Json(cam.fy()) << ", \"cx_px\": " << Json(cam.cx()) << ", \"cy_px\": " << Json(cam.cy())
        << ", \"distortion\": [";
      const auto d = cam.Distortion();
      for (size_t i = 0; i < d.size(); ++i) s << (i ? ", " : "") << Json(d[i]);
      s << "]";
      const auto u = c.uncertainty.find(name);
      if (u != c.uncertainty.end()) {
        s << ", \"sigma\": {";
        for (size_t i = 0; i < u->second.names.size(); ++i)
          s << (i ? ", " : "") << Quote(u->second.names[i]) << ": " << Json(u->second.stddev[i]);
        s << "}";
      }
      s << "}";
      first = false;
    }
    s << "\n  }";
    if (c.T_left_right) s << ",\n  \"T_left_right_mm\": " << Matrix(*c.T_left_right);
    if (c.T_left_ir) s << ",\n  \"T_left_ir_mm\": " << Matrix(*c.T_left_ir);
    if (c.depth) {
      const DepthCalibration& d = *c.depth;
      s << ",\n  \"depth\": {\"shift_u_px\": " << Json(d.shift_u_px) << ", \"shift_v_px\": " << Json(d.shift_v_px)
        << ", \"model\": " << Quote(d.model) << ", \"params\": [";
      for (size_t i = 0; i < d.params.size(); ++i) s << (i ? ", " : "") << Json(d.params[i]);
      s << "], \"unit_mm\": " << Json(d.measurement.unit_mm) << ", \"invalid_value\": " << d.measurement.invalid
        << ", \"D\": [";
      for (int v = 0; v < d.distortion_map.rows; ++v) {
        s << (v ? ",\n    [" : "\n    [");
        for (int u = 0; u < d.distortion_map.cols; ++u) s << (u ? "," : "") << Json(d.distortion_map(v, u));
        s << "]";
      }
      s << "]}";
    }
    s << "\n}\n";
    return {{"calibration.json", s.str()}};
  }
};

}  // namespace

std::unique_ptr<ExportFormat> MakeJsonExport() { return std::make_unique<JsonExport>(); }

}  // namespace rigcal
