// libFuzzer harness for one file reader (docs/robustness.md, "Fuzzing"): each input is written to a
// file and read by the reader RIGCAL_FUZZ_TARGET names. rigcal::Error is the answer to bad input;
// anything else (another exception, a crash, a sanitizer report, a timeout, memory beyond the limit)
// is a finding, and libFuzzer writes the input that caused it. Built by scripts/sanitize.sh.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <glog/logging.h>

#include "io/calibration_file.h"
#include "io/corners_file.h"
#include "io/dataset.h"
#include "io/error.h"
#include "io/import_format.h"
#include "io/scenario.h"
#include "io/study_spec.h"

namespace {

const std::string& Folder() {
  static const std::string dir = [] {
    const std::string d = "/tmp/rigcal-fuzz-" + std::to_string(::getpid());
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

void Read(const std::string& target, const std::string& dir) {
  using namespace rigcal;
  if (target == "dataset") {
    ReadDatasetSpec(dir + "/input.yaml");
  } else if (target == "corners") {
    std::vector<std::string> problems;
    BoardSpec board;
    board.cols = 9, board.rows = 6, board.square_mm = 30;
    ReadCorners(dir + "/input.yaml", board, {"left", "right", "ir"}, &problems);
  } else if (target == "calibration") {
    ReadCalibration(dir + "/input.yaml");
  } else if (target == "scenario") {
    ReadScenario(dir + "/input.yaml");
  } else if (target == "study") {
    ReadStudySpec(dir + "/input.yaml");
  } else if (target == "kalibr") {
    std::vector<std::string> notes;
    ImportCalibration(*FindImportFormat("kalibr"), dir + "/input.yaml", {}, &notes);
  } else if (target == "ros") {
    std::filesystem::copy_file(dir + "/input.yaml", dir + "/left.yaml", std::filesystem::copy_options::overwrite_existing);
    std::vector<std::string> notes;
    ImportCalibration(*FindImportFormat("ros"), dir + "/left.yaml", {}, &notes);
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  FLAGS_minloglevel = 3;  // readers log skipped entries; the fuzzer's output is for findings
  google::InitGoogleLogging("fuzz");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  {
    std::ofstream f(Folder() + "/input.yaml", std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    Read(RIGCAL_FUZZ_TARGET, Folder());
  } catch (const rigcal::Error&) {
    // the expected answer to bad input
  }
  return 0;
}
