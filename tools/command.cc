#include "tools/command.h"

#include <iostream>

namespace rigcal {

std::vector<Command>& Commands() {
  static std::vector<Command> commands;
  return commands;
}

int UsageError(const std::string& command, const std::string& message) {
  std::cerr << "rigcal " << command << ": " << message << "\n(see: rigcal " << command << " --help)\n";
  return 2;
}

}  // namespace rigcal
