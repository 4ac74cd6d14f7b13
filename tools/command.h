// The subcommand registry of the `rigcal` program. Each subcommand file registers one Command with
// its usage text and the flags it reads; main() dispatches, prints help and rejects foreign flags.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace rigcal {

struct Command {
  std::string name;
  std::string summary;  // one line for `rigcal help`
  std::string usage;    // full usage text for `rigcal NAME --help`
  std::vector<std::string> flags;  // gflags names this command reads
  int (*run)(const std::vector<std::string>& args) = nullptr;  // positional arguments
};

std::vector<Command>& Commands();
struct CommandRegistrar {
  explicit CommandRegistrar(Command c) { Commands().push_back(std::move(c)); }
};

// Runs `process(i)` for every input file on --threads threads. A rigcal::Error is reported as
// "<file>: <problem>; skipped" (unless the message already starts with the file) and the others go on;
// progress is logged every 50 files with the time left. Returns how many failed.
int ForEachInputFile(const std::string& command, const std::vector<std::string>& files, const std::function<void(int)>& process);

// Throws rigcal::Error naming `out` when writing it would replace one of `inputs` (the same file by
// any path: links and relative paths included). Outputs never destroy inputs.
void RefuseToOverwrite(const std::string& out, const std::vector<std::string>& inputs);

// Throws rigcal::Error naming `out` when its folder does not exist or `out` is a folder: checked
// before any work, so that a command never fails after writing some of its outputs.
void CheckOutputFile(const std::string& out);

// Prints "rigcal NAME: message" to stderr and returns the exit code for bad usage (2).
int UsageError(const std::string& command, const std::string& message);

}  // namespace rigcal
