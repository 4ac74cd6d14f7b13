// rigcal compare CALIB REFERENCE: the errors of a calibration against another (e.g. ground truth).
#include <iostream>

#include "io/calibration_file.h"
#include "solver/evaluate/compare.h"
#include "tools/command.h"

namespace rigcal {
namespace {

int RunCompare(const std::vector<std::string>& args) {
  if (args.size() != 2) return UsageError("compare", "expects CALIB and REFERENCE");
  std::cout << DescribeErrors(ReadCalibration(args[1]), ReadCalibration(args[0]));
  return 0;
}

const CommandRegistrar kRegister({"compare", "errors of a calibration against a reference (e.g. ground_truth.yaml)",
                                  "usage: rigcal compare CALIB REFERENCE\n\n"
                                  "Per camera: focal length and principal point differences and the projection\n"
                                  "difference over the reference camera's image (rays of a 16 px grid); per transform:\n"
                                  "rotation (deg) and translation (mm); depth: shift and the f(Z) D product at 1, 2, 3 m.",
                                  {}, RunCompare});

}  // namespace
}  // namespace rigcal
