// Import formats: another program's calibration read into a RigCalibration, so that it can be
// compared (`rigcal compare`), checked (`rigcal check`) or refined (`rigcal calibrate --initial`).
// The reverse of io/export_format.h, with the same conventions per format (docs/export.md, "Import").
// One interface; a format is a new file (io/import_<name>.cc) plus one line in io/import_format.cc.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

#include "io/calibration.h"

namespace rigcal {

struct ImportOptions {
  // Rig names of the format's cameras in its order (kalibr: cam0, cam1, ...); empty: each format's
  // default (docs/export.md).
  std::vector<std::string> camera_names;
  int width = 0, height = 0;   // opencv: stereo_calib.cpp's files carry no image size
  double t_unit_mm = 1.0;      // opencv: the unit of T (stereo_calib.cpp: the board's square size)
};

class ImportFormat {
 public:
  virtual ~ImportFormat() = default;
  virtual std::string Name() const = 0;
  virtual std::string Description() const = 0;  // one line for `rigcal import --help`
  // `path` is the format's file or the folder of its files. The result is valid
  // (RigCalibration::Validate); throws rigcal::Error naming the file and the problem. `notes` gets
  // what the files hold that a rigcal calibration cannot (or what they lack).
  virtual RigCalibration Read(const std::string& path, const ImportOptions& options, std::vector<std::string>* notes) const = 0;
};

std::unique_ptr<ImportFormat> MakeOpenCvImport();
std::unique_ptr<ImportFormat> MakeRosImport();
std::unique_ptr<ImportFormat> MakeKalibrImport();
std::unique_ptr<ImportFormat> MakeHerreraImport();
std::unique_ptr<ImportFormat> MakeIaiKinect2Import();

// format.Read with yaml-cpp's conversion errors (a key of the wrong kind) turned into rigcal::Error
// naming `path`.
RigCalibration ImportCalibration(const ImportFormat& format, const std::string& path, const ImportOptions& options,
                                 std::vector<std::string>* notes);

// Every registered format, by name; nullptr for an unknown name.
const ImportFormat* FindImportFormat(const std::string& name);
std::vector<std::string> ImportFormatNames();

// Shared by the formats.
// The file `name` in `path` when path is a folder, else `name` beside the file `path`.
std::string FileBeside(const std::string& path, const std::string& name);
// A YAML file through yaml-cpp (OpenCV's FileStorage refuses the block sequences Kalibr and ROS
// write); a parse error names the file, line and column.
YAML::Node LoadYamlFile(const std::string& path, const std::string& what);
// `count` numbers at node[key] (a sequence; count < 0: any length), or an error naming file and key.
std::vector<double> YamlNumbers(const YAML::Node& node, const std::string& key, int count, const std::string& file);
// A rotation whose columns are orthonormal to 1e-6 and det +1, else an error naming file and key.
void CheckRotation(const Eigen::Matrix3d& R, const std::string& file, const std::string& key);
// The calibration checked whole: an error naming `file` when RigCalibration::Validate finds a problem.
RigCalibration Validated(RigCalibration calib, const std::string& file);

}  // namespace rigcal
