#include "residuals/camera.h"

#include <cmath>
#include <sstream>

namespace rigcal {

const char* CameraModelName(CameraModelType type) {
  return type == CameraModelType::kFisheye ? "fisheye" : "pinhole";
}

bool ParseCameraModel(const std::string& name, CameraModelType* type) {
  if (name == "fisheye") {
    *type = CameraModelType::kFisheye;
    return true;
  }
  if (name == "pinhole") {
    *type = CameraModelType::kPinhole;
    return true;
  }
  return false;
}

int NumIntrinsics(CameraModelType type) {
  return DispatchModel(type, [](auto m) { return decltype(m)::kNumParams; });
}

int NumDistortion(CameraModelType type) {
  return DispatchModel(type, [](auto m) { return decltype(m)::kNumDistortion; });
}

std::vector<std::string> IntrinsicNames(CameraModelType type) {
  if (type == CameraModelType::kFisheye) return {"fx", "fy", "cx", "cy", "k1", "k2", "k3", "k4"};
  return {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
}

Camera Camera::Make(CameraModelType model, int width, int height, double fx, double fy, double cx,
                    double cy, const std::vector<double>& distortion) {
  Camera c;
  c.model = model;
  c.width = width;
  c.height = height;
  c.params = {fx, fy, cx, cy};
  c.params.insert(c.params.end(), distortion.begin(), distortion.end());
  c.params.resize(NumIntrinsics(model), 0.0);
  return c;
}

std::vector<double> Camera::Distortion() const {
  return std::vector<double>(params.begin() + 4, params.end());
}

std::string Camera::Validate() const {
  std::ostringstream err;
  if (static_cast<int>(params.size()) != NumIntrinsics(model)) {
    err << CameraModelName(model) << " camera needs " << NumIntrinsics(model) << " parameters, has "
        << params.size();
    return err.str();
  }
  for (double p : params) {
    if (!std::isfinite(p)) return "camera parameters are not finite";
  }
  if (!(fx() > 0) || !(fy() > 0)) return "focal lengths must be positive";
  // Plausibility (docs/conventions.md, "Limits"): a focal length under 1 px or over 10^6 px, or a
  // distortion coefficient beyond 1000, maps every pixel outside any image.
  if (fx() < 1 || fy() < 1 || fx() > 1e6 || fy() > 1e6) return "focal lengths must be in [1, 1e6] px";
  for (size_t i = 4; i < params.size(); ++i)
    if (std::abs(params[i]) > 1e3) return "distortion coefficients must be within +-1000";
  if (width < 0 || height < 0) return "image size must not be negative";
  return "";
}

bool Camera::Project(const Eigen::Vector3d& p_cam, Eigen::Vector2d* pixel) const {
  return DispatchModel(model, [&](auto m) {
    return decltype(m)::Project(params.data(), p_cam.data(), pixel->data());
  });
}

bool Camera::Unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray) const {
  return DispatchModel(model, [&](auto m) {
    return decltype(m)::Unproject(params.data(), pixel.data(), ray->data());
  });
}

}  // namespace rigcal

#include "residuals/board.h"

namespace rigcal {

std::string BoardSpec::Validate() const {
  if (type != "chessboard") return "board type '" + type + "' is not supported (only chessboard)";
  if (cols < 2 || rows < 2) return "board needs at least 2x2 inner corners";
  if (!(square_mm > 0) || !std::isfinite(square_mm)) return "board square_mm must be positive";
  if (margin_mm < 0) return "board margin_mm must not be negative";
  return "";
}

}  // namespace rigcal
