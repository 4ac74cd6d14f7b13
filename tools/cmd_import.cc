// rigcal import PATH --format FORMAT --out CALIB: another program's calibration as a rigcal
// calibration file (io/import_format.h; formats and their conventions in docs/export.md), for
// `rigcal compare`, `rigcal check` or `rigcal calibrate --initial`.
#include <iostream>
#include <sstream>

#include <gflags/gflags.h>
#include <glog/logging.h>

#include "io/calibration_file.h"
#include "io/error.h"
#include "io/import_format.h"
#include "tools/command.h"

DEFINE_string(cameras, "", "import: rig names of the format's cameras in its order, e.g. left,ir (kalibr; default: the rostopic, else left,right,ir)");
DEFINE_int32(width, 0, "import opencv: image width of both cameras, px (stereo_calib.cpp's files have none)");
DEFINE_int32(height, 0, "import opencv: image height of both cameras, px");
DEFINE_double(t_unit_mm, 1.0, "import opencv: the unit of T in mm (stereo_calib.cpp: the square size it was given, 1 by default)");
DECLARE_string(format);
DECLARE_string(out);

namespace rigcal {
namespace {

int RunImport(const std::vector<std::string>& args) {
  if (args.size() != 1) return UsageError("import", "expects exactly one PATH (the format's file or its folder)");
  const ImportFormat* format = FindImportFormat(FLAGS_format);
  if (!format) {
    std::string names;
    for (const auto& n : ImportFormatNames()) names += (names.empty() ? "" : ", ") + n;
    return UsageError("import", "--format must be one of " + names);
  }
  if (FLAGS_out.empty()) return UsageError("import", "--out CALIB is required");
  CheckOutputFile(FLAGS_out);
  ImportOptions o;
  for (std::stringstream s(FLAGS_cameras); s.good();) {
    std::string name;
    std::getline(s, name, ',');
    if (!name.empty()) o.camera_names.push_back(name);
  }
  o.width = FLAGS_width;
  o.height = FLAGS_height;
  o.t_unit_mm = FLAGS_t_unit_mm;
  std::vector<std::string> notes;
  const RigCalibration calib = ImportCalibration(*format, args[0], o, &notes);
  RefuseToOverwrite(FLAGS_out, {args[0], calib.provenance.count("source") ? calib.provenance.at("source") : args[0]});
  for (const auto& n : notes) LOG(WARNING) << "import " << format->Name() << ": " << n;
  WriteCalibration(FLAGS_out, calib);
  std::cout << DescribeCalibration(calib) << "wrote " << FLAGS_out << "\n";
  return 0;
}

std::string Help() {
  std::string s =
      "usage: rigcal import PATH --format FORMAT --out CALIB\n\n"
      "Reads another program's calibration (PATH: its file, or the folder of its files) and writes it as\n"
      "a rigcal calibration, for rigcal compare, rigcal check or rigcal calibrate --initial. Formats:\n";
  for (const auto& n : ImportFormatNames()) s += "  " + n + ": " + FindImportFormat(n)->Description() + "\n";
  return s + "Conventions (directions, units) per format: docs/export.md.";
}

const CommandRegistrar kRegister({"import", "read a calibration of Kalibr, ROS, an OpenCV program, Herrera's toolbox or iai_kinect2", Help(),
                                  {"format", "out", "cameras", "width", "height", "t_unit_mm"}, RunImport});

}  // namespace
}  // namespace rigcal
