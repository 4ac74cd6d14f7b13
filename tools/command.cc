#include "tools/command.h"

#include <filesystem>

#include <atomic>
#include <chrono>
#include <iostream>
#include <mutex>

#include <gflags/gflags.h>
#include <glog/logging.h>

#include "io/error.h"
#include "io/parallel.h"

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

int ForEachInputFile(const std::string& command, const std::vector<std::string>& files, const std::function<void(int)>& process) {
  std::atomic<int> done{0}, failed{0};
  std::mutex out_mutex;
  const auto t0 = std::chrono::steady_clock::now();
  const int n = static_cast<int>(files.size());
  ParallelFor(n, [&](int i) {
    try {
      process(i);
    } catch (const Error& e) {
      ++failed;
      const std::string what = e.what();
      std::lock_guard<std::mutex> lock(out_mutex);
      std::cerr << (what.rfind(files[i], 0) == 0 ? what : files[i] + ": " + what) << "; skipped\n";
    }
    const int k = ++done;
    if (k % 50 == 0 || k == n) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      LOG(INFO) << command << ": " << k << "/" << n << " files, " << s / k * (n - k) << " s left";
    }
  }, FLAGS_threads);
  return failed;
}

void RefuseToOverwrite(const std::string& out, const std::vector<std::string>& inputs) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path target = fs::weakly_canonical(out, ec);
  for (const auto& in : inputs) {
    std::error_code e1;
    const bool same = fs::exists(out, e1) ? fs::equivalent(out, in, e1) : (!ec && fs::weakly_canonical(in, e1) == target);
    if (same && !e1) throw Error(out, "is an input of this command (" + in + "); choose another output path");
  }
}

void CheckOutputFile(const std::string& out) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path parent = fs::path(out).parent_path();
  if (!parent.empty() && !fs::is_directory(parent, ec)) throw Error(out, "cannot be written: the folder " + parent.string() + " does not exist");
  if (fs::is_directory(out, ec)) throw Error(out, "is a folder; give a file name");
}

}  // namespace rigcal
