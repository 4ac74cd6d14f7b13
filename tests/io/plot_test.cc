// gnuplot's plots: what the SVG that a report inlines must hold.
#include "io/plot.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "tests/test_util.h"

namespace rigcal {
namespace {

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

// A scatter plot as SVG: the file is an SVG document with the axis labels and the title, one marker
// per point (gnuplot draws a point as a translated <use> of point symbol 7, defined as gpPt6) plus one
// in the key per series,
// and no PNG beside it.
TEST(Plot, ScatterAsSvgHasEveryPointAndItsLabels) {
  test::TempDir dir;
  Plot p;
  p.file_stem = "scatter";
  p.title = "depth against distance";
  p.xlabel = "mean depth [mm]";
  p.ylabel = "RMS [mm]";
  p.points = p.svg = true;
  p.series.push_back({"raw", {800, 1200, 2000}, {3.1, 7.5, 16.2}, {}});
  p.series.push_back({"corrected", {800, 1200}, {1.9, 2.7}, {}});
  ASSERT_EQ(WritePlots(dir.path(), {p}), "");
  const std::string svg = test::ReadText(dir / "scatter.svg");
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  for (const char* s : {"depth against distance", "mean depth [mm]", "RMS [mm]", "raw", "corrected"})
    EXPECT_NE(svg.find(s), std::string::npos) << s;
  EXPECT_EQ(Count(svg, "<use xlink:href='#gpPt6' transform='translate("), 5 + 2) << "5 points and 2 key samples";
  EXPECT_FALSE(std::filesystem::exists(dir / "scatter.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "scatter.tmp.svg"));
}

}  // namespace
}  // namespace rigcal
