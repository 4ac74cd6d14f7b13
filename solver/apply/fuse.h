// Stereo and sensor depth in one map (issue 29; docs/apply.md, "Fuse"): the rectified pair matched by
// OpenCV's StereoSGBM, the depth sensor's map registered into the same view (DepthRegistration), and
// per pixel both estimates in disparity with their own sigma: combined by their inverse variances
// where they agree, the more certain kept and the pixel flagged where they differ by more than
// `agree_sigmas`, either alone where the other has nothing.
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "io/calibration.h"
#include "io/rectification.h"
#include "solver/apply/apply.h"

namespace rigcal {

struct StereoOptions {
  int num_disparities = 0;  // a multiple of 16; 0: the rectified width / 8, rounded up to 16
  int block_size = 5;       // odd, 3..11
  int uniqueness = 10;      // percent by which the best cost must beat the second
  int disp12_max_diff = 1;  // the left-right check, px (negative: off)
  int speckle_window = 100;
  int speckle_range = 2;
  // Sub-pixel matching noise where the image has texture (px), and the texture (standard deviation of
  // the grey values over the block, 8-bit levels) below which it grows as texture_ref / texture:
  // matching precision falls with the image's contrast over the window.
  double sigma_px = 0.25;
  double texture_ref = 8.0;
  std::string Validate() const;  // empty when valid
  int DisparitiesFor(int width) const { return num_disparities > 0 ? num_disparities : std::max(16, (width / 8 + 15) / 16 * 16); }
  // OpenCV's matcher with these settings (P1, P2 = 8 and 32 times the block's area, as its
  // documentation suggests for one channel).
  cv::Ptr<cv::StereoSGBM> Matcher(int width) const;
};

// Disparity in px (NaN where SGBM found none or the left-right check failed) and its sigma (px).
struct StereoDisparity {
  cv::Mat1f disparity, sigma;
};
// Rectified 8-bit grey (or BGR) images of one size; throws rigcal::Error on a size or type mismatch.
StereoDisparity MatchStereo(const cv::Mat& left_rect, const cv::Mat& right_rect, const StereoOptions& options);
// What matching needs besides its result, kept between frames: the matcher (its own buffers
// included) and the intermediate images; nothing is allocated again while the size stays.
struct StereoWorkspace {
  cv::Ptr<cv::StereoSGBM> matcher;
  int matcher_width = 0;
  cv::Mat grey_left, grey_right, disp16;
  cv::Mat1f values, squares, mean, mean2;
};
// The same into `out`, whose maps are reused when they have the size.
void MatchStereo(const cv::Mat& left_rect, const cv::Mat& right_rect, const StereoOptions& options, StereoWorkspace* workspace,
                 StereoDisparity* out);

struct FusionOptions {
  double agree_sigmas = 3.0;  // beyond this many combined sigmas the two disagree: the pixel is flagged
  std::string Validate() const;
};

enum FusedSource : uint8_t { kFusedNone = 0, kFusedStereo = 1, kFusedSensor = 2, kFusedBoth = 3, kFusedFlagged = 4 };

struct FusedDisparity {
  cv::Mat1f disparity, sigma;  // px; NaN / NaN where neither has a value
  cv::Mat1b source;            // FusedSource per pixel
  int both = 0, flagged = 0, stereo_only = 0, sensor_only = 0;
};
// Inputs of one size: disparities (NaN or <= 0: none) with their sigmas (> 0 where there is a value).
FusedDisparity FuseDisparities(const cv::Mat1f& stereo, const cv::Mat1f& stereo_sigma, const cv::Mat1f& sensor,
                               const cv::Mat1f& sensor_sigma, const FusionOptions& options);
// The same into `out` (its maps reused when they have the size, its counts reset).
void FuseDisparities(const cv::Mat1f& stereo, const cv::Mat1f& stereo_sigma, const cv::Mat1f& sensor, const cv::Mat1f& sensor_sigma,
                     const FusionOptions& options, FusedDisparity* out);

// The depth sensor's noise at 1 m (mm) from one corrected depth map (mm, in the sensor's own image,
// 0 = none): second differences along rows, Z(u-1) - 2 Z(u) + Z(u+1), which a plane's slope does not
// reach, each over (Z / 1 m)^2, and their standard deviation within the 1st-99th percentiles over
// 0.9346 (a normal's) and sqrt(6) (three pixels' independent noise); a map quantised to its unit gives
// the noise with its rounding, never 0;
// triples that span a step of more than 5% (an edge) are left out. NaN with fewer than 100 triples.
// Noise correlated between neighbouring pixels (a real structured-light sensor's) is underestimated.
double DepthNoiseAt1m(const cv::Mat1f& depth_mm);
// The same with the second differences gathered in `scratch` (its memory kept between frames).
double DepthNoiseAt1m(const cv::Mat1f& depth_mm, std::vector<double>* scratch);

// The sensor's sigma in disparity for registered depth Z (mm, 0 = none): sigma_Z = noise_mm_at_1m (Z /
// 1 m)^2 (structured light and stereo alike: a disparity error is a depth error growing with Z^2),
// through d = f B / Z, sigma_d = f B sigma_Z / Z^2 = f B noise_mm_at_1m / (1 m)^2: one value for
// every pixel that has depth. Returns the disparity and writes the sigma.
cv::Mat1f SensorDisparity(const cv::Mat1f& registered_mm, double focal_px, double baseline_mm, double noise_mm_at_1m, cv::Mat1f* sigma);
// The same into `disparity` and `sigma` (reused when they have the size).
void SensorDisparity(const cv::Mat1f& registered_mm, double focal_px, double baseline_mm, double noise_mm_at_1m, cv::Mat1f* disparity,
                     cv::Mat1f* sigma);

// One frame through the whole chain, as `rigcal fuse` and bench_fuse run it: the pair rectified with
// `rect` and matched, the raw depth map corrected, registered and turned into disparity, both fused.
struct FusedFrame {
  cv::Mat left_rect, right_rect;  // the rectified pair
  StereoDisparity stereo;
  cv::Mat1f sensor, sensor_sigma;  // the sensor's disparity and its sigma (px)
  double sensor_noise_mm_at_1m = 0;
  FusedDisparity fused;
};
// One thread's buffers for FusionPipeline::Run, kept between frames (a streaming loop's worker holds
// one, with one FusedFrame per frame in flight): after the first frame of a size nothing is allocated.
struct FusionWorkspace {
  StereoWorkspace stereo;
  cv::Mat1f corrected, registered;
  std::vector<double> noise_scratch;
};
class FusionPipeline {
 public:
  // Throws rigcal::Error naming what the calibration lacks (depth, right, ir, T_left_ir) or a bad
  // option. noise_mm_at_1m = 0: estimated from each depth map (DepthNoiseAt1m).
  FusionPipeline(const RigCalibration& calib, const Rectification& rect, const RegistrationOptions& registration,
                 const StereoOptions& stereo, const FusionOptions& fusion, double noise_mm_at_1m);
  const Rectification& rect() const { return reg_.rect(); }
  // Images of the calibration's left and right sizes, a raw depth map of the sensor's; throws
  // rigcal::Error on a size that does not fit or a map too sparse to estimate the noise from.
  FusedFrame Run(const cv::Mat& left, const cv::Mat& right, const cv::Mat1w& raw) const;
  // The same into `out` with `workspace`'s buffers: every map of `out` reused when it has the size.
  void Run(const cv::Mat& left, const cv::Mat& right, const cv::Mat1w& raw, FusionWorkspace* workspace, FusedFrame* out) const;

 private:
  RigCalibration calib_;
  DepthRegistration reg_;
  StereoOptions stereo_;
  FusionOptions fusion_;
  double noise_;
  cv::Mat lm1_, lm2_, rm1_, rm2_;
};

}  // namespace rigcal
