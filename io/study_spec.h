// A study spec (OpenCV FileStorage YAML, documented in datasets/studies/README.md): a base scenario,
// fixed settings, swept settings (the Cartesian product of their values), a number of Monte-Carlo
// realizations and a seed. Settings are named; solver/evaluate/study.h applies them to a run.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "io/scenario.h"

namespace rigcal {

using Settings = std::vector<std::pair<std::string, std::string>>;  // name -> value, in the spec's order

struct StudySpec {
  std::string name;
  std::string path;           // the spec file
  std::string scenario_path;  // resolved against the spec's folder
  Scenario scenario;          // the base scenario, read
  int realizations = 10;
  uint64_t seed = 1;
  Settings fixed;             // `set:` applied to every run
  std::vector<std::pair<std::string, std::vector<std::string>>> sweep;  // `sweep:` name -> values
};

// Throws rigcal::Error naming the file and the key: unknown keys, an empty sweep list, a bad count.
// (Setting names and values are checked by solver/evaluate/study.h ValidateStudy.)
StudySpec ReadStudySpec(const std::string& path);

}  // namespace rigcal
