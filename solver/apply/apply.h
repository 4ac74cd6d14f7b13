// Applying a calibration to data: corrected depth maps, and depth registered into the rectified left
// view (with the matching disparity) so that it can be fused with the stereo camera's.
#pragma once

#include <cmath>

#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "io/calibration.h"
#include "io/rectification.h"

namespace rigcal {

struct CorrectedDepth {
  cv::Mat1w depth;       // corrected Z in mm, rounded; 0 = no measurement
  int out_of_range = 0;  // pixels whose corrected value left 1..65535 mm (written as 0, no measurement)
};

// The calibration's depth model applied per pixel (any model and encoding: raw value -> measurement ->
// corrected Z in mm). Throws rigcal::Error when the map's size is not D's.
CorrectedDepth CorrectDepthMap(const DepthCalibration& model, const cv::Mat1w& raw);
// The same in mm, unrounded (0 = no measurement, -1 where the model has no positive correction).
cv::Mat1f CorrectedDepthMm(const DepthCalibration& model, const cv::Mat1w& raw);
// A depth map of `size` against the whole calibration: its ir camera's image size and its D map's
// must both be that size. Throws rigcal::Error naming the sizes that contradict each other (an ir
// camera calibrated at 320x240 cannot correct or register 640x480 maps, even with a 640x480 D).
void CheckDepthMapSize(const RigCalibration& calib, cv::Size size);

// Corrected depth per raw value and pattern value D. For models affine in D (checked numerically when
// built) two tables over the 16-bit raw range serve every pixel; others call the model per pixel.
class DepthCorrectionTable {
 public:
  explicit DepthCorrectionTable(const DepthCalibration& model);
  // Z' in mm; 0 when the model has no correction for the value, -1 when it is not positive. Inline:
  // registration calls it once per depth pixel and frame.
  // The affine form Z' = a[raw] + b[raw] d (NaN in a: no correction for that value), when the model has
  // it; nullptr otherwise.
  const float* A() const { return affine_ ? a_.data() : nullptr; }
  const float* B() const { return affine_ ? b_.data() : nullptr; }
  float Corrected(float raw, float d) const {
    const int r = static_cast<int>(raw);
    if (affine_ && static_cast<float>(r) == raw && r >= 0 && r < 65536) {
      const float z = a_[r] + b_[r] * d;
      return z > 0 ? z : (std::isnan(z) ? 0.0f : -1.0f);
    }
    return CorrectedByModel(raw, d);
  }

 private:
  float CorrectedByModel(float raw, float d) const;
  DepthMeasurement measurement_;
  DepthCorrector corrector_;
  bool affine_ = true;
  std::vector<float> a_, b_;
};

struct RegistrationOptions {
  // Neighbouring depth pixels are joined into a surface only when their depths differ by at most this
  // fraction of the nearer one; larger steps are discontinuities and are never bridged.
  double max_step = 0.05;
  // A missing depth pixel whose 8 neighbours are at least 6 valid ones on one surface is filled with
  // their mean before resampling (structured-light sensors drop single pixels).
  bool fill_holes = true;
  // Sensors lose pixels along the near side of a depth edge; there the far surface, seen by the depth
  // sensor but hidden from the left camera, would show through. A registered depth is dropped when a
  // surface nearer by more than max_step lies within this many depth pixels (scaled into the view).
  // 0 turns the guard off.
  double occlusion_guard_px = 4.0;

  std::string Validate() const;  // empty when valid
};

// Depth registration into the rectified left camera: each corrected depth pixel through the shift
// and the IR model into 3D (ir frame), by T_left_ir and R1 into the rectified left frame, projected
// with P1. The depth image is resampled as a surface: every 2x2 block of depth pixels gives two
// triangles (one when a corner is missing), rasterised with 1/Z interpolated (exact for planes) and a
// z-buffer (the nearest surface wins). A triangle whose corners are not one surface is dropped.
class DepthRegistration {
 public:
  // Throws rigcal::Error naming what the calibration lacks (ir, depth, T_left_ir) or a bad option.
  DepthRegistration(const RigCalibration& calib, const Rectification& rect, const RegistrationOptions& options = {});

  cv::Size DepthSize() const { return depth_size_; }
  cv::Size OutputSize() const { return rect_.size; }
  const Rectification& rect() const { return rect_; }

  // Raw depth map (the calibration's unit) -> depth in mm in the rectified left view (0 = none).
  // Throws rigcal::Error when the map's size is not the depth sensor's.
  cv::Mat1f Register(const cv::Mat1w& raw) const;
  // The same into `registered`, whose memory is reused when it has the output size (for loops over frames).
  void Register(const cv::Mat1w& raw, cv::Mat1f* registered) const;
  // The corrected depth in mm in the sensor's own image (0 = none, no hole filling), into `corrected`
  // (reused when it has the size): what CorrectedDepthMm gives, with -1 as 0, from the table built once.
  void Corrected(const cv::Mat1w& raw, cv::Mat1f* corrected) const;
  // Disparity f B / Z in pixels for a registered depth map (0 where depth is 0). Needs right and T_left_right.
  cv::Mat1f Disparity(const cv::Mat1f& registered_mm) const;

 private:
  void CorrectRow(const cv::Mat1w& raw, int v, float step, bool fill_holes, float* z) const;
  DepthCalibration model_;
  std::shared_ptr<const DepthCorrectionTable> table_;
  Rectification rect_;
  RegistrationOptions options_;
  cv::Size depth_size_;
  cv::Mat1f rays_x_, rays_y_, rays_z_;  // per depth pixel: R_rect_ir * ray (z = 1 in the ir frame); NaN = none
  cv::Vec3f t_rect_ir_;
  float fx_, fy_, cx_, cy_;
  int guard_px_ = 0;  // occlusion guard radius in the view
};

}  // namespace rigcal
