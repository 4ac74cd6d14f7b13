#include "solver/apply/fuse.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "io/error.h"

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

cv::Mat Grey(const cv::Mat& m) {
  if (m.channels() == 1) return m;
  cv::Mat g;
  cv::cvtColor(m, g, m.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return g;
}

// The grey values' standard deviation over each pixel's block: the texture the match had.
cv::Mat1f Texture(const cv::Mat& grey, int block) {
  cv::Mat1f f, mean, mean2;
  grey.convertTo(f, CV_32F);
  cv::boxFilter(f, mean, CV_32F, cv::Size(block, block));
  cv::boxFilter(f.mul(f), mean2, CV_32F, cv::Size(block, block));
  cv::Mat1f var = mean2 - mean.mul(mean);
  cv::Mat1f sd;
  cv::sqrt(cv::max(var, 0.0f), sd);
  return sd;
}

}  // namespace

StereoDisparity MatchStereo(const cv::Mat& left_rect, const cv::Mat& right_rect, const StereoOptions& o) {
  if (const std::string why = o.Validate(); !why.empty()) throw Error("stereo options: " + why);
  if (left_rect.empty() || left_rect.size() != right_rect.size() || left_rect.type() != right_rect.type() || left_rect.depth() != CV_8U)
    throw Error("stereo: the rectified images must be 8-bit and of one size (left " + std::to_string(left_rect.cols) + "x" +
                std::to_string(left_rect.rows) + ", right " + std::to_string(right_rect.cols) + "x" + std::to_string(right_rect.rows) + ")");
  const cv::Mat l = Grey(left_rect), r = Grey(right_rect);
  cv::Mat disp16;
  o.Matcher(l.cols)->compute(l, r, disp16);  // CV_16S, 1/16 px; (min_disparity - 1) * 16 where there is none
  const cv::Mat1f texture = Texture(l, o.block_size);
  StereoDisparity out;
  out.disparity.create(l.size());
  out.sigma.create(l.size());
  for (int y = 0; y < l.rows; ++y) {
    const int16_t* d = disp16.ptr<int16_t>(y);
    for (int x = 0; x < l.cols; ++x) {
      if (d[x] <= 0) {
        out.disparity(y, x) = out.sigma(y, x) = NAN;
        continue;
      }
      out.disparity(y, x) = d[x] / 16.0f;
      const double t = std::max(1e-3, static_cast<double>(texture(y, x)));
      out.sigma(y, x) = static_cast<float>(o.sigma_px * std::max(1.0, o.texture_ref / t));
    }
  }
  return out;
}

FusedDisparity FuseDisparities(const cv::Mat1f& stereo, const cv::Mat1f& stereo_sigma, const cv::Mat1f& sensor,
                               const cv::Mat1f& sensor_sigma, const FusionOptions& o) {
  if (const std::string why = o.Validate(); !why.empty()) throw Error("fusion options: " + why);
  if (stereo.size() != sensor.size() || stereo_sigma.size() != stereo.size() || sensor_sigma.size() != sensor.size())
    throw Error("fusion: the stereo and sensor maps and their sigmas must be of one size");
  FusedDisparity f;
  f.disparity = cv::Mat1f(stereo.size(), NAN);
  f.sigma = cv::Mat1f(stereo.size(), NAN);
  f.source = cv::Mat1b(stereo.size(), kFusedNone);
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
  return f;
}

double DepthNoiseAt1m(const cv::Mat1f& z) {
  std::vector<double> r;
  for (int y = 0; y < z.rows; ++y)
    for (int x = 1; x + 1 < z.cols; ++x) {
      const float a = z(y, x - 1), b = z(y, x), c = z(y, x + 1);
      if (!(a > 0 && b > 0 && c > 0)) continue;
      if (std::abs(a - b) > 0.05f * b || std::abs(c - b) > 0.05f * b) continue;
      const double m = b / 1000.0;
      r.push_back((a - 2.0 * b + c) / (m * m));
    }
  if (r.size() < 100) return NAN;
  // The RMS of the central 98% over 0.9346 (a normal's RMS within its 1st-99th percentiles): robust
  // to the few triples an edge leaves, and, unlike the MAD, not zero on a map quantised to its unit
  // where most second differences are 0 (fusion-default's v027, depth in whole mm: the MAD gave
  // 0.0008 mm at 1 m for a sensor of 0.8).
  std::sort(r.begin(), r.end());
  const size_t cut = r.size() / 100;
  double sum = 0, sq = 0;
  for (size_t i = cut; i + cut < r.size(); ++i) sum += r[i], sq += r[i] * r[i];
  const double n = static_cast<double>(r.size() - 2 * cut), var = std::max(0.0, sq / n - (sum / n) * (sum / n));
  return std::sqrt(var) / 0.9346 / std::sqrt(6.0);
}

cv::Mat1f SensorDisparity(const cv::Mat1f& registered_mm, double focal_px, double baseline_mm, double noise_mm_at_1m, cv::Mat1f* sigma) {
  if (!(focal_px > 0) || !(baseline_mm > 0) || !(noise_mm_at_1m > 0))
    throw Error("sensor disparity: the focal length, baseline and noise must be positive");
  const double fb = focal_px * baseline_mm, s = fb * noise_mm_at_1m / 1e6;  // (1 m)^2 in mm^2
  cv::Mat1f d(registered_mm.size(), NAN);
  *sigma = cv::Mat1f(registered_mm.size(), NAN);
  for (int y = 0; y < d.rows; ++y)
    for (int x = 0; x < d.cols; ++x)
      if (registered_mm(y, x) > 0) d(y, x) = static_cast<float>(fb / registered_mm(y, x)), (*sigma)(y, x) = static_cast<float>(s);
  return d;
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
  for (const auto& [img, cam] : {std::make_pair(&left, "left"), std::make_pair(&right, "right")})
    if (img->cols != calib_.cameras.at(cam).width || img->rows != calib_.cameras.at(cam).height)
      throw Error(std::string("the ") + cam + " image is " + std::to_string(img->cols) + "x" + std::to_string(img->rows) + ", not the " +
                  cam + " camera's size");
  FusedFrame f;
  cv::remap(left, f.left_rect, lm1_, lm2_, cv::INTER_LINEAR);
  cv::remap(right, f.right_rect, rm1_, rm2_, cv::INTER_LINEAR);
  f.stereo = MatchStereo(f.left_rect, f.right_rect, stereo_);
  f.sensor_noise_mm_at_1m = noise_;
  if (noise_ == 0) {
    f.sensor_noise_mm_at_1m = DepthNoiseAt1m(CorrectedDepthMm(*calib_.depth, raw));
    if (!(f.sensor_noise_mm_at_1m > 0)) throw Error("too few depth pixels to estimate the sensor's noise from; give it");
  }
  const Rectification& rect = reg_.rect();
  f.sensor = SensorDisparity(reg_.Register(raw), rect.FocalPx(), rect.BaselineMm(), f.sensor_noise_mm_at_1m, &f.sensor_sigma);
  f.fused = FuseDisparities(f.stereo.disparity, f.stereo.sigma, f.sensor, f.sensor_sigma, fusion_);
  return f;
}

}  // namespace rigcal
