// Parameter studies: each combination of swept settings, each Monte-Carlo realization: simulate in
// memory (observation level unless the spec says otherwise), calibrate (staged, or staged then
// joint), compare with the truth. The runner (tools/cmd_study.cc) runs realizations in parallel and
// keeps results in a CSV; this file has the settings, one realization, the summary and the plots.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "io/plot.h"
#include "io/study_spec.h"
#include "solver/calibrate.h"
#include "solver/staged/staged.h"

namespace rigcal {

constexpr int kMaxStudyRuns = 10000000;  // combinations x realizations of one study

struct StudyRunConfig {
  Scenario scenario;
  std::string method = "joint";  // "staged" or "joint" (joint starts from staged)
  StagedOptions staged;
  JointOptions joint;
};

// The setting names a spec may use, with what they change (for --help and docs).
std::vector<std::pair<std::string, std::string>> StudySettingHelp();
// Applies one named setting; throws rigcal::Error("<name>: <problem>") for unknown names or bad values.
void ApplyStudySetting(const std::string& name, const std::string& value, StudyRunConfig* config);
// The run configuration of one combination: the base scenario at observation level, the spec's
// fixed settings, then the combination's. Runs are single-threaded (the study runs them in parallel).
StudyRunConfig MakeStudyRunConfig(const StudySpec& spec, const Settings& combination);

// Every combination of the swept values (the product, first sweep key slowest); one empty
// combination when nothing is swept. Throws rigcal::Error naming the spec for a bad setting.
std::vector<Settings> StudyCombinations(const StudySpec& spec);

// Realization r's seed: the same for every combination (common random numbers make differences
// between settings less noisy than the settings' own spread).
uint64_t RealizationSeed(const StudySpec& spec, int realization);

// The value columns of a study's rig: signed and absolute errors, then sigma_<column> predicted by
// the joint solver's covariance for the signed ones (NaN for staged runs).
std::vector<std::string> StudyValueColumns(const RigCalibration& rig);

struct StudyOutcome {
  bool ok = false;
  std::string reason;  // when !ok
  double seconds = 0;
  int iterations = 0;  // Ceres iterations (joint), 0 for staged
  std::map<std::string, double> values;
};
// Never throws for a failing realization: the reason is in the outcome.
StudyOutcome RunStudyRealization(const StudySpec& spec, const Settings& combination, int realization);

// One stored row: a realization's outcome with its combination's index.
struct StudyRecord {
  int combination = 0;
  int realization = 0;
  bool ok = false;
  std::string reason;
  double seconds = 0;
  int iterations = 0;
  std::map<std::string, double> values;
};

// The efficiency check of one combination: for every parameter with a predicted sigma in at least
// 3 successful runs (those that have one), the spread of its signed error against the RMS of the
// predicted sigma.
struct EfficiencyRow {
  std::string parameter;
  int n = 0;
  double mean_error = NAN, sd_error = NAN, rms_sigma = NAN, ratio = NAN;
};
std::vector<EfficiencyRow> StudyEfficiency(const std::vector<StudyRecord>& records, int combination,
                                           const std::vector<std::string>& columns);

// The Markdown summary: per combination, mean and 3 sigma of the absolute errors in the form of the
// second paper's Table 1 (T_left_ir translation, roll, pitch, yaw; ir fu, fv, u0, v0), the other
// groups, run times, failures, and the efficiency check (spread of the signed errors over the
// realizations against the joint covariance's sigma).
std::string StudySummary(const StudySpec& spec, const std::vector<Settings>& combinations,
                         const std::vector<StudyRecord>& records, const std::vector<std::string>& columns);

// A plot of each key error against each numeric swept setting, one series per combination of the
// other swept settings.
std::vector<Plot> StudyPlots(const StudySpec& spec, const std::vector<Settings>& combinations,
                                  const std::vector<StudyRecord>& records, const std::vector<std::string>& columns);

}  // namespace rigcal
