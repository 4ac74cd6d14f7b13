#include "io/report_images.h"

#include <set>

#include <algorithm>
#include <cmath>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "io/atomic_file.h"

namespace rigcal {

namespace {

std::string Fmt(double v, int prec = 3) {
  std::ostringstream s;
  s.precision(prec);
  s << v;
  return s.str();
}

void Title(cv::Mat& img, const std::string& text, int y = 22) {
  cv::putText(img, text, cv::Point(10, y), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(img, text, cv::Point(10, y), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
}

}  // namespace

void WriteMapImage(const std::string& path, const cv::Mat1f& map, const std::string& title) {
  double lo, hi;
  cv::minMaxLoc(map, &lo, &hi);
  cv::Mat u8;
  map.convertTo(u8, CV_8U, hi > lo ? 255.0 / (hi - lo) : 1.0, hi > lo ? -lo * 255.0 / (hi - lo) : 0.0);
  cv::Mat colour;
  cv::applyColorMap(u8, colour, cv::COLORMAP_TURBO);
  // A colour bar along the bottom with its ends labelled.
  cv::Mat bar(30, colour.cols, CV_8U);
  for (int x = 0; x < bar.cols; ++x) bar.col(x).setTo(255 * x / std::max(1, bar.cols - 1));
  cv::Mat bar_colour;
  cv::applyColorMap(bar, bar_colour, cv::COLORMAP_TURBO);
  cv::Mat out;
  cv::vconcat(colour, bar_colour, out);
  Title(out, title);
  Title(out, Fmt(lo), out.rows - 8);
  cv::putText(out, Fmt(hi), cv::Point(out.cols - 80, out.rows - 8), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 2);
  WriteImageAtomically(path, out);
}

void WriteMapPanels(const std::string& path, const std::vector<cv::Mat1f>& maps, const std::vector<std::string>& titles,
                    const std::string& title) {
  if (maps.empty()) return;
  // One colour scale for all panels, from 0 to the largest finite value; NaN (no ray) is black.
  double hi = 1e-12;
  for (const cv::Mat1f& m : maps)
    for (int y = 0; y < m.rows; ++y)
      for (int x = 0; x < m.cols; ++x)
        if (std::isfinite(m(y, x))) hi = std::max(hi, static_cast<double>(m(y, x)));
  // Each panel 640 px wide (full-size maps shrunk, sampled grids enlarged), 6 px apart, drawn into
  // one canvas: a head row for the title, the panels, the colour bar.
  const int pw = 640, gap = 6, head = 30, bar_h = 30;
  int ph = 0;
  for (const cv::Mat1f& m : maps) ph = std::max(ph, static_cast<int>(std::lround(m.rows * double(pw) / std::max(1, m.cols))));
  const int width = static_cast<int>(maps.size()) * pw + (static_cast<int>(maps.size()) - 1) * gap;
  cv::Mat out(head + ph + bar_h, width, CV_8UC3, cv::Scalar(255, 255, 255));
  out.rowRange(0, head).setTo(cv::Scalar(60, 60, 60));
  for (size_t i = 0; i < maps.size(); ++i) {
    cv::Mat1f small;
    cv::resize(maps[i], small, cv::Size(pw, std::min(ph, static_cast<int>(std::lround(maps[i].rows * double(pw) / std::max(1, maps[i].cols))))), 0, 0,
               cv::INTER_NEAREST);
    cv::Mat1b u8(small.size()), invalid(small.size());
    for (int y = 0; y < small.rows; ++y)
      for (int x = 0; x < small.cols; ++x) {
        const float v = small(y, x);
        invalid(y, x) = std::isfinite(v) ? 0 : 255;
        u8(y, x) = std::isfinite(v) ? cv::saturate_cast<uchar>(255.0 * v / hi) : 0;
      }
    cv::Mat panel = out(cv::Rect(static_cast<int>(i) * (pw + gap), head, pw, small.rows));
    cv::applyColorMap(u8, panel, cv::COLORMAP_TURBO);
    panel.setTo(cv::Scalar(0, 0, 0), invalid);
    Title(panel, i < titles.size() ? titles[i] : "");
  }
  cv::Mat1b bar(bar_h, width);
  for (int x = 0; x < width; ++x) bar.col(x).setTo(255 * x / std::max(1, width - 1));
  cv::Mat bar_colour = out.rowRange(head + ph, head + ph + bar_h);
  cv::applyColorMap(bar, bar_colour, cv::COLORMAP_TURBO);
  Title(out, title);
  Title(out, "0", out.rows - 8);
  cv::putText(out, Fmt(hi), cv::Point(out.cols - 90, out.rows - 8), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 2);
  WriteImageAtomically(path, out);
}

void WriteResidualVectors(const std::string& path, cv::Size size,
                          const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& residuals, const std::string& title) {
  const double shrink = size.width > 1000 ? 0.5 : 1.0;
  cv::Mat img(cv::Size(static_cast<int>(size.width * shrink), static_cast<int>(size.height * shrink)), CV_8UC3, cv::Scalar(255, 255, 255));
  std::vector<double> len;
  for (const auto& [p, r] : residuals) len.push_back(r.norm());
  double p99 = 1e-9;
  if (!len.empty()) {
    std::sort(len.begin(), len.end());
    p99 = std::max(1e-9, len[std::min(len.size() - 1, len.size() * 99 / 100)]);
  }
  const double scale = 20.0 / p99;
  for (const auto& [p, r] : residuals) {
    const cv::Point2d a(p.x() * shrink, p.y() * shrink), b = a + cv::Point2d(r.x() * scale, r.y() * scale);
    cv::line(img, a, b, r.norm() > 3 * p99 ? cv::Scalar(0, 0, 255) : cv::Scalar(200, 80, 0), 1, cv::LINE_AA);
    cv::circle(img, a, 1, cv::Scalar(0, 0, 0), -1);
  }
  Title(img, title + ": residual x" + Fmt(scale, 3) + " (20 px = " + Fmt(p99) + " px, 99th percentile)");
  WriteImageAtomically(path, img);
}

void WriteFrameBars(const std::string& path, const std::map<std::string, std::map<std::string, double>>& frame_rms,
                    const std::map<std::string, std::set<std::string>>& left_out) {
  const int row_h = 180, bar_w = 14;
  // Every type's frames: those in the solution and those left out (drawn red, full height).
  std::map<std::string, std::map<std::string, double>> rows = frame_rms;
  for (const auto& [kind, stems] : left_out)
    for (const auto& s : stems) rows[kind].emplace(s, NAN);
  size_t most = 1;
  for (const auto& [k, f] : rows) most = std::max(most, f.size());
  cv::Mat img(static_cast<int>(rows.size()) * row_h + 10, static_cast<int>(most) * (bar_w + 2) + 120, CV_8UC3, cv::Scalar(255, 255, 255));
  int row = 0;
  for (const auto& [kind, frames] : rows) {
    double hi = 1e-9;
    for (const auto& [stem, v] : frames)
      if (std::isfinite(v)) hi = std::max(hi, v);
    const int base = (row + 1) * row_h - 20;
    int x = 100;
    int out = 0;
    for (const auto& [stem, v] : frames) {
      const bool gone = !std::isfinite(v);
      out += gone;
      const int h = gone ? row_h - 50 : static_cast<int>((row_h - 50) * v / hi);
      cv::rectangle(img, cv::Point(x, base - h), cv::Point(x + bar_w, base), gone ? cv::Scalar(40, 40, 220) : cv::Scalar(180, 120, 40), -1);
      x += bar_w + 2;
    }
    cv::line(img, cv::Point(95, base), cv::Point(x, base), cv::Scalar(0, 0, 0));
    std::string title = kind + " RMS per frame (max " + Fmt(hi) + (kind.find("depth") != std::string::npos ? " mm)" : " px)");
    if (out) title += "; red: " + std::to_string(out) + " left out";
    cv::putText(img, title, cv::Point(10, row * row_h + 22), cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    ++row;
  }
  WriteImageAtomically(path, img);
}

}  // namespace rigcal
