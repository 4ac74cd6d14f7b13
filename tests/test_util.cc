#include "tests/test_util.h"

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <gtest/gtest.h>
#include <sys/wait.h>

#include "io/error.h"
#include "solver/joint/depth_samples.h"

namespace rigcal::test {

TempDir::TempDir() {
  std::string tmpl = (std::filesystem::temp_directory_path() / "rigcal_test_XXXXXX").string();
  if (!mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
  path_ = tmpl;
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

void WriteText(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream f(path);
  f << text;
}

std::string ReadText(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

CommandResult Run(const std::string& command_line) {
  CommandResult r;
  FILE* p = popen((command_line + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string RigcalBinary() { return RIGCAL_BINARY; }

std::string ScenarioPath(const std::string& name) {
  return std::string(RIGCAL_SOURCE_DIR) + "/datasets/scenarios/" + name + ".yaml";
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::string SharedDataPath(const std::string& name) {
  const std::string path = std::string(RIGCAL_SOURCE_DIR) + "/../shared/data/" + name;
  std::error_code ec;
  if (!std::filesystem::is_directory(path, ec)) ADD_FAILURE() << "the real capture " << path << " is missing (tests read it from ../shared/data)";
  return path;
}

StagedResult TruthAsStart(const SimulatedDataset& sim) {
  StagedResult s;
  s.calib = sim.truth;
  for (size_t i = 0; i < sim.board_stems.size(); ++i) s.T_left_board[sim.board_stems[i]] = sim.board_poses[i];
  StagedDepth d;
  d.board_margin_mm = sim.scenario.board.margin_mm;
  s.depth = d;
  return s;
}

ProblemAtTruth::ProblemAtTruth(SimulatedDataset simulated, int depth_step_px)
    : sim(std::move(simulated)), in(InputFromSimulation(sim)), start(TruthAsStart(sim)) {
  o.depth_step_px = depth_step_px;
  std::vector<std::string> log;
  b = BlocksFromStart(in, start, o, &log);
  p = std::make_unique<JointProblem>(in, o, &b, ChooseDepthSamples(in, start, o, &b, &log));
  p->BuildProblem();
  p->SetHolds({});
}

}  // namespace rigcal::test
