#include "io/export_format.h"

#include <cstdio>

namespace rigcal {
namespace {

// The registration: one line per format.
const std::vector<std::unique_ptr<ExportFormat>>& Formats() {
  static const std::vector<std::unique_ptr<ExportFormat>> formats = [] {
    std::vector<std::unique_ptr<ExportFormat>> f;
    f.push_back(MakeOpenCvExport());
    f.push_back(MakeRosExport());
    f.push_back(MakeKalibrExport());
    f.push_back(MakeOrbSlam3Export());
    f.push_back(MakeJsonExport());
    return f;
  }();
  return formats;
}

}  // namespace

const ExportFormat* FindExportFormat(const std::string& name) {
  for (const auto& f : Formats())
    if (f->Name() == name) return f.get();
  return nullptr;
}

std::vector<std::string> ExportFormatNames() {
  std::vector<std::string> names;
  for (const auto& f : Formats()) names.push_back(f->Name());
  return names;
}

std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string NumList(const std::vector<double>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + Num(v[i]);
  return s;
}

}  // namespace rigcal
