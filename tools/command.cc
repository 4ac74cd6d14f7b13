#include "tools/command.h"

#include <iostream>

#include <gflags/gflags.h>

// Flags shared by several commands (each command lists the ones it reads).
DEFINE_string(out, "", "output path (a folder or a file, as the command says)");
DEFINE_int32(threads, 0, "worker threads (0 = all cores)");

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
