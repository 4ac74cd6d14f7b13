// rigcal export CALIB --format FORMAT --out DIR: the calibration in another program's files
// (io/export_format.h; formats and their conventions in docs/export.md).
#include <filesystem>
#include <iostream>

#include <gflags/gflags.h>
#include <glog/logging.h>

#include "io/atomic_file.h"
#include "io/calibration_file.h"
#include "io/error.h"
#include "io/export_format.h"
#include "tools/command.h"

DEFINE_string(format, "", "file format: export opencv, ros, kalibr, orbslam3 or json; import opencv, ros, kalibr, herrera or iai_kinect2; convert herrera or iai_kinect2");
DECLARE_string(out);

namespace rigcal {
namespace {

int RunExport(const std::vector<std::string>& args) {
  if (args.size() != 1) return UsageError("export", "expects exactly one CALIBRATION file");
  const ExportFormat* format = FindExportFormat(FLAGS_format);
  if (!format) {
    std::string names;
    for (const auto& n : ExportFormatNames()) names += (names.empty() ? "" : ", ") + n;
    return UsageError("export", "--format must be one of " + names);
  }
  if (FLAGS_out.empty()) return UsageError("export", "--out DIR is required");
  const RigCalibration calib = ReadCalibration(args[0]);
  std::vector<std::string> notes;
  // Every file is made before any is written: a format that fails writes nothing.
  const std::map<std::string, std::string> files = format->Files(calib, &notes);
  std::error_code ec;
  std::filesystem::create_directories(FLAGS_out, ec);
  if (!std::filesystem::is_directory(FLAGS_out)) throw Error(FLAGS_out, "cannot create the output folder");
  for (const auto& [name, text] : files) {
    const std::string path = (std::filesystem::path(FLAGS_out) / name).string();
    if (std::filesystem::equivalent(path, args[0], ec)) throw Error(path, "would overwrite the calibration being exported");
  }
  for (const auto& n : notes) LOG(WARNING) << "export " << format->Name() << ": " << n;
  for (const auto& [name, text] : files) {
    const std::string path = (std::filesystem::path(FLAGS_out) / name).string();
    WriteFileAtomically(path, text);
    std::cout << "wrote " << path << "\n";
  }
  return 0;
}

std::string Help() {
  std::string s =
      "usage: rigcal export CALIBRATION --format FORMAT --out DIR\n\n"
      "Writes the calibration as another program reads it. Formats:\n";
  for (const auto& n : ExportFormatNames()) s += "  " + n + ": " + FindExportFormat(n)->Description() + "\n";
  return s + "Conventions (directions, units) per format: docs/export.md.";
}

const CommandRegistrar kRegister({"export", "write a calibration for ROS, Kalibr, OpenCV programs or scripts", Help(),
                                  {"format", "out"}, RunExport});

}  // namespace
}  // namespace rigcal
