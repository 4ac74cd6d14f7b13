// Line plots with error bars, or scatter plots, as PNG or SVG, drawn by gnuplot (Debian's
// gnuplot-nox), not by hand. SVG is what an HTML report inlines.
#pragma once

#include <string>
#include <vector>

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
  bool svg = false;     // DIR/<file_stem>.svg instead of .png
};

// Writes DIR/<stem>.png or .svg (and DIR/<stem>.dat, .gp beside it) for every plot. Each PNG is drawn into a
// temporary file and renamed. Returns an empty string, or what went wrong (e.g. gnuplot missing):
// plots are a by-product, so the caller reports it and goes on.
std::string WritePlots(const std::string& dir, const std::vector<Plot>& plots);

}  // namespace rigcal
