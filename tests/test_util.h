// Shared test helpers: temporary folders, small files, running the rigcal binary.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "io/calibration_input.h"
#include "io/simulate.h"
#include "solver/joint/joint_blocks.h"
#include "solver/joint/joint_problem.h"
#include "solver/staged/staged.h"

namespace rigcal::test {

// A fresh directory under /tmp, removed with its contents when the object goes.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

void WriteText(const std::string& path, const std::string& text);
std::string ReadText(const std::string& path);
// The message of the rigcal::Error that `f` throws, "" when it throws none.
std::string ErrorOf(const std::function<void()>& f);

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};
// Runs a shell command line and captures its output.
CommandResult Run(const std::string& command_line);
// Path of the rigcal binary under test.
std::string RigcalBinary();
// Path of a shipped scenario, datasets/scenarios/<name>.yaml.
std::string ScenarioPath(const std::string& name);
// Path of a real capture in ../shared/data/<name> (beside the repository; CI has it). A missing
// folder fails the calling test (ADD_FAILURE) instead of skipping it; the path is returned anyway.
std::string SharedDataPath(const std::string& name);
// A start at the truth: the simulation's calibration, board poses and board margin.
StagedResult TruthAsStart(const SimulatedDataset& sim);

// The joint problem of a simulated set built at its truth, nothing held, default options but for
// the depth step. JointProblem keeps references to its input and blocks: they live here beside it.
struct ProblemAtTruth {
  ProblemAtTruth(SimulatedDataset simulated, int depth_step_px);
  ProblemAtTruth(const ProblemAtTruth&) = delete;
  ProblemAtTruth& operator=(const ProblemAtTruth&) = delete;
  SimulatedDataset sim;
  CalibrationInput in;
  StagedResult start;
  JointOptions o;
  JointBlocks b;
  std::unique_ptr<JointProblem> p;
};

}  // namespace rigcal::test
