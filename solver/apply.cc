#include "solver/apply.h"

#include <cmath>

#include "io/error.h"
#include "residuals/depth_model.h"

namespace rigcal {

CorrectedDepth CorrectDepthMap(const DepthCalibration& model, const cv::Mat1w& raw) {
  if (!model.distortion_map.empty() && raw.size() != model.distortion_map.size())
    throw Error("depth map is " + std::to_string(raw.cols) + "x" + std::to_string(raw.rows) + " but the calibration's D is " +
                std::to_string(model.distortion_map.cols) + "x" + std::to_string(model.distortion_map.rows));
  CorrectedDepth out;
  out.depth = cv::Mat1w(raw.size(), uint16_t(0));
  for (int v = 0; v < raw.rows; ++v) {
    for (int u = 0; u < raw.cols; ++u) {
      if (raw(v, u) == 0) continue;
      const double z = raw(v, u) * model.unit_mm;
      const double value = std::round(CorrectDepth(model.W, z, model.D(u, v)) / model.unit_mm);
      if (!(value >= 1 && value <= 65535)) {
        ++out.out_of_range;
        continue;
      }
      out.depth(v, u) = static_cast<uint16_t>(value);
    }
  }
  return out;
}

}  // namespace rigcal
