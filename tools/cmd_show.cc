// rigcal show CALIBRATION: a calibration file in human units.
#include <iostream>

#include "io/calibration_file.h"
#include "tools/command.h"

namespace rigcal {
namespace {

int RunShow(const std::vector<std::string>& args) {
  if (args.size() != 1) return UsageError("show", "expects exactly one CALIBRATION file");
  std::cout << DescribeCalibration(ReadCalibration(args[0]));
  return 0;
}

const CommandRegistrar kRegister({"show", "print a calibration file in human units",
                                  "usage: rigcal show CALIBRATION\n\n"
                                  "Prints focal lengths and principal points in px, translations in mm,\n"
                                  "rotations in degrees, the depth model, and uncertainties when the file has them.",
                                  {}, RunShow});

}  // namespace
}  // namespace rigcal
