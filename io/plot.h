// Line plots with error bars, or scatter plots, as PNG or SVG, drawn by gnuplot (Debian's
// gnuplot-nox), not by hand. SVG is what an HTML report inlines.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace rigcal {

struct Plot {
  std::string file_stem;  // DIR/<file_stem>.png
  std::string title, xlabel, ylabel;
  struct Series {
    std::string label;
    std::vector<double> x, mean, three_sigma;  // points with bars mean +- three_sigma
  };
  std::vector<Series> series;
  // Non-empty: the x values are 1..n, one per category (a sweep that is not numeric, e.g. methods),
  // labelled with these; drawn as points with bars side by side instead of lines.
  std::vector<std::string> xticks;
  bool points = false;  // each series as points without bars or lines (three_sigma unused)
  bool lines = false;   // each series as a line through its points, no bars (three_sigma unused)
  bool svg = false;     // DIR/<file_stem>.svg instead of .png

  // An SVG of points (the reports' per-frame and per-distance plots), series to be added.
  static Plot SvgPoints(const std::string& file_stem, const std::string& title, const std::string& xlabel, const std::string& ylabel) {
    Plot p;
    p.file_stem = file_stem, p.title = title, p.xlabel = xlabel, p.ylabel = ylabel;
    p.points = p.svg = true;
    return p;
  }
};

// Writes DIR/<stem>.png or .svg (and DIR/<stem>.dat, .gp beside it) for every plot. Each PNG is drawn into a
// temporary file and renamed. Returns an empty string, or what went wrong (e.g. gnuplot missing):
// plots are a by-product, so the caller reports it and goes on.
std::string WritePlots(const std::string& dir, const std::vector<Plot>& plots);

// A map over an image as a heat map with a colour bar (SVG), pixel axes with v growing downwards,
// optionally with contour lines: D in mm, projection uncertainty in px.
struct HeatMap {
  std::string file_stem, title, cbar_label;
  cv::Mat1f values;       // NaN: no value (drawn empty)
  double step_px = 1;     // values(j, i) is at pixel (i, j) * step_px
  int width = 0, height = 0;  // the image, for the axes
  bool contours = false;
};
// Corner residual vectors over an image (SVG): each arrow at the observed pixel, `scale` times longer
// than the residual (the title says how much), pixel axes with v downwards.
struct VectorPlot {
  std::string file_stem, title;
  int width = 0, height = 0;
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> arrows;  // (pixel, residual px)
  double scale = 1;
};
// Same contract as WritePlots: DIR/<stem>.svg each, an empty string or what went wrong.
std::string WriteHeatMaps(const std::string& dir, const std::vector<HeatMap>& maps);
std::string WriteVectorPlots(const std::string& dir, const std::vector<VectorPlot>& plots);

}  // namespace rigcal
