// A camera of the rig at run time: which model, the image size and the intrinsic parameters in the
// model's layout. Projection goes through the templated models of camera_models.h.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "residuals/camera_models.h"

namespace rigcal {

struct Camera {
  CameraModelType model = CameraModelType::kPinhole;
  int width = 0;   // pixels
  int height = 0;  // pixels
  std::vector<double> params;  // NumIntrinsics(model) values: fx fy cx cy, then distortion

  static Camera Make(CameraModelType model, int width, int height, double fx, double fy, double cx,
                     double cy, const std::vector<double>& distortion);

  double fx() const { return params[0]; }
  double fy() const { return params[1]; }
  double cx() const { return params[2]; }
  double cy() const { return params[3]; }
  std::vector<double> Distortion() const;

  // Empty when the camera is consistent, else what is wrong with it.
  std::string Validate() const;

  bool Project(const Eigen::Vector3d& p_cam, Eigen::Vector2d* pixel) const;
  // Ray with z = 1; false where the model has no ray for the pixel.
  bool Unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray) const;
  bool InImage(const Eigen::Vector2d& pixel, double margin = 0.0) const {
    return pixel.x() >= -0.5 + margin && pixel.y() >= -0.5 + margin &&
           pixel.x() <= width - 0.5 - margin && pixel.y() <= height - 0.5 - margin;
  }
};

}  // namespace rigcal
