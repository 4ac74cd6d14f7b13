// Export formats: a calibration turned into the files another program reads (docs/export.md). One
// interface; a format is a new file (io/export_<name>.cc) plus one line in the list in
// io/export_format.cc. Units and directions are each format's own and are stated in its file.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "io/calibration.h"

namespace rigcal {

class ExportFormat {
 public:
  virtual ~ExportFormat() = default;
  virtual std::string Name() const = 0;
  virtual std::string Description() const = 0;  // one line for `rigcal export --help`
  // File name -> contents. Throws rigcal::Error when the calibration lacks what the format needs;
  // `notes` gets what the format cannot carry (e.g. a coefficient it has no place for).
  virtual std::map<std::string, std::string> Files(const RigCalibration& calib, std::vector<std::string>* notes) const = 0;
};

std::unique_ptr<ExportFormat> MakeOpenCvExport();
std::unique_ptr<ExportFormat> MakeRosExport();
std::unique_ptr<ExportFormat> MakeKalibrExport();
std::unique_ptr<ExportFormat> MakeJsonExport();
std::unique_ptr<ExportFormat> MakeOrbSlam3Export();

// Every registered format, by name; nullptr for an unknown name.
const ExportFormat* FindExportFormat(const std::string& name);
std::vector<std::string> ExportFormatNames();

// Shared by the formats: numbers as text with 17 significant digits (exact round trips).
std::string Num(double v);
std::string NumList(const std::vector<double>& v);  // "a, b, c"

}  // namespace rigcal
