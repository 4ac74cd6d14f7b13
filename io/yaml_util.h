// Small checked readers for OpenCV FileStorage nodes, shared by dataset.yaml, scenario and study
// files: unknown keys are errors, and every message names the file and the key.
#pragma once

#include <set>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace YAML {
class Node;
}

namespace rigcal {

// Limits of what the readers accept (docs/conventions.md, "Limits"): far beyond any real sensor or
// board, and small enough that nothing they size can exhaust memory.
constexpr int kMaxImageSide = 20000;  // px (a 400-megapixel image)
constexpr int kMaxBoardSide = 200;    // inner corners along a side
constexpr int kMaxFrames = 100000;    // board or wall frames of a scenario

// Throws rigcal::Error if `node` (a map) has a key outside `allowed`; `where` prefixes key names.
void CheckKeys(const cv::FileNode& node, const std::set<std::string>& allowed, const std::string& file,
               const std::string& where);
// A number; throws if missing or not numeric.
double ReadNumber(const cv::FileNode& node, const std::string& file, const std::string& key);
// A number, or `fallback` when the key is absent.
double ReadNumberOr(const cv::FileNode& node, double fallback, const std::string& file, const std::string& key);
// A whole number in [lo, hi] (sizes and counts: a reader bounds what it would allocate before it
// allocates); throws naming the key, its value and the range.
int ReadInt(const cv::FileNode& node, const std::string& file, const std::string& key, int lo, int hi);
int ReadIntOr(const cv::FileNode& node, int fallback, const std::string& file, const std::string& key, int lo, int hi);
std::string ReadStringOr(const cv::FileNode& node, const std::string& fallback, const std::string& file,
                         const std::string& key);
// A list of numbers of the given length (any length when n < 0).
std::vector<double> ReadNumbers(const cv::FileNode& node, int n, const std::string& file, const std::string& key);
// Throws rigcal::Error naming the file unless it is a regular file (a FIFO, a directory, a symlink
// loop or a device would block or fail inside the parser) of at most `max_bytes`.
void CheckReadableFile(const std::string& path, const std::string& what, std::uintmax_t max_bytes = 1ull << 30);
// The first key that a mapping of YAML `text` holds twice, as "parent.key" (block and flow mappings,
// list items each their own mapping), or "" when there is none. OpenCV's parser keeps one of the
// values without a word; the readers refuse such files instead.
std::string FindDuplicateKey(const std::string& text);
// Opens a FileStorage for reading (after FindDuplicateKey on its text); throws rigcal::Error naming the file if it is missing or unparsable.
cv::FileStorage OpenForReading(const std::string& path, const std::string& what);

// OpenCV allocates rows x cols of an !!opencv-matrix before it reads the data: a matrix whose size
// its data do not back asked for 64 GB once (fuzzing). Throws rigcal::Error naming file and key
// unless rows x cols is the number of values in `data` (nodes that are not such matrices pass).
void CheckMatrixNode(const cv::FileNode& node, const std::string& file, const std::string& key);

// `text` (a file's contents; OpenCV's "%YAML:1.0" first line skipped) parsed by yaml-cpp, or a
// rigcal::Error naming the file, the parser's reason and the line in the file. Used for Kalibr's and
// ROS's files (rigcal import) and as the syntax check of OpenForReading.
YAML::Node ParseYamlText(const std::string& text, const std::string& path, const std::string& what);

// What OpenCV's FileNode throws for a node of the wrong kind (a value or a list where a mapping
// belongs, found by the fuzz harnesses: docs/robustness.md) as a rigcal::Error naming the file.
[[noreturn]] void ThrowMalformed(const std::string& path, const std::string& what, const cv::Exception& e);
// A reader's body with that translation around it.
template <typename F>
auto GuardFileNodes(const std::string& path, const std::string& what, F&& body) -> decltype(body()) {
  try {
    return body();
  } catch (const cv::Exception& e) {
    ThrowMalformed(path, what, e);
  }
}

}  // namespace rigcal
