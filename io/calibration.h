// A rig calibration: the cameras present, their intrinsics, the two extrinsics and the depth model,
// as CONTRACT.md's calibration file holds them. Cameras absent from the rig are absent here.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "residuals/camera.h"
#include "residuals/depth_model.h"

namespace rigcal {

struct DepthCalibration {
  double shift_u_px = 0.0;  // depth pixel (u, v) sees IR pixel (u + shift_u, v + shift_v)
  double shift_v_px = 0.0;
  // The depth model (residuals/depth_model.h) by name and its file parameters in its FileKeys order
  // (polynomial: W0 W1 W2 with f(Z) = W0 + W1 Z + W2 Z^2, Z in mm; plus c0 c1 for disparity input).
  std::string model = "polynomial";
  std::vector<double> params = {0.0, 0.0, 0.0};
  cv::Mat1f distortion_map;       // D(u, v), depth image size (rows = height); empty = no pattern
  DepthMeasurement measurement;   // raw value -> measurement: encoding, unit_mm, invalid value

  // D at a pixel (0 where the map is empty or the pixel is outside).
  double D(int u, int v) const {
    if (distortion_map.empty() || u < 0 || v < 0 || u >= distortion_map.cols || v >= distortion_map.rows)
      return 0.0;
    return distortion_map(v, u);
  }
  // The registered model of `model` (Validate() checks the name; an unknown one is a programming error here).
  const DepthModel& Model() const;
  DepthCorrector Corrector() const { return DepthCorrector(Model(), measurement.encoding, params); }
  // Empty when consistent (known model that supports the encoding, parameter count, finite values).
  std::string Validate() const;
};

// One standard deviation per parameter of a block. A parameter the data do not determine has a NaN
// stddev; `determined` is false when any of the block's parameters is undetermined.
struct Uncertainty {
  std::vector<std::string> names;
  std::vector<double> stddev;
  bool determined = true;
  std::string note;  // why parameters are undetermined, or how the values were computed
};

// The joint covariance of a calibration's parameters, in the order `names` gives
// (docs/conventions.md, "Uncertainty", has the perturbation convention of each name).
struct CovarianceMatrix {
  std::vector<std::string> names;
  Eigen::MatrixXd matrix;
  std::string note;
};

struct RigCalibration {
  std::map<std::string, Camera> cameras;  // "left", "right", "ir"
  std::optional<Eigen::Matrix4d> T_left_right;
  std::optional<Eigen::Matrix4d> T_left_ir;
  std::optional<DepthCalibration> depth;
  std::map<std::string, Uncertainty> uncertainty;  // by block name (optional key "uncertainty")
  std::optional<CovarianceMatrix> covariance;      // optional key "covariance"
  std::map<std::string, std::string> provenance;   // free-form key/value (optional key "provenance")

  bool Has(const std::string& camera) const { return cameras.count(camera) > 0; }
  // T_camera_left of "left" (identity), "right" or "ir"; the camera must be in the rig.
  Eigen::Matrix4d CameraFromLeft(const std::string& camera) const;
  // Empty when consistent (T_left_right iff left and right, T_left_ir iff left and ir, depth needs
  // ir, every camera valid), else the first problem found.
  std::string Validate() const;
};

}  // namespace rigcal
