// The file readers the fuzz harnesses drive, by name (tests/fuzz/fuzz_reader.cc), shared with the
// regression test of their findings (tests/io/fuzz_findings_test.cc). `file` is the input; the ros
// reader gets it as left.yaml beside it.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "io/calibration_file.h"
#include "io/corners_file.h"
#include "io/dataset.h"
#include "io/import_format.h"
#include "io/scenario.h"
#include "io/spheres_file.h"
#include "io/study_spec.h"

namespace rigcal::fuzz {

inline const std::vector<std::string>& Readers() {
  static const std::vector<std::string> r = {"dataset", "corners", "calibration", "scenario", "study", "kalibr", "ros", "spheres"};
  return r;
}

inline void Read(const std::string& reader, const std::string& file) {
  if (reader == "dataset") {
    ReadDatasetSpec(file);
  } else if (reader == "corners") {
    std::vector<std::string> problems;
    BoardSpec board;
    board.cols = 9, board.rows = 6, board.square_mm = 30;
    ReadCorners(file, board, {"left", "right", "ir"}, &problems);
  } else if (reader == "spheres") {
    std::vector<std::string> problems;
    ReadSpheres(file, {"left", "right", "ir"}, &problems);
  } else if (reader == "calibration") {
    ReadCalibration(file);
  } else if (reader == "scenario") {
    ReadScenario(file);
  } else if (reader == "study") {
    ReadStudySpec(file);
  } else if (reader == "kalibr") {
    std::vector<std::string> notes;
    ImportCalibration(*FindImportFormat("kalibr"), file, {}, &notes);
  } else if (reader == "ros") {
    const std::string left = (std::filesystem::path(file).parent_path() / "left.yaml").string();
    // Copied through streams, not std::filesystem::copy_file: its copy was interrupted by libFuzzer's
    // timer signal once ("cannot copy file: Interrupted system call", 2026-12-24) and it throws on EINTR.
    if (left != file) {
      std::ifstream in(file, std::ios::binary);
      std::ofstream out(left, std::ios::binary | std::ios::trunc);
      out << in.rdbuf();
    }
    std::vector<std::string> notes;
    ImportCalibration(*FindImportFormat("ros"), left, {}, &notes);
  }
}

}  // namespace rigcal::fuzz
