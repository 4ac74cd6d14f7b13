// Errors of an estimated calibration against ground truth, in the units people think in: px for
// intrinsics (and as projection difference over the image, which captures distortion whatever the
// coefficients), degrees and mm for transforms, mm for the depth correction f(Z) D.
#pragma once

#include <string>

#include <Eigen/Core>

#include "io/calibration.h"
#include "io/simulate.h"

namespace rigcal {

struct CameraError {
  double fx_px = NAN, fy_px = NAN, cx_px = NAN, cy_px = NAN;  // absolute differences
  double projection_rms_px = NAN;  // |est(ray) - truth(ray)| over the true camera's image
  double projection_max_px = NAN;
  // The same after the rotation of the camera frame that best aligns the two (as mrcal's diff
  // does for far points): a principal point error that a rotation absorbs is not a distortion error.
  double aligned_rms_px = NAN;
  double aligned_max_px = NAN;
  double aligned_rotation_deg = NAN;
  int samples = 0;
};
// Rays of a pixel grid (step px) of the true camera, projected by both.
CameraError CompareCamera(const Camera& truth, const Camera& est, int step_px = 16);

struct TransformError {
  double rotation_deg = NAN;
  double translation_mm = NAN;
  Eigen::Vector3d rpy_deg = Eigen::Vector3d::Constant(NAN);  // |roll|, |pitch|, |yaw| differences
};
TransformError CompareTransform(const Eigen::Matrix4d& truth, const Eigen::Matrix4d& est);

// RMS over the depth map of the corrected depth's error at true depth z_mm: the raw value the true
// model reports, corrected by the estimated one, against z_mm. Any two models compare this way; for two
// polynomial models it is the difference of f(Z) D(u, v) (the product is what data determine).
double DepthCorrectionRms(const DepthCalibration& truth, const DepthCalibration& est, double z_mm);

// A registered depth map against the true depth its view sees (io/simulate.h ViewDepthTruth).
struct RegisteredDepthAgreement {
  int pixels = 0;             // checked: the depth sensor sees the true surface, away from its edges
  double filled = NAN;        // share of the checked pixels that have a registered depth
  double error_mean_mm = NAN, error_std_mm = NAN;  // registered - true, filled checked pixels
  // std of (registered - true) / sigma(Z): sigma is the scenario's noise at the true Z with the
  // depth unit's rounding (unit^2 / 12) added, so 1 means "as good as one raw measurement".
  double normalised_std = NAN;
  // Filled pixels anywhere whose depth is more than 5 sigma + 1% from every true depth within 2 px:
  // a surface bridged across a discontinuity or put where nothing is.
  int stray = 0;
  int filled_total = 0;       // all filled pixels
};
// `edge_radius_px`: checked pixels are at least this far (in the view) from another surface or from
// the edge of what the depth sensor sees.
RegisteredDepthAgreement CompareRegisteredDepth(const cv::Mat1f& registered, const ViewDepthTruth& truth,
                                                const DepthSimulation& noise, double unit_mm, int edge_radius_px);

}  // namespace rigcal

namespace rigcal {
// Every error group of `est` against `truth`, as text (what `rigcal compare` prints).
std::string DescribeErrors(const RigCalibration& truth, const RigCalibration& est);
}  // namespace rigcal
