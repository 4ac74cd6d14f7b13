// Capture formats: the folders other tools record into, turned into a rigcal dataset folder
// (docs/conventions.md) by `rigcal convert`. One interface; a format is a new file
// (io/capture_<name>.cc) plus one line in io/capture_format.cc.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "residuals/board.h"

namespace rigcal {

struct CaptureOptions {
  BoardSpec board;                 // the recordings carry no board description: given by flags
  std::vector<std::string> stems;  // board frames to take (the capture's frame numbers); empty: all
  bool walls = true;               // take the frames that are walls (depth without colour)
};

class CaptureFormat {
 public:
  virtual ~CaptureFormat() = default;
  virtual std::string Name() const = 0;
  virtual std::string Description() const = 0;  // one line for `rigcal convert --help`
  // Writes the dataset folder `out` (which must not exist) whole or not at all: into a temporary
  // folder beside it, renamed at the end. Throws rigcal::Error naming the file and the problem;
  // `notes` gets what was skipped or changed, one line each.
  virtual void Convert(const std::string& capture, const std::string& out, const CaptureOptions& options,
                       std::vector<std::string>* notes) const = 0;
};

std::unique_ptr<CaptureFormat> MakeHerreraCapture();
std::unique_ptr<CaptureFormat> MakeIaiKinect2Capture();

const CaptureFormat* FindCaptureFormat(const std::string& name);
std::vector<std::string> CaptureFormatNames();

// Shared by the formats.
// The temporary folder beside `out` that Convert fills (refuses when `out` exists), and its final
// rename; a failed conversion removes the temporary folder (ConversionFolder's destructor).
class ConversionFolder {
 public:
  explicit ConversionFolder(const std::string& out);
  ~ConversionFolder();
  ConversionFolder(const ConversionFolder&) = delete;
  ConversionFolder& operator=(const ConversionFolder&) = delete;
  std::string operator/(const std::string& relative) const;  // a path inside the temporary folder
  void Commit();                                            // renames it to `out`

 private:
  std::string out_, tmp_;
  bool committed_ = false;
};
// dataset.yaml text for a board and cameras ("left: { model: pinhole }" lines, already formatted).
std::string DatasetYaml(const BoardSpec& board, const std::vector<std::string>& camera_lines, const std::string& depth_line);
// Whether stem is wanted by options.stems (empty: every stem).
bool Wanted(const CaptureOptions& options, const std::string& stem);

}  // namespace rigcal
