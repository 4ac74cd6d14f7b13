// Where a Kinect disparity sensor's conversion to mm starts when the data are balls (issue 28,
// docs/spheres.md, "Raw disparity"). DCCT works on depth in mm; a raw disparity map needs a conversion
// before a ball can be fitted in it, and Kinect v1s differ: Herrera's neutral c0, c1 (3.1, -0.0029
// 1/m) put a ball that a typical sensor (3.0946, -0.0028) sees at 2 m at 2.42 m, one at 4 m at 6.5 m.
// The balls themselves give the conversion: only the right one makes every ball's surface, measured in
// disparity, a sphere of the known radius. One Ceres problem over the model's parameters and each
// ball's centre, in the sensor's measurement (residuals/sphere_depth_residual.h), the depth camera
// held at its start (a scale of the depth camera's f moves the result's scale with it: the refinement
// after DCCT frees both).
#pragma once

#include <string>
#include <vector>

#include "io/calibration_input.h"
#include "residuals/camera.h"
#include "residuals/depth_model.h"

namespace rigcal {

struct DisparityStart {
  std::vector<double> params;  // the model's file parameters (no pattern)
  int balls = 0;               // balls in the fit
  double noise = 0.0;          // robust sigma of the residuals, measurement units
  std::string log;
};

// Throws rigcal::Error (naming the dataset) when fewer than 5 balls are found in the depth maps or
// their disparities span less than 10 units (the conversion's slope is then not determined).
DisparityStart StartDisparityModel(const CalibrationInput& in, const Camera& depth_camera, const DepthModel& model);

}  // namespace rigcal
