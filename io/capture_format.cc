#include "io/capture_format.h"

#include <algorithm>
#include <filesystem>
#include <sstream>
#include <system_error>

#include "io/error.h"

namespace fs = std::filesystem;

namespace rigcal {
namespace {

// The registration: one line per format.
const std::vector<std::unique_ptr<CaptureFormat>>& Formats() {
  static const std::vector<std::unique_ptr<CaptureFormat>> formats = [] {
    std::vector<std::unique_ptr<CaptureFormat>> f;
    f.push_back(MakeHerreraCapture());
    f.push_back(MakeIaiKinect2Capture());
    return f;
  }();
  return formats;
}

}  // namespace

const CaptureFormat* FindCaptureFormat(const std::string& name) {
  for (const auto& f : Formats())
    if (f->Name() == name) return f.get();
  return nullptr;
}

std::vector<std::string> CaptureFormatNames() {
  std::vector<std::string> names;
  for (const auto& f : Formats()) names.push_back(f->Name());
  return names;
}

ConversionFolder::ConversionFolder(const std::string& out) : out_(out) {
  std::error_code ec;
  if (fs::exists(out, ec)) throw Error(out, "exists already: rigcal convert writes a new dataset folder and never into an old one");
  const fs::path parent = fs::path(out).parent_path().empty() ? fs::path(".") : fs::path(out).parent_path();
  if (!fs::is_directory(parent, ec)) throw Error(out, "its parent folder does not exist");
  tmp_ = (parent / ("." + fs::path(out).filename().string() + ".converting")).string();
  fs::remove_all(tmp_, ec);
  if (!fs::create_directory(tmp_, ec)) throw Error(tmp_, "cannot create the conversion's temporary folder (" + ec.message() + ")");
}

ConversionFolder::~ConversionFolder() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(tmp_, ec);
}

std::string ConversionFolder::operator/(const std::string& relative) const { return (fs::path(tmp_) / relative).string(); }

void ConversionFolder::Commit() {
  std::error_code ec;
  fs::rename(tmp_, out_, ec);
  if (ec) throw Error(out_, "cannot move the converted dataset into place (" + ec.message() + ")");
  committed_ = true;
}

std::string DatasetYaml(const BoardSpec& board, const std::vector<std::string>& camera_lines, const std::string& depth_line) {
  std::ostringstream s;
  s << "%YAML:1.0\n---\n# written by rigcal convert\nboard: { type: chessboard, cols: " << board.cols << ", rows: " << board.rows
    << ", square_mm: " << board.square_mm << " }\ncameras:\n";
  for (const auto& c : camera_lines) s << "   " << c << "\n";
  if (!depth_line.empty()) s << depth_line << "\n";
  return s.str();
}

bool Wanted(const CaptureOptions& o, const std::string& stem) {
  return o.stems.empty() || std::find(o.stems.begin(), o.stems.end(), stem) != o.stems.end();
}

}  // namespace rigcal
