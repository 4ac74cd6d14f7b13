// A calibration checked on any scene, no board (issue 29; docs/apply.md, "Scene check"): where the
// stereo pair matched texture and the depth sensor measured the same surface, their disagreement in
// the rectified left view tests T_left_ir, the depth model and the stereo calibration together.
// Disagreements are gathered by image region and distance; a block of pixels gives one sample (its
// median: robust to mismatches, and neighbouring pixels' errors are correlated), a group's median of
// its blocks is compared with its standard error and with what the calibration's sigmas move it by.
#pragma once

#include <mutex>
#include <string>
#include <vector>

#include <opencv2/core.hpp>


namespace rigcal {

struct SceneCheckOptions {
  int cols = 3, rows = 3;                               // image regions
  std::vector<double> distance_edges_mm = {1000, 2000};  // distance bands: below 1 m, 1-2 m, beyond
  int block_px = 24;             // a block's side (px)
  int min_block_pixels = 60;     // pixels a block needs to be a sample
  int min_blocks = 8;            // samples a group needs to be judged
  double max_stereo_sigma_px = 0.5;  // stereo matches with more texture than this only
  double edge_px = 1.0;          // the sensor's disparity ranging more than this over 5x5 px: a depth edge, left out
  // The stereo's own systematic error (px) that no number of blocks averages away, in quadrature with
  // a group's standard error. StereoSGBM's disparity against the truth on fusion-default (30 frames,
  // seed 1) is off by up to 0.10 px within 1 m and 0.09-0.14 px on the floor beyond 2 m, whatever its
  // block size (3, 5, 9); the photometric shift (Add with the images) by less: see stereo_floor_px's
  // measurement in docs/apply.md, "Scene check".
  double stereo_floor_px = 0.02;
  double sgbm_floor_px = 0.08;  // the same without the images (StereoSGBM's medians)
  double family_alarm = 0.01;    // chance that a correct calibration is called inconsistent (all groups together)
  std::string Validate() const;
};

struct SceneGroup {
  std::string region;  // "top left" ... "bottom right"
  double min_mm = 0, max_mm = 0;
  int blocks = 0, pixels = 0;
  double depth_mm = 0;       // median depth of its pixels
  double mean_px = 0;        // median of the blocks' median disagreement, stereo minus sensor (px)
  double mean_mm = 0;        // the same as a depth difference at depth_mm (sensor minus stereo)
  double se_px = 0;          // standard error of mean_px from the blocks' scatter
  double calibration_px = 0; // what the registration's covariance moves mean_px by (1 sigma; 0 without sigmas)
  double ratio = 0;          // |mean_px| / sqrt(se^2 + stereo_floor^2 + calibration^2)
  bool judged = false, consistent = true;
};

struct SceneCheckResult {
  int frames = 0;
  double limit = 0;  // the ratio beyond which a group disagrees (two-sided, family_alarm over the judged groups)
  std::vector<SceneGroup> groups;
  bool consistent = true;  // false also when no group could be judged
  std::string Markdown() const;
  std::string Summary() const;  // one line
};

class SceneCheck {
 public:
  // size: the rectified view; fb: focal x baseline (px mm) of the rectification.
  SceneCheck(cv::Size size, double fb_px_mm, const SceneCheckOptions& options);
  // One frame: the stereo disparity and sigma (NaN: none), the sensor's disparity, and the sensor's
  // disparity under each of the calibration's sigma directions (may be empty). Thread-safe.
  // With the rectified pair (8-bit grey, the view's size), a block's sample is the photometric
  // shift: the right image warped by the sensor's disparity and aligned to the left over the block's
  // pixels where StereoSGBM agrees with the sensor within 1 px (both see one surface; Gauss-Newton on
  // the horizontal shift, means removed), which StereoSGBM's sub-pixel bias does not reach. A block
  // most of whose pixels disagree by more (a gross error) keeps StereoSGBM's median, so that a large
  // error is judged, not left out. Without the images, every block's median of StereoSGBM minus sensor.
  void Add(const cv::Mat1f& stereo, const cv::Mat1f& stereo_sigma, const cv::Mat1f& sensor, const std::vector<cv::Mat1f>& perturbed,
           const cv::Mat& left_rect = cv::Mat(), const cv::Mat& right_rect = cv::Mat());
  SceneCheckResult Finish() const;

 private:
  struct Sample {
    double median_px, depth_mm;
    int pixels;
    std::vector<double> shifts;  // per perturbation: the block median's change
  };
  int GroupOf(int x, int y, double z_mm) const;
  cv::Size size_;
  double fb_;
  SceneCheckOptions o_;
  mutable std::mutex mutex_;
  int frames_ = 0;
  std::vector<std::vector<Sample>> samples_;  // by group
  bool photometric_ = false;
};

// Two-sided normal quantile: the z with P(|N(0,1)| > z) = p.
double TwoSidedNormalQuantile(double p);

}  // namespace rigcal
