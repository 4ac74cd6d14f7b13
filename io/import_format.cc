#include "io/import_format.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <Eigen/Dense>

#include "io/error.h"
#include "io/yaml_util.h"

namespace rigcal {
namespace {

// The registration: one line per format.
const std::vector<std::unique_ptr<ImportFormat>>& Formats() {
  static const std::vector<std::unique_ptr<ImportFormat>> formats = [] {
    std::vector<std::unique_ptr<ImportFormat>> f;
    f.push_back(MakeOpenCvImport());
    f.push_back(MakeRosImport());
    f.push_back(MakeKalibrImport());
    f.push_back(MakeHerreraImport());
    f.push_back(MakeIaiKinect2Import());
    return f;
  }();
  return formats;
}

}  // namespace

const ImportFormat* FindImportFormat(const std::string& name) {
  for (const auto& f : Formats())
    if (f->Name() == name) return f.get();
  return nullptr;
}

std::vector<std::string> ImportFormatNames() {
  std::vector<std::string> names;
  for (const auto& f : Formats()) names.push_back(f->Name());
  return names;
}

RigCalibration ImportCalibration(const ImportFormat& format, const std::string& path, const ImportOptions& options,
                                 std::vector<std::string>* notes) {
  try {
    return format.Read(path, options, notes);
  } catch (const YAML::Exception& e) {
    throw Error(path, format.Name() + " files: a key holds the wrong kind of value (" + e.msg + ", line " +
                          std::to_string(e.mark.line + 1) + ")");
  }
}

std::string FileBeside(const std::string& path, const std::string& name) {
  std::error_code ec;
  const std::filesystem::path p(path);
  if (std::filesystem::is_directory(p, ec)) return (p / name).string();
  return (p.parent_path().empty() ? std::filesystem::path(name) : p.parent_path() / name).string();
}

YAML::Node LoadYamlFile(const std::string& path, const std::string& what) {
  CheckReadableFile(path, what, 64ull << 20);
  std::ifstream f(path);
  std::stringstream text;
  text << f.rdbuf();
  if (!f && !f.eof()) throw Error(path, "cannot be read (" + what + ")");
  const std::string s = text.str();
  if (const std::string dup = FindDuplicateKey(s); !dup.empty())
    throw Error(path, "the key '" + dup + "' is given twice (" + what + ")");
  YAML::Node root = ParseYamlText(s, path, what);
  if (!root.IsMap()) throw Error(path, "is not a YAML mapping (" + what + ")");
  return root;
}

std::vector<double> YamlNumbers(const YAML::Node& node, const std::string& key, int count, const std::string& file) {
  const YAML::Node v = node[key];
  if (!v) throw Error(file, "missing key '" + key + "'");
  if (!v.IsSequence()) throw Error(file, "'" + key + "' is not a list of numbers");
  std::vector<double> out;
  for (const auto& x : v) {
    double d = NAN;
    if (!x.IsScalar() || !YAML::convert<double>::decode(x, d) || !std::isfinite(d))
      throw Error(file, "'" + key + "' has an entry that is not a finite number");
    out.push_back(d);
  }
  if (count >= 0 && static_cast<int>(out.size()) != count)
    throw Error(file, "'" + key + "' needs " + std::to_string(count) + " numbers, has " + std::to_string(out.size()));
  return out;
}

void CheckRotation(const Eigen::Matrix3d& R, const std::string& file, const std::string& key) {
  const double off = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(off < 1e-6) || !(R.determinant() > 0)) {
    std::ostringstream s;
    s << "'" << key << "' is not a rotation (|R^T R - I| = " << off << ", det " << R.determinant() << ")";
    throw Error(file, s.str());
  }
}

RigCalibration Validated(RigCalibration calib, const std::string& file) {
  if (const std::string p = calib.Validate(); !p.empty()) throw Error(file, p);
  return calib;
}

}  // namespace rigcal
