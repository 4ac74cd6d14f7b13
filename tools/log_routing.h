// Where `rigcal calibrate`'s log goes (issue 32: the console shows progress and the lines that matter,
// the detail goes to a file next to the calibration). Every line goes to the log file; the console
// gets warnings and errors, the commands' own lines (tools/) and Progress lines (io/progress.h).
#pragma once

#include <memory>
#include <string>

namespace rigcal {

class LogRouting {
 public:
  enum class Console {
    kProgress,     // warnings, the commands' own lines and Progress lines (rigcal calibrate)
    kCommandOnly,  // the commands' own lines and errors (rigcal study: its runs' detail is the log's)
  };
  // Routes glog's lines until destroyed, the file's into `log_path`.tmp. Throws Error when that
  // cannot be opened.
  explicit LogRouting(const std::string& log_path, Console console = Console::kProgress);
  // The command succeeded: the log becomes `log_path` (replacing an older one). Without it, the log
  // is removed when the routing ends, as every output of a failed command is (the console has the
  // error; --detail shows every line there).
  void Commit();
  ~LogRouting();
  LogRouting(const LogRouting&) = delete;
  LogRouting& operator=(const LogRouting&) = delete;

  // Whether a line of this severity from this source file is shown on the console.
  static bool OnConsole(int severity, const std::string& base_filename, Console console = Console::kProgress);

 private:
  struct Sinks;
  std::unique_ptr<Sinks> sinks_;
};

}  // namespace rigcal
