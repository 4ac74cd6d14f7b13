#include "tools/log_routing.h"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>

#include <glog/logging.h>

#include "io/error.h"
#include "io/progress.h"

namespace rigcal {

namespace {

class FileSink : public google::LogSink {
 public:
  explicit FileSink(const std::string& path) : out_(path, std::ios::trunc) {
    if (!out_) throw Error(path + ": cannot open the log file for writing");
  }
  void send(google::LogSeverity severity, const char* full_filename, const char* base_filename, int line,
            const google::LogMessageTime& time, const char* message, size_t message_len) override {
    const std::string text = ToString(severity, base_filename, line, time, message, message_len);
    std::lock_guard<std::mutex> lock(mu_);
    out_ << text << '\n';
    out_.flush();  // a run that dies still leaves its log up to the last line
  }

 private:
  std::mutex mu_;
  std::ofstream out_;
};

class ConsoleSink : public google::LogSink {
 public:
  explicit ConsoleSink(LogRouting::Console console) : console_(console) {}
  void send(google::LogSeverity severity, const char*, const char* base_filename, int, const google::LogMessageTime&,
            const char* message, size_t message_len) override {
    if (severity >= google::GLOG_FATAL || !LogRouting::OnConsole(severity, base_filename, console_)) return;  // glog prints FATAL itself
    const std::string prefix = severity >= google::GLOG_ERROR ? "error: " : severity == google::GLOG_WARNING ? "warning: " : "";
    std::lock_guard<std::mutex> lock(mu_);
    std::cerr << prefix << std::string(message, message_len) << '\n';
  }

 private:
  LogRouting::Console console_;
  std::mutex mu_;
};

}  // namespace

struct LogRouting::Sinks {
  Sinks(const std::string& path, LogRouting::Console c) : path(path), file(path + ".tmp"), console(c) {}
  std::string path;
  FileSink file;
  bool committed = false;
  ConsoleSink console;
  bool logtostderr = true;
  int stderrthreshold = 2;
};

bool LogRouting::OnConsole(int severity, const std::string& base_filename, Console console) {
  const bool command = base_filename.rfind("cmd_", 0) == 0 || base_filename == "command.cc";
  if (console == Console::kCommandOnly) return command || severity >= google::GLOG_ERROR;
  return severity >= google::GLOG_WARNING || base_filename == kProgressSourceFile || command;
}

LogRouting::LogRouting(const std::string& log_path, Console console) : sinks_(std::make_unique<Sinks>(log_path, console)) {
  sinks_->logtostderr = FLAGS_logtostderr;
  sinks_->stderrthreshold = FLAGS_stderrthreshold;
  // glog itself writes nothing but FATAL to the console, and no log files of its own (an empty base
  // name turns a severity's file off).
  FLAGS_logtostderr = false;
  FLAGS_stderrthreshold = google::GLOG_FATAL;
  for (int s = google::GLOG_INFO; s < google::NUM_SEVERITIES; ++s) google::SetLogDestination(s, "");
  google::AddLogSink(&sinks_->file);
  google::AddLogSink(&sinks_->console);
}

void LogRouting::Commit() {
  google::RemoveLogSink(&sinks_->file);
  std::filesystem::rename(sinks_->path + ".tmp", sinks_->path);
  sinks_->committed = true;
}

LogRouting::~LogRouting() {
  google::RemoveLogSink(&sinks_->console);
  if (!sinks_->committed) {
    google::RemoveLogSink(&sinks_->file);
    std::error_code ec;
    std::filesystem::remove(sinks_->path + ".tmp", ec);
  }
  FLAGS_logtostderr = sinks_->logtostderr;
  FLAGS_stderrthreshold = sinks_->stderrthreshold;
}

}  // namespace rigcal
