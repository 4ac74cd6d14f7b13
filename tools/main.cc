// rigcal: joint calibration of a fisheye stereo camera and a depth sensor. Dispatches subcommands.
#include <algorithm>
#include <cstring>
#include <iostream>

#include <malloc.h>

#include <gflags/gflags.h>
#include <glog/logging.h>

#include "io/error.h"
#include "tools/command.h"

namespace {

const rigcal::Command* Find(const std::string& name) {
  for (const auto& c : rigcal::Commands())
    if (c.name == name) return &c;
  return nullptr;
}

void PrintOverview() {
  std::cout << "rigcal: calibrate a fisheye stereo camera and a depth sensor (units: mm, px)\n\n"
            << "usage: rigcal <command> [arguments] [--flags]\n\ncommands:\n";
  auto commands = rigcal::Commands();
  std::sort(commands.begin(), commands.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  for (const auto& c : commands) std::cout << "  " << c.name << std::string(16 - std::min<size_t>(15, c.name.size()), ' ') << c.summary << "\n";
  std::cout << "\nrigcal help <command> or rigcal <command> --help for a command's arguments and flags.\n";
}

void PrintHelp(const rigcal::Command& c) {
  std::cout << "rigcal " << c.name << ": " << c.summary << "\n\n" << c.usage << "\n";
  if (!c.flags.empty()) std::cout << "\nflags:\n";
  for (const auto& f : c.flags) {
    gflags::CommandLineFlagInfo info;
    if (!gflags::GetCommandLineFlagInfo(f.c_str(), &info)) continue;
    std::string def = info.default_value.empty() ? "\"\"" : info.default_value;
    if (info.type == "double") def = std::to_string(std::stod(def)), def.erase(def.find_last_not_of('0') + 1), def.erase(def.find_last_not_of('.') + 1);
    std::cout << "  --" << info.name << " (" << info.type << ", default " << def << ")\n      " << info.description << "\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  // Large buffers (images, depth maps, Jacobians) from the heap and kept there when freed: on this
  // machine kind a fresh page costs a fault of several microseconds, and glibc's default mmaps each
  // buffer above 128 KB anew (docs/benchmarks.md, "Process overhead").
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  FLAGS_logtostderr = true;
  FLAGS_colorlogtostderr = false;
  google::InitGoogleLogging(argv[0]);
  if (argc < 2 || !std::strcmp(argv[1], "help") || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    if (argc >= 3 && !std::strcmp(argv[1], "help")) {
      const rigcal::Command* c = Find(argv[2]);
      if (!c) {
        std::cerr << "rigcal: unknown command '" << argv[2] << "'\n";
        return 2;
      }
      PrintHelp(*c);
      return 0;
    }
    PrintOverview();
    return argc < 2 ? 2 : 0;
  }
  const rigcal::Command* c = Find(argv[1]);
  if (!c) {
    std::cerr << "rigcal: unknown command '" << argv[1] << "'\n\n";
    PrintOverview();
    return 2;
  }
  for (int i = 2; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h") || !std::strcmp(argv[i], "-help")) {
      PrintHelp(*c);
      return 0;
    }
  }
  // gflags sees "rigcal <command>" as the program and the rest as its arguments.
  std::vector<char*> args;
  std::string program = std::string("rigcal ") + c->name;
  args.push_back(program.data());
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  int n = static_cast<int>(args.size());
  char** a = args.data();
  gflags::SetUsageMessage(c->usage);
  gflags::ParseCommandLineNonHelpFlags(&n, &a, /*remove_flags=*/true);
  // A flag that belongs to another command is a mistake, not something to ignore silently.
  std::vector<gflags::CommandLineFlagInfo> all;
  gflags::GetAllFlags(&all);
  for (const auto& info : all) {
    if (info.is_default || info.filename.find("tools/") == std::string::npos) continue;
    if (std::find(c->flags.begin(), c->flags.end(), info.name) == c->flags.end())
      return rigcal::UsageError(c->name, "--" + info.name + " is not a flag of this command");
  }
  std::vector<std::string> positional(a + 1, a + n);
  try {
    return c->run(positional);
  } catch (const rigcal::Error& e) {
    std::cerr << "rigcal " << c->name << ": error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "rigcal " << c->name << ": internal error: " << e.what() << "\n";
    return 3;
  }
}
