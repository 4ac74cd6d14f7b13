// The error type for bad data: a message that names the file and the problem. Programmer mistakes
// use CHECK instead; this is for input a user can fix.
#pragma once

#include <stdexcept>
#include <string>

namespace rigcal {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
  // "<file>: <problem>"
  Error(const std::string& file, const std::string& problem) : std::runtime_error(file + ": " + problem) {}
};

// OpenCV's exception messages carry the source path and line; the part after the last "error: ".
inline std::string ShortOpenCvMessage(const std::string& what) {
  const size_t p = what.rfind("error: ");
  std::string s = p == std::string::npos ? what : what.substr(p + 7);
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

}  // namespace rigcal
