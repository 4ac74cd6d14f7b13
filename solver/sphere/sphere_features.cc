#include "solver/sphere/sphere_features.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

namespace rigcal {

std::string FitOutlineEllipse(const std::vector<Eigen::Vector2d>& points, OutlineEllipse* e) {
  if (points.size() < 5) return "an ellipse needs at least 5 outline points, got " + std::to_string(points.size());
  std::vector<cv::Point2f> pts;
  for (const auto& p : points) {
    if (!p.allFinite()) return "an outline point is not finite";
    pts.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  }
  const cv::RotatedRect r = cv::fitEllipseDirect(pts);
  const double a = 0.5 * r.size.width, b = 0.5 * r.size.height;
  if (!(a > 0.5 && b > 0.5) || !std::isfinite(r.center.x) || !std::isfinite(r.center.y))
    return "the outline points fit no ellipse (degenerate, e.g. on a line)";
  // (x', y') = rotation by -angle of (x - centre): x'^2 / a^2 + y'^2 / b^2 - 1 = 0 on the ellipse.
  const double th = r.angle * M_PI / 180.0, c = std::cos(th), s = std::sin(th);
  Eigen::Matrix3d M;
  M << c, s, -(c * r.center.x + s * r.center.y), -s, c, s * r.center.x - c * r.center.y, 0, 0, 1;
  const Eigen::Matrix3d E = -(M.transpose() * Eigen::Vector3d(1 / (a * a), 1 / (b * b), -1).asDiagonal() * M);
  e->conic = E / E.norm();
  e->centre = Eigen::Vector2d(r.center.x, r.center.y);
  e->radius_px = std::sqrt(a * b);
  double ss = 0;
  for (const auto& p : points) {
    const Eigen::Vector3d x(p.x(), p.y(), 1);
    const double f = x.dot(e->conic * x);
    const Eigen::Vector2d g = 2 * (e->conic * x).head<2>();
    ss += f * f / std::max(1e-300, g.squaredNorm());
  }
  e->rms_px = std::sqrt(ss / points.size());
  return "";
}

namespace {

struct Region {
  std::vector<Eigen::Vector3d> pixels;  // (u, v, Z)
  std::vector<Eigen::Vector3d> points;  // back-projected, mm
};

std::vector<Region> DepthRegions(const cv::Mat1d& z, const Camera& cam, double radius_mm, double max_area_factor) {
  cv::Mat1b ok(z.size(), uchar(0));
  auto near = [&](double a, double b) { return std::abs(a - b) <= std::max(30.0, 0.03 * std::min(a, b)); };
  for (int v = 0; v < z.rows; ++v)
    for (int u = 0; u < z.cols; ++u) {
      if (!(z(v, u) > 0)) continue;
      bool edge = false;
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4 && !edge; ++k) {
        const int uu = u + du[k], vv = v + dv[k];
        if (uu < 0 || vv < 0 || uu >= z.cols || vv >= z.rows || !(z(vv, uu) > 0)) continue;
        edge = !near(z(v, u), z(vv, uu));
      }
      ok(v, u) = edge ? 0 : 255;
    }
  cv::Mat1i labels;
  const int n = cv::connectedComponents(ok, labels, 4, CV_32S);
  std::vector<Region> regions(n);
  for (int v = 0; v < z.rows; ++v)
    for (int u = 0; u < z.cols; ++u) {
      const int l = labels(v, u);
      if (l <= 0) continue;
      Eigen::Vector3d ray;
      if (!cam.Unproject(Eigen::Vector2d(u, v), &ray)) continue;
      regions[l].pixels.emplace_back(u, v, z(v, u));
      regions[l].points.push_back(ray * z(v, u));
    }
  // A ball at depth Z covers about pi (f r / Z)^2 pixels: far larger regions are walls or floors,
  // far smaller ones specks.
  std::vector<Region> plausible;
  for (auto& r : regions) {
    if (r.pixels.size() < 30) continue;
    std::vector<double> zs;
    for (const auto& p : r.pixels) zs.push_back(p.z());
    std::nth_element(zs.begin(), zs.begin() + zs.size() / 2, zs.end());
    const double expected = M_PI * std::pow(cam.fx() * radius_mm / zs[zs.size() / 2], 2);
    if (r.pixels.size() > 0.15 * expected && r.pixels.size() < max_area_factor * expected) plausible.push_back(std::move(r));
  }
  return plausible;
}

std::vector<int> Inliers(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& c, double r) {
  std::vector<int> in;
  for (size_t i = 0; i < pts.size(); ++i)
    if (std::abs((pts[i] - c).norm() - r) <= std::max(5.0, 0.01 * pts[i].z())) in.push_back(static_cast<int>(i));
  return in;
}

}  // namespace

bool FitSphereRansac(const std::vector<Eigen::Vector3d>& points, const BallSearch& s, uint64_t seed, SphereFit* fit,
                     std::vector<int>* inliers) {
  if (points.size() < 10) return false;
  const double radius_mm = s.radius_mm;
  std::mt19937_64 gen(seed);
  std::uniform_int_distribution<size_t> pick(0, points.size() - 1);
  std::vector<int> best_in;
  for (int it = 0; it < 200; ++it) {
    std::vector<Eigen::Vector3d> sample;
    for (int k = 0; k < 4; ++k) sample.push_back(points[pick(gen)]);
    SphereFit f;
    if (!FitSphere(sample, 0.0, &f) || std::abs(f.radius_mm - radius_mm) > s.radius_tolerance * radius_mm) continue;
    std::vector<int> in = Inliers(points, f.centre, s.hold_radius ? radius_mm : f.radius_mm);
    if (in.size() > best_in.size()) best_in = std::move(in);
  }
  // Refit on the inliers, twice (inliers of the refined sphere).
  bool ok = best_in.size() >= 10;
  for (int round = 0; round < 2 && ok; ++round) {
    std::vector<Eigen::Vector3d> pts;
    for (int i : best_in) pts.push_back(points[i]);
    ok = FitSphere(pts, s.hold_radius ? radius_mm : 0.0, fit);
    if (ok) best_in = Inliers(points, fit->centre, fit->radius_mm);
    ok = ok && best_in.size() >= 10;
  }
  if (ok) *inliers = best_in;
  return ok;
}

cv::Mat1d DepthMapMm(const cv::Mat1w& raw, const DepthMeasurement& m, const DepthCorrector* to_mm, std::string* why) {
  if (raw.empty()) {
    *why = "empty depth map";
    return {};
  }
  if (m.encoding != DepthEncoding::kDepthMm && !to_mm) {
    *why = "this map holds Kinect disparity and no depth model to turn it into mm was given";
    return {};
  }
  cv::Mat1d z(raw.size(), 0.0);
  for (int v = 0; v < raw.rows; ++v)
    for (int u = 0; u < raw.cols; ++u) {
      if (!m.IsMeasurement(raw(v, u))) continue;
      double zz = m.Value(raw(v, u));
      if (m.encoding != DepthEncoding::kDepthMm && !to_mm->Corrected(0.0, zz, &zz)) continue;
      if (std::isfinite(zz) && zz > 0) z(v, u) = zz;
    }
  return z;
}

BallInDepth FindBallInDepthMm(const cv::Mat1d& z, const Camera& depth_camera, const BallSearch& s, uint64_t seed) {
  BallInDepth out;
  const std::string r = std::to_string(static_cast<int>(s.radius_mm));
  const std::vector<Region> regions = DepthRegions(z, depth_camera, s.radius_mm, s.max_area_factor);
  if (regions.empty()) {
    out.problem = "no region of the depth map has the size of a ball of radius " + r + " mm";
    return out;
  }
  size_t best = 0;
  for (const Region& reg : regions) {
    SphereFit fit;
    std::vector<int> in;
    if (!FitSphereRansac(reg.points, s, seed, &fit, &in)) continue;
    if (in.size() <= best || in.size() < 0.5 * reg.points.size()) continue;
    best = in.size();
    out.fit = fit;
    out.pixels.clear();
    for (int i : in) out.pixels.push_back(reg.pixels[i]);
  }
  if (best == 0) out.problem = "no region of the depth map fits a sphere of radius " + r + " mm";
  return out;
}

BallInDepth FindBallInDepth(const cv::Mat1w& raw, const DepthMeasurement& m, const Camera& depth_camera, double radius_mm,
                            uint64_t seed, const DepthCorrector* to_mm) {
  BallInDepth out;
  const cv::Mat1d z = DepthMapMm(raw, m, to_mm, &out.problem);
  if (z.empty()) return out;
  BallSearch s;
  s.radius_mm = radius_mm;
  return FindBallInDepthMm(z, depth_camera, s, seed);
}

}  // namespace rigcal
