#include "io/detect_sphere.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace rigcal {

namespace {

double Bilinear(const cv::Mat1f& m, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= m.cols || y0 + 1 >= m.rows) return 0.0;
  const double a = x - x0, b = y - y0;
  return (1 - a) * (1 - b) * m(y0, x0) + a * (1 - b) * m(y0, x0 + 1) + (1 - a) * b * m(y0 + 1, x0) + a * b * m(y0 + 1, x0 + 1);
}

// Moves each point along the outline's normal (from the ellipse centre) to the peak of the gradient
// magnitude: samples at -2..2 px, a parabola through the largest and its neighbours.
std::vector<Eigen::Vector2d> RefineAcross(const cv::Mat1f& mag, const std::vector<cv::Point>& contour, const cv::Point2f& centre) {
  std::vector<Eigen::Vector2d> out;
  for (const auto& p : contour) {
    Eigen::Vector2d n(p.x - centre.x, p.y - centre.y);
    if (!(n.norm() > 0)) continue;
    n.normalize();
    double best = -1;
    int k_best = 0;
    double s[9];
    for (int k = -4; k <= 4; ++k) {
      s[k + 4] = Bilinear(mag, p.x + 0.5 * k * n.x(), p.y + 0.5 * k * n.y());
      if (s[k + 4] > best) best = s[k + 4], k_best = k;
    }
    double off = 0.5 * k_best;
    if (k_best > -4 && k_best < 4) {
      const double l = s[k_best + 3], c = s[k_best + 4], r = s[k_best + 5], den = l - 2 * c + r;
      if (den < 0) off += 0.5 * 0.5 * (l - r) / den;
    }
    out.emplace_back(p.x + off * n.x(), p.y + off * n.y());
  }
  return out;
}

}  // namespace

BallOutline DetectBall(const cv::Mat& grey_in, int min_points, double max_rms_px) {
  BallOutline out;
  if (grey_in.empty() || grey_in.channels() != 1) {
    out.problem = "not a single-channel image";
    return out;
  }
  cv::Mat grey8;
  if (grey_in.depth() == CV_16U) {
    double lo, hi;
    cv::minMaxLoc(grey_in, &lo, &hi);
    grey_in.convertTo(grey8, CV_8U, hi > lo ? 255.0 / (hi - lo) : 1.0, hi > lo ? -lo * 255.0 / (hi - lo) : 0.0);
  } else {
    grey_in.convertTo(grey8, CV_8U);
  }
  cv::Mat blurred, edges;
  cv::GaussianBlur(grey8, blurred, cv::Size(5, 5), 1.0);
  cv::Canny(blurred, edges, 20, 60, 3, true);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(edges, contours, cv::RETR_LIST, cv::CHAIN_APPROX_NONE);
  cv::Mat1f gx, gy, mag;
  cv::Mat1f bf;
  blurred.convertTo(bf, CV_32F);
  cv::Sobel(bf, gx, CV_32F, 1, 0, 3);
  cv::Sobel(bf, gy, CV_32F, 0, 1, 3);
  cv::magnitude(gx, gy, mag);
  double best_area = 0;
  for (const auto& c : contours) {
    if (static_cast<int>(c.size()) < min_points) continue;
    std::vector<cv::Point2f> pf(c.begin(), c.end());
    const cv::RotatedRect e = cv::fitEllipseDirect(pf);
    const double a = 0.5 * e.size.width, b = 0.5 * e.size.height;
    if (!(a > 3 && b > 3) || std::max(a, b) > 3 * std::min(a, b)) continue;
    // A closed outline goes round: its points cover the ellipse's perimeter (Ramanujan's estimate).
    const double perimeter = M_PI * (3 * (a + b) - std::sqrt((3 * a + b) * (a + 3 * b)));
    if (c.size() < 0.7 * perimeter) continue;
    const std::vector<Eigen::Vector2d> pts = RefineAcross(mag, c, e.center);
    // Distance from the ellipse, to first order: |f| / |grad f| of its conic.
    const double th = e.angle * M_PI / 180, ct = std::cos(th), st = std::sin(th);
    double ss = 0;
    for (const auto& p : pts) {
      const double dx = p.x() - e.center.x, dy = p.y() - e.center.y;
      const double x = ct * dx + st * dy, y = -st * dx + ct * dy;
      const double f = x * x / (a * a) + y * y / (b * b) - 1, g = 2 * std::hypot(x / (a * a), y / (b * b));
      ss += g > 0 ? (f / g) * (f / g) : 0;
    }
    const double rms = std::sqrt(ss / pts.size());
    if (rms > max_rms_px || M_PI * a * b <= best_area) continue;
    best_area = M_PI * a * b;
    out.points = pts;
    out.ellipse_rms_px = rms;
  }
  if (out.points.empty()) out.problem = "no closed, elliptical outline of a ball found";
  return out;
}

}  // namespace rigcal
