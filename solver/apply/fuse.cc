#include "solver/apply/fuse.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "io/error.h"
#include "residuals/statistics.h"

namespace rigcal {

std::string StereoOptions::Validate() const {
  std::ostringstream o;
  if (num_disparities < 0 || num_disparities % 16 != 0) o << "num_disparities must be 0 (automatic) or a positive multiple of 16";
  else if (block_size < 3 || block_size > 11 || block_size % 2 == 0) o << "block_size must be odd, 3 to 11";
  else if (uniqueness < 0 || uniqueness > 100) o << "uniqueness must be 0 to 100 (percent)";
  else if (!(sigma_px > 0) || !(texture_ref > 0)) o << "sigma_px and texture_ref must be positive";
  return o.str();
}

cv::Ptr<cv::StereoSGBM> StereoOptions::Matcher(int width) const {
  const int b = block_size;
  return cv::StereoSGBM::create(0, DisparitiesFor(width), b, 8 * b * b, 32 * b * b, disp12_max_diff, 0, uniqueness, speckle_window,
                                speckle_range, cv::StereoSGBM::MODE_SGBM);
}

std::string FusionOptions::Validate() const { return agree_sigmas > 0 ? "" : "agree_sigmas must be positive"; }

namespace {

// 8-bit grey: the image itself when it is one channel, else converted into `buffer`.
const cv::Mat& Grey(const cv::Mat& m, cv::Mat* buffer) {
  if (m.channels() == 1) return m;
  cv::cvtColor(m, *buffer, m.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return *buffer;
}

}  // namespace

StereoDisparity MatchStereo(const cv::Mat& left_rect, const cv::Mat& right_rect, const StereoOptions& o) {
  StereoWorkspace w;
  StereoDisparity out;
  MatchStereo(left_rect, right_rect, o, &w, &out);
  return out;
}

void MatchStereo(const cv::Mat& left_rect, const cv::Mat& right_rect, const StereoOptions& o, StereoWorkspace* w, StereoDisparity* out) {
  if (const std::string why = o.Validate(); !why.empty()) throw Error("stereo options: " + why);
  if (left_rect.empty() || left_rect.size() != right_rect.size() || left_rect.type() != right_rect.type() || left_rect.depth() != CV_8U)
    throw Error("stereo: the rectified images must be 8-bit and of one size (left " + std::to_string(left_rect.cols) + "x" +
                std::to_string(left_rect.rows) + ", right " + std::to_string(right_rect.cols) + "x" + std::to_string(right_rect.rows) + ")");
  const cv::Mat& l = Grey(left_rect, &w->grey_left);
  const cv::Mat& r = Grey(right_rect, &w->grey_right);
  // One matcher per workspace: StereoSGBM keeps its cost buffers between calls.
  if (!w->matcher || w->matcher_width != l.cols) w->matcher = o.Matcher(l.cols), w->matcher_width = l.cols;
  w->matcher->compute(l, r, w->disp16);  // CV_16S, 1/16 px; (min_disparity - 1) * 16 where there is none
  // The grey values' standard deviation over each pixel's block: the texture the match had.
  l.convertTo(w->values, CV_32F);
  cv::multiply(w->values, w->values, w->squares);
  const cv::Size block(o.block_size, o.block_size);
  cv::boxFilter(w->values, w->mean, CV_32F, block);
  cv::boxFilter(w->squares, w->mean2, CV_32F, block);
  out->disparity.create(l.size());
  out->sigma.create(l.size());
  for (int y = 0; y < l.rows; ++y) {
    const int16_t* d = w->disp16.ptr<int16_t>(y);
    const float* m = w->mean[y];
    const float* m2 = w->mean2[y];
    float* disparity = out->disparity[y];
    float* sigma = out->sigma[y];
    for (int x = 0; x < l.cols; ++x) {
      if (d[x] <= 0) {
        disparity[x] = sigma[x] = NAN;
        continue;
      }
      disparity[x] = d[x] / 16.0f;
      const double t = std::max(1e-3, std::sqrt(std::max(0.0, static_cast<double>(m2[x]) - static_cast<double>(m[x]) * m[x])));
      sigma[x] = static_cast<float>(o.sigma_px * std::max(1.0, o.texture_ref / t));
    }
  }
}

FusedDisparity FuseDisparities(const cv::Mat1f& stereo, const cv::Mat1f& stereo_sigma, const cv::Mat1f& sensor,
                               const cv::Mat1f& sensor_sigma, const FusionOptions& o) {
  FusedDisparity f;
  FuseDisparities(stereo, stereo_sigma, sensor, sensor_sigma, o, &f);
  return f;
}

void FuseDisparities(const cv::Mat1f& stereo, const cv::Mat1f& stereo_sigma, const cv::Mat1f& sensor, const cv::Mat1f& sensor_sigma,
                     const FusionOptions& o, FusedDisparity* out) {
  if (const std::string why = o.Validate(); !why.empty()) throw Error("fusion options: " + why);
  if (stereo.size() != sensor.size() || stereo_sigma.size() != stereo.size() || sensor_sigma.size() != sensor.size())
    throw Error("fusion: the stereo and sensor maps and their sigmas must be of one size");
  FusedDisparity& f = *out;
  f.disparity.create(stereo.size()), f.sigma.create(stereo.size()), f.source.create(stereo.size());
  f.disparity.setTo(NAN), f.sigma.setTo(NAN), f.source.setTo(kFusedNone);
  f.both = f.flagged = f.stereo_only = f.sensor_only = 0;
  auto has = [](float d, float s) { return std::isfinite(d) && d > 0 && std::isfinite(s) && s > 0; };
  for (int y = 0; y < stereo.rows; ++y)
    for (int x = 0; x < stereo.cols; ++x) {
      const float ds = stereo(y, x), ss = stereo_sigma(y, x), dd = sensor(y, x), sd = sensor_sigma(y, x);
      const bool s = has(ds, ss), d = has(dd, sd);
      if (s && d) {
        const double combined = std::hypot(ss, sd);
        if (std::abs(ds - dd) <= o.agree_sigmas * combined) {
          const double ws = 1.0 / (ss * ss), wd = 1.0 / (sd * sd);
          f.disparity(y, x) = static_cast<float>((ws * ds + wd * dd) / (ws + wd));
          f.sigma(y, x) = static_cast<float>(1.0 / std::sqrt(ws + wd));
          f.source(y, x) = kFusedBoth;
          ++f.both;
        } else {  // they disagree: the more certain one, flagged
          const bool stereo_wins = ss <= sd;
          f.disparity(y, x) = stereo_wins ? ds : dd;
          f.sigma(y, x) = stereo_wins ? ss : sd;
          f.source(y, x) = kFusedFlagged;
          ++f.flagged;
        }
      } else if (s) {
        f.disparity(y, x) = ds, f.sigma(y, x) = ss, f.source(y, x) = kFusedStereo;
        ++f.stereo_only;
      } else if (d) {
        f.disparity(y, x) = dd, f.sigma(y, x) = sd, f.source(y, x) = kFusedSensor;
        ++f.sensor_only;
      }
    }
}

double DepthNoiseAt1m(const cv::Mat1f& z) {
  std::vector<double> r;
  return DepthNoiseAt1m(z, &r);
}

double DepthNoiseAt1m(const cv::Mat1f& z, std::vector<double>* scratch) {
  std::vector<double>& r = *scratch;
  r.clear();
  r.reserve(z.total());  // at most one triple per pixel: no growth after the first map of a size
  for (int y = 0; y < z.rows; ++y)
    for (int x = 1; x + 1 < z.cols; ++x) {
      const float a = z(y, x - 1), b = z(y, x), c = z(y, x + 1);
      if (!(a > 0 && b > 0 && c > 0)) continue;
      if (std::abs(a - b) > 0.05f * b || std::abs(c - b) > 0.05f * b) continue;
      const double m = b / 1000.0;
      r.push_back((a - 2.0 * b + c) / (m * m));
    }
  if (r.size() < 100) return NAN;
  // The standard deviation of the central 98% over 0.9346: robust to the few triples an edge leaves,
  // and, unlike the MAD, not zero on a map quantised to its unit where most second differences are 0
  // (fusion-default's v027, depth in whole mm: the MAD gave 0.0008 mm at 1 m for a sensor of 0.8).
  return TrimmedStandardDeviation(&r) / std::sqrt(6.0);
}

cv::Mat1f SensorDisparity(const cv::Mat1f& registered_mm, double focal_px, double baseline_mm, double noise_mm_at_1m, cv::Mat1f* sigma) {
  cv::Mat1f d;
  SensorDisparity(registered_mm, focal_px, baseline_mm, noise_mm_at_1m, &d, sigma);
  return d;
}

void SensorDisparity(const cv::Mat1f& registered_mm, double focal_px, double baseline_mm, double noise_mm_at_1m, cv::Mat1f* disparity,
                     cv::Mat1f* sigma) {
  if (!(focal_px > 0) || !(baseline_mm > 0) || !(noise_mm_at_1m > 0))
    throw Error("sensor disparity: the focal length, baseline and noise must be positive");
  const double fb = focal_px * baseline_mm, s = fb * noise_mm_at_1m / 1e6;  // (1 m)^2 in mm^2
  disparity->create(registered_mm.size()), sigma->create(registered_mm.size());
  for (int y = 0; y < registered_mm.rows; ++y) {
    const float* z = registered_mm[y];
    float* d = (*disparity)[y];
    float* e = (*sigma)[y];
    for (int x = 0; x < registered_mm.cols; ++x) {
      const bool has = z[x] > 0;
      d[x] = has ? static_cast<float>(fb / z[x]) : NAN;
      e[x] = has ? static_cast<float>(s) : NAN;
    }
  }
}

namespace {

DepthRegistration MakeRegistration(const RigCalibration& calib, const Rectification& rect, const RegistrationOptions& o) {
  if (!calib.depth) throw Error("the calibration has no depth model");
  if (!calib.Has("right")) throw Error("the calibration has no right camera");
  return DepthRegistration(calib, rect, o);
}

}  // namespace

FusionPipeline::FusionPipeline(const RigCalibration& calib, const Rectification& rect, const RegistrationOptions& registration,
                               const StereoOptions& stereo, const FusionOptions& fusion, double noise_mm_at_1m)
    : calib_(calib), reg_(MakeRegistration(calib, rect, registration)), stereo_(stereo), fusion_(fusion), noise_(noise_mm_at_1m) {
  for (const std::string& why : {stereo.Validate(), fusion.Validate()})
    if (!why.empty()) throw Error(why);
  if (!(noise_mm_at_1m >= 0)) throw Error("the sensor's noise must be 0 (estimated) or positive");
  RectificationMaps(calib.cameras.at("left"), rect.R1, rect.P1, rect.size, &lm1_, &lm2_);
  RectificationMaps(calib.cameras.at("right"), rect.R2, rect.P2, rect.size, &rm1_, &rm2_);
}

FusedFrame FusionPipeline::Run(const cv::Mat& left, const cv::Mat& right, const cv::Mat1w& raw) const {
  FusionWorkspace w;
  FusedFrame f;
  Run(left, right, raw, &w, &f);
  return f;
}

void FusionPipeline::Run(const cv::Mat& left, const cv::Mat& right, const cv::Mat1w& raw, FusionWorkspace* w, FusedFrame* f) const {
  for (const auto& [img, cam] : {std::make_pair(&left, "left"), std::make_pair(&right, "right")})
    if (img->cols != calib_.cameras.at(cam).width || img->rows != calib_.cameras.at(cam).height)
      throw Error(std::string("the ") + cam + " image is " + std::to_string(img->cols) + "x" + std::to_string(img->rows) + ", not the " +
                  cam + " camera's size");
  cv::remap(left, f->left_rect, lm1_, lm2_, cv::INTER_LINEAR);
  cv::remap(right, f->right_rect, rm1_, rm2_, cv::INTER_LINEAR);
  MatchStereo(f->left_rect, f->right_rect, stereo_, &w->stereo, &f->stereo);
  f->sensor_noise_mm_at_1m = noise_;
  if (noise_ == 0) {
    reg_.Corrected(raw, &w->corrected);
    f->sensor_noise_mm_at_1m = DepthNoiseAt1m(w->corrected, &w->noise_scratch);
    if (!(f->sensor_noise_mm_at_1m > 0)) throw Error("too few depth pixels to estimate the sensor's noise from; give it");
  }
  const Rectification& rect = reg_.rect();
  reg_.Register(raw, &w->registered);
  SensorDisparity(w->registered, rect.FocalPx(), rect.BaselineMm(), f->sensor_noise_mm_at_1m, &f->sensor, &f->sensor_sigma);
  FuseDisparities(f->stereo.disparity, f->stereo.sigma, f->sensor, f->sensor_sigma, fusion_, &f->fused);
}

}  // namespace rigcal
