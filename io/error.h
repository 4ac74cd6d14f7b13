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

}  // namespace rigcal
