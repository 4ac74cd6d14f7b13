// Applying a calibration to data: corrected depth maps (later: rectification and registration).
#pragma once

#include <opencv2/core.hpp>

#include "io/calibration.h"

namespace rigcal {

struct CorrectedDepth {
  cv::Mat1w depth;       // same unit as the input; 0 stays 0
  int out_of_range = 0;  // pixels whose corrected value left 1..65535 (written as 0, no measurement)
};

// Z' = Z + f(Z) D(u, v) per pixel. Throws rigcal::Error when the map's size is not D's.
CorrectedDepth CorrectDepthMap(const DepthCalibration& model, const cv::Mat1w& raw);

}  // namespace rigcal
