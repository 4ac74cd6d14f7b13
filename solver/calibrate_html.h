// CALIB.report.html: the joint's report as one self-contained page (issue 32). A verdict at the top
// (model check, guard, frames left out, what is held, what --strict would do), then the plots, drawn
// by gnuplot as SVG and inlined (no file beside it, no network), then the Markdown report's tables.
#pragma once

#include <string>

#include "solver/calibrate.h"

namespace rigcal {

// The page, built from the same result as JointReport's Markdown (`markdown`). Plots are drawn in a
// scratch folder `scratch_dir` (removed by the caller). `problems` gets what could not be drawn.
std::string JointHtmlReport(const JointResult& joint, const std::string& markdown, const std::string& scratch_dir, std::string* problems);

// Writes the page to `path` whole or not at all; returns what could not be drawn (empty when all was).
std::string WriteJointHtmlReport(const std::string& path, const JointResult& joint, const std::string& markdown);

}  // namespace rigcal
