#include "solver/evaluate/scene_check.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "io/error.h"

namespace rigcal {

std::string SceneCheckOptions::Validate() const {
  if (cols < 1 || rows < 1 || cols > 16 || rows > 16) return "the scene check's regions must be 1..16 across and down";
  for (size_t i = 0; i < distance_edges_mm.size(); ++i)
    if (!(distance_edges_mm[i] > 0) || (i > 0 && !(distance_edges_mm[i] > distance_edges_mm[i - 1])))
      return "the scene check's distance edges must be positive and increasing";
  if (block_px < 4 || block_px > 256 || min_block_pixels < 1 || min_blocks < 2) return "the scene check's blocks: 4 to 256 px, at least 1 pixel and 2 blocks";
  if (!(stereo_floor_px >= 0) || !(sgbm_floor_px >= 0)) return "the scene check's stereo floor must not be negative";
  if (!(max_stereo_sigma_px > 0) || !(edge_px > 0) || !(family_alarm > 0 && family_alarm < 1))
    return "the scene check's stereo sigma and edge must be positive, its alarm rate in (0, 1)";
  return "";
}

double TwoSidedNormalQuantile(double p) {
  double lo = 0, hi = 40;  // erfc(z / sqrt 2) = p, decreasing in z
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (std::erfc(mid / std::sqrt(2.0)) > p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  return v[m];
}

const char* const kRow[] = {"top", "middle", "bottom"}, * const kCol[] = {"left", "centre", "right"};

std::string RegionName(int c, int r, int cols, int rows) {
  if (cols == 3 && rows == 3) return std::string(kRow[r]) + " " + kCol[c];
  return "row " + std::to_string(r + 1) + " col " + std::to_string(c + 1);
}

// Pixels where the sensor's disparity is smooth (no depth edge within 2 px): its 5x5 range <= edge.
cv::Mat1b Smooth(const cv::Mat1f& sensor, double edge) {
  cv::Mat1f hi = sensor.clone(), lo = sensor.clone();
  hi.setTo(1e9f, sensor != sensor);  // NaN: an edge either way
  lo.setTo(-1e9f, sensor != sensor);
  const cv::Mat k = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5));
  cv::Mat1f mx, mn;
  cv::dilate(lo, mx, k);
  cv::erode(hi, mn, k);
  return (mx - mn) <= edge;
}

// Bilinear sample of a float image at (x, y); NaN outside.
float Sample(const cv::Mat1f& img, double x, int y) {
  const int x0 = static_cast<int>(std::floor(x));
  if (x0 < 0 || x0 + 1 >= img.cols || y < 0 || y >= img.rows) return NAN;
  const float a = static_cast<float>(x - x0);
  return (1 - a) * img(y, x0) + a * img(y, x0 + 1);
}

// The horizontal shift (px) to add to the sensor's disparity `d` over the block's pixels so that the
// right image R(x - d - shift, y) matches the left L(x, y) best, each with its mean removed and the
// left scaled to the right's contrast (the two cameras' exposure, gain and vignetting differ: with
// means removed only, a right camera of gain 0.7 read a 0.3 px error as 0.37,
// SceneCheck.PhotometricShiftMeasuresTheSensorsDisparityError), three Gauss-Newton steps from 0.
// NaN when the block has no gradient or contrast, or a sample falls outside.
double PhotometricShift(const cv::Mat1f& L, const cv::Mat1f& R, const std::vector<cv::Point>& px, const std::vector<float>& d) {
  const double n = static_cast<double>(px.size());
  double ml = 0, ll = 0;
  for (const cv::Point& p : px) ml += L(p.y, p.x), ll += static_cast<double>(L(p.y, p.x)) * L(p.y, p.x);
  ml /= n;
  const double sl = std::sqrt(std::max(0.0, ll / n - ml * ml));
  if (!(sl > 0)) return NAN;
  double shift = 0;
  std::vector<float> r(px.size()), g(px.size());
  for (int it = 0; it < 3; ++it) {
    double mr = 0, rr = 0;
    for (size_t i = 0; i < px.size(); ++i) {
      const double xr = px[i].x - d[i] - shift;
      r[i] = Sample(R, xr, px[i].y);
      g[i] = 0.5f * (Sample(R, xr + 1, px[i].y) - Sample(R, xr - 1, px[i].y));
      if (!std::isfinite(r[i]) || !std::isfinite(g[i])) return NAN;
      mr += r[i], rr += static_cast<double>(r[i]) * r[i];
    }
    mr /= n;
    const double sr = std::sqrt(std::max(0.0, rr / n - mr * mr));
    if (!(sr > 0)) return NAN;
    double eg = 0, gg = 0;
    for (size_t i = 0; i < px.size(); ++i) {
      const double e = (L(px[i].y, px[i].x) - ml) * (sr / sl) - (r[i] - mr);
      eg += e * g[i], gg += static_cast<double>(g[i]) * g[i];
    }
    if (!(gg > 0)) return NAN;
    // L' = R(x - d - shift - step) ~ R(.) - step g: step = -sum e g / sum g^2 with e = L' - R(.).
    shift -= eg / gg;
    if (std::abs(shift) > 2) return NAN;  // not the same surface
  }
  return shift;
}

}  // namespace

SceneCheck::SceneCheck(cv::Size size, double fb, const SceneCheckOptions& o) : size_(size), fb_(fb), o_(o) {
  if (const std::string why = o.Validate(); !why.empty()) throw Error(why);
  if (size.width <= 0 || size.height <= 0 || !(fb > 0)) throw Error("the scene check needs a rectified size and a positive focal length x baseline");
  samples_.resize(static_cast<size_t>(o.cols * o.rows) * (o.distance_edges_mm.size() + 1));
}

int SceneCheck::GroupOf(int x, int y, double z) const {
  const int c = std::min(o_.cols - 1, x * o_.cols / size_.width), r = std::min(o_.rows - 1, y * o_.rows / size_.height);
  const int band = static_cast<int>(std::upper_bound(o_.distance_edges_mm.begin(), o_.distance_edges_mm.end(), z) - o_.distance_edges_mm.begin());
  return (r * o_.cols + c) * static_cast<int>(o_.distance_edges_mm.size() + 1) + band;
}

void SceneCheck::Add(const cv::Mat1f& stereo, const cv::Mat1f& stereo_sigma, const cv::Mat1f& sensor, const std::vector<cv::Mat1f>& perturbed,
                     const cv::Mat& left_rect, const cv::Mat& right_rect) {
  if (stereo.size() != size_ || stereo_sigma.size() != size_ || sensor.size() != size_)
    throw Error("the scene check: the maps are not of the rectified size");
  const bool photometric = !left_rect.empty();
  cv::Mat1f L, R;
  if (photometric) {
    if (left_rect.size() != size_ || right_rect.size() != size_ || left_rect.type() != CV_8UC1 || right_rect.type() != CV_8UC1)
      throw Error("the scene check: the rectified images must be 8-bit grey of the rectified size");
    left_rect.convertTo(L, CV_32F);
    right_rect.convertTo(R, CV_32F);
  }
  for (const cv::Mat1f& p : perturbed)
    if (p.size() != size_) throw Error("the scene check: a perturbed sensor map is not of the rectified size");
  const cv::Mat1b smooth = Smooth(sensor, o_.edge_px);
  struct Block {
    std::vector<double> r, z;
    std::vector<std::vector<double>> rk;
    std::vector<cv::Point> px;
    std::vector<float> d;
  };
  std::map<std::pair<int, int>, Block> blocks;  // (group, block index) -> values
  const int bx = (size_.width + o_.block_px - 1) / o_.block_px;
  for (int y = 0; y < size_.height; ++y)
    for (int x = 0; x < size_.width; ++x) {
      const float ds = stereo(y, x), dd = sensor(y, x);
      if (!(ds > 0) || !(dd > 0) || !(stereo_sigma(y, x) <= o_.max_stereo_sigma_px) || !smooth(y, x)) continue;
      const double z = fb_ / dd;
      Block& b = blocks[{GroupOf(x, y, z), (y / o_.block_px) * bx + x / o_.block_px}];
      b.r.push_back(ds - dd);
      b.z.push_back(z);
      if (std::abs(ds - dd) <= 1.0f) b.px.emplace_back(x, y), b.d.push_back(dd);  // both see one surface: aligned photometrically
      b.rk.resize(perturbed.size());
      // A perturbation's effect on the block: the sensor's change (stereo minus sensor moves by d - d_k).
      for (size_t k = 0; k < perturbed.size(); ++k)
        if (perturbed[k](y, x) > 0) b.rk[k].push_back(dd - perturbed[k](y, x));
    }
  std::vector<std::pair<int, Sample>> found;
  for (const auto& [key, b] : blocks) {
    if (static_cast<int>(b.r.size()) < o_.min_block_pixels) continue;
    // Photometric where most of the block's pixels agree within 1 px; where most do not (a gross
    // error, or the stereo matched another surface), StereoSGBM's median: its 0.1 px bias is nothing
    // beside the disagreement, and dropping such blocks would let a gross error go unjudged.
    const bool aligned = photometric && b.px.size() * 2 >= b.r.size();
    Sample s{aligned ? PhotometricShift(L, R, b.px, b.d) : Median(b.r), Median(b.z), static_cast<int>(b.r.size()), {}};
    if (!std::isfinite(s.median_px)) s.median_px = Median(b.r);
    for (const auto& rk : b.rk) s.shifts.push_back(rk.size() * 2 >= b.r.size() ? Median(rk) : 0.0);
    found.emplace_back(key.first, std::move(s));
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (frames_ > 0 && photometric != photometric_) throw Error("the scene check: frames with and without the rectified images cannot be mixed");
  photometric_ = photometric;
  ++frames_;
  for (auto& [g, s] : found) samples_[static_cast<size_t>(g)].push_back(std::move(s));
}

SceneCheckResult SceneCheck::Finish() const {
  std::lock_guard<std::mutex> lock(mutex_);
  SceneCheckResult res;
  res.frames = frames_;
  const size_t bands = o_.distance_edges_mm.size() + 1;
  for (size_t g = 0; g < samples_.size(); ++g) {
    const std::vector<Sample>& s = samples_[g];
    SceneGroup grp;
    const int band = static_cast<int>(g % bands), cell = static_cast<int>(g / bands);
    grp.region = RegionName(cell % o_.cols, cell / o_.cols, o_.cols, o_.rows);
    grp.min_mm = band == 0 ? 0 : o_.distance_edges_mm[band - 1];
    grp.max_mm = band == static_cast<int>(bands) - 1 ? INFINITY : o_.distance_edges_mm[band];
    grp.blocks = static_cast<int>(s.size());
    if (grp.blocks == 0) continue;
    // The blocks' median and its standard error from their MAD (1.2533 x 1.4826 MAD / sqrt n for a
    // normal scatter): a block the stereo matched wrongly as a whole does not move it.
    std::vector<double> m, z;
    std::vector<std::vector<double>> shifts(s[0].shifts.size());
    for (const Sample& b : s) {
      m.push_back(b.median_px), z.push_back(b.depth_mm), grp.pixels += b.pixels;
      for (size_t k = 0; k < shifts.size() && k < b.shifts.size(); ++k) shifts[k].push_back(b.shifts[k]);
    }
    const double n = grp.blocks;
    grp.mean_px = Median(m);
    grp.depth_mm = Median(z);
    grp.mean_mm = grp.mean_px * grp.depth_mm * grp.depth_mm / fb_;  // d = fB / Z: dZ = -Z^2 dd / fB, sensor minus stereo
    std::vector<double> dev;
    for (double v : m) dev.push_back(std::abs(v - grp.mean_px));
    grp.se_px = 1.2533 * 1.4826 * Median(dev) / std::sqrt(n);
    std::vector<double> shift;
    for (const auto& sk : shifts) shift.push_back(Median(sk));
    double c2 = 0;
    for (double v : shift) c2 += v * v;  // the perturbations are the covariance's sigma directions
    grp.calibration_px = std::sqrt(c2);
    grp.judged = grp.blocks >= o_.min_blocks;
    const double floor = photometric_ ? o_.stereo_floor_px : o_.sgbm_floor_px;
    grp.ratio = std::abs(grp.mean_px) / std::sqrt(grp.se_px * grp.se_px + floor * floor + c2);
    res.groups.push_back(grp);
  }
  const int judged = static_cast<int>(std::count_if(res.groups.begin(), res.groups.end(), [](const SceneGroup& g) { return g.judged; }));
  res.limit = TwoSidedNormalQuantile(o_.family_alarm / std::max(1, judged));
  res.consistent = judged > 0;  // a check that judged nothing has not passed
  for (SceneGroup& g : res.groups) {
    g.consistent = !g.judged || g.ratio <= res.limit;
    res.consistent = res.consistent && g.consistent;
  }
  return res;
}

std::string SceneCheckResult::Summary() const {
  std::ostringstream s;
  s.precision(3);
  const int judged = static_cast<int>(std::count_if(groups.begin(), groups.end(), [](const SceneGroup& g) { return g.judged; }));
  const int bad = static_cast<int>(std::count_if(groups.begin(), groups.end(), [](const SceneGroup& g) { return !g.consistent; }));
  const SceneGroup* worst = nullptr;
  for (const SceneGroup& g : groups)
    if (g.judged && (!worst || g.ratio > worst->ratio)) worst = &g;
  s << "scene check over " << frames << " frames: ";
  if (judged == 0) return s.str() + "not judged (no region and distance has enough textured pixels that both stereo and sensor see)";
  s << (consistent ? "consistent" : "INCONSISTENT") << ", " << bad << " of " << judged << " regions and distances beyond " << limit
    << " of their sigmas; worst " << worst->region << " at " << worst->depth_mm / 1000 << " m: " << worst->mean_mm << " mm ("
    << worst->ratio << " sigmas)";
  return s.str();
}

std::string SceneCheckResult::Markdown() const {
  std::ostringstream s;
  s.precision(4);
  s << "# Scene check\n\n" << Summary() << "\n\nStereo minus sensor disparity where both see textured, smooth surfaces, by region of the "
    << "rectified left view and distance; each block gives one sample (its photometric shift, or where most of its pixels disagree "
    << "by more than 1 px StereoSGBM's median), the group's value is their median. `mm`: the sensor's depth minus the stereo's. "
    << "`calibration`: what the sigmas of the sensor's registration (T_left_ir, the depth shift, the IR camera, the depth model) move the mean by "
    << "(0 when the calibration has none). Judged with at least the "
    << "option's blocks; the limit keeps a correct calibration's chance of being called inconsistent at the option's alarm rate.\n\n"
    << "| region | distance [m] | blocks | pixels | depth [m] | median [px] | median [mm] | SE [px] | calibration [px] | ratio | verdict |\n"
    << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const SceneGroup& g : groups) {
    s << "| " << g.region << " | " << g.min_mm / 1000 << "-" << (std::isfinite(g.max_mm) ? std::to_string(g.max_mm / 1000).substr(0, 4) : "") << " | "
      << g.blocks << " | " << g.pixels << " | " << g.depth_mm / 1000 << " | " << g.mean_px << " | " << g.mean_mm << " | " << g.se_px << " | "
      << g.calibration_px << " | " << g.ratio << " | " << (!g.judged ? "too few blocks" : g.consistent ? "consistent" : "**disagrees**") << " |\n";
  }
  return s.str();
}

}  // namespace rigcal
