// CALIB.report.html: the joint's report as one self-contained page (issue 32). A verdict at the top
// (model check, guard, frames left out, what is held, what --strict would do), then the plots, drawn
// by gnuplot as SVG and inlined (no file beside it, no network), then the Markdown report's tables.
#pragma once

#include <string>

#include "io/calibration_input.h"
#include "solver/calibrate.h"
#include "solver/evaluate/check.h"

namespace rigcal {

// The staged procedure's calibration and the joint's judged by one judge (rigcal check's) on the same
// frames, the calibration's own: what the report draws side by side with --compare_staged. A
// calibration the judge refuses (e.g. a staged result without a depth part) has its reason instead.
struct StagedAgainstJoint {
  CheckResult staged, joint;
  std::string staged_problem, joint_problem;
};
StagedAgainstJoint JudgeStagedAndJoint(const CalibrationInput& in, const RigCalibration& staged, const RigCalibration& joint, int threads);

// The page, built from the same result as JointReport's Markdown (`markdown`). Plots are drawn in a
// scratch folder `scratch_dir` (removed by the caller). `problems` gets what could not be drawn.
// `versus` (optional) adds the section "Staged against joint".
std::string JointHtmlReport(const JointResult& joint, const std::string& markdown, const std::string& scratch_dir, std::string* problems,
                            const StagedAgainstJoint* versus = nullptr);

// Writes the page to `path` whole or not at all; returns what could not be drawn (empty when all was).
std::string WriteJointHtmlReport(const std::string& path, const JointResult& joint, const std::string& markdown,
                                 const StagedAgainstJoint* versus = nullptr);

}  // namespace rigcal
