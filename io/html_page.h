// Self-contained HTML pages (the calibration report, a study's summary): one file with its plots
// inlined as SVG, its style in the head, no script and nothing fetched, so it opens from the file.
#pragma once

#include <string>
#include <vector>

namespace rigcal {

struct HtmlFigure {
  std::string id, caption, svg_file;  // svg_file: drawn by gnuplot (io/plot.h)
};

// The page around `body` (the title escaped).
std::string HtmlDocument(const std::string& title, const std::string& body);

// A <figure class="plot"> per figure whose SVG exists, the SVG inlined: its XML prolog dropped and
// gnuplot's ids made unique per figure (every plot defines the same point symbols). Figures whose
// file is missing (not drawn) are left out.
std::string FiguresHtml(const std::vector<HtmlFigure>& figures);

}  // namespace rigcal
