// rigcal study --spec FILE --out DIR: a parameter study (datasets/studies/README.md).
#include <chrono>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <set>
#include <sstream>

#include <gflags/gflags.h>
#include <glog/logging.h>

#include "io/atomic_file.h"
#include "io/csv.h"
#include "io/error.h"
#include "io/parallel.h"
#include "io/plot.h"
#include "solver/study.h"
#include "tools/command.h"

DEFINE_string(spec, "", "study: the study spec (OpenCV FileStorage YAML, see datasets/studies/README.md)");
DEFINE_int32(realizations, 0, "study: use this many realizations instead of the spec's (0 = the spec's)");
DECLARE_string(out);
DECLARE_int32(threads);

namespace rigcal {
namespace {

std::string Num(double x) {
  if (!std::isfinite(x)) return "";
  std::ostringstream s;
  s << std::setprecision(9) << x;
  return s.str();
}

int RunStudy(const std::vector<std::string>& args) {
  if (!args.empty()) return UsageError("study", "takes no positional arguments");
  if (FLAGS_spec.empty()) return UsageError("study", "--spec FILE is required");
  if (FLAGS_out.empty()) return UsageError("study", "--out DIR is required");
  if (FLAGS_realizations < 0) return UsageError("study", "--realizations must be >= 0");
  StudySpec spec = ReadStudySpec(FLAGS_spec);
  if (FLAGS_realizations > 0) spec.realizations = FLAGS_realizations;
  const std::vector<Settings> combos = StudyCombinations(spec);
  const std::vector<std::string> columns = StudyValueColumns(spec.scenario.rig);
  std::vector<std::string> header = {"combination", "realization", "seed"};
  for (const auto& [name, values] : spec.sweep) header.push_back(name);
  for (const char* h : {"status", "reason", "seconds", "iterations"}) header.push_back(h);
  header.insert(header.end(), columns.begin(), columns.end());
  const size_t first_value = header.size() - columns.size();

  const std::filesystem::path dir(FLAGS_out);
  MakeDirectories(dir.string());
  const std::string csv = (dir / "results.csv").string();
  // Resume: rows already written are kept, their runs not repeated.
  std::vector<StudyRecord> records;
  std::vector<std::vector<std::string>> keep;
  std::set<std::pair<int, int>> done;
  bool rewrite = false;
  if (std::filesystem::exists(csv)) {
    const CsvTable t = ReadCsv(csv);
    if (t.header != header)
      throw Error(csv, "was written for a different study (its columns differ from this spec's); use another --out");
    rewrite = t.dropped_partial_line;
    for (size_t i = 0; i < t.rows.size(); ++i) {
      const auto& row = t.rows[i];
      StudyRecord r;
      r.combination = std::atoi(row[0].c_str());
      r.realization = std::atoi(row[1].c_str());
      if (r.combination < 0 || r.combination >= static_cast<int>(combos.size()))
        throw Error(csv, "row " + std::to_string(i + 1) + " names combination " + row[0] + ", which this spec does not have");
      for (size_t s = 0; s < spec.sweep.size(); ++s)
        if (row[3 + s] != combos[r.combination][s].second)
          throw Error(csv, "row " + std::to_string(i + 1) + ": " + header[3 + s] + " is " + row[3 + s] + " but the spec's combination " +
                               row[0] + " has " + combos[r.combination][s].second + "; use another --out");
      if (!done.insert({r.combination, r.realization}).second) continue;
      r.ok = row[first_value - 4] == "ok";
      r.reason = row[first_value - 3];
      r.seconds = std::atof(row[first_value - 2].c_str());
      r.iterations = std::atoi(row[first_value - 1].c_str());
      for (size_t c = 0; c < columns.size(); ++c)
        if (!row[first_value + c].empty()) r.values[columns[c]] = std::atof(row[first_value + c].c_str());
      keep.push_back(row);
      if (r.realization < spec.realizations) records.push_back(r);  // rows beyond --realizations stay in the file
    }
    if (t.dropped_partial_line) LOG(WARNING) << csv << ": its last line was cut off (an interrupted run); dropped, that run is repeated";
  }
  WriteFileAtomically((dir / "spec.yaml").string(), [&] {
    std::ifstream in(spec.path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }());
  std::vector<std::pair<int, int>> pending;
  // Realization by realization, so that an interrupted study has every combination about equally far.
  for (int r = 0; r < spec.realizations; ++r)
    for (int c = 0; c < static_cast<int>(combos.size()); ++c)
      if (!done.count({c, r})) pending.emplace_back(c, r);
  const int total = static_cast<int>(combos.size()) * spec.realizations;
  std::cout << "study " << spec.name << ": " << combos.size() << " combinations x " << spec.realizations << " realizations = " << total
            << " runs; " << (total - pending.size()) << " already in " << csv << ", " << pending.size() << " to run on "
            << WorkerThreads(FLAGS_threads) << " threads\n";

  CsvAppender appender(csv, header, keep, rewrite);
  std::mutex mutex;
  int finished = 0, failed = 0;
  const auto t0 = std::chrono::steady_clock::now();
  ParallelFor(static_cast<int>(pending.size()), [&](int i) {
    const auto [c, r] = pending[i];
    const StudyOutcome o = RunStudyRealization(spec, combos[c], r);
    std::vector<std::string> row = {std::to_string(c), std::to_string(r), std::to_string(RealizationSeed(spec, r))};
    for (const auto& [name, value] : combos[c]) row.push_back(value);
    row.push_back(o.ok ? "ok" : "failed");
    row.push_back(o.reason);
    row.push_back(Num(o.seconds));
    row.push_back(std::to_string(o.iterations));
    for (const auto& col : columns) {
      auto it = o.values.find(col);
      row.push_back(it == o.values.end() ? "" : Num(it->second));
    }
    std::lock_guard<std::mutex> lock(mutex);
    appender.Append(row);
    records.push_back({c, r, o.ok, o.reason, o.seconds, o.iterations, o.values});
    ++finished;
    if (!o.ok) {
      ++failed;
      std::cerr << "study: combination " << c << " realization " << r << " failed: " << o.reason << " (recorded; the study goes on)\n";
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double left = s / finished * (pending.size() - finished);
    LOG(INFO) << "study: " << (total - pending.size() + finished) << "/" << total << " runs (" << failed << " failed), " << std::fixed
              << std::setprecision(1) << s / 60 << " min, about " << left / 60 << " min left";
  }, FLAGS_threads);

  const std::string summary = StudySummary(spec, combos, records, columns);
  WriteFileAtomically((dir / "summary.md").string(), summary);
  const std::string plot_problem = WritePlots((dir / "plots").string(), StudyPlots(spec, combos, records, columns));
  if (!plot_problem.empty()) std::cerr << "study: " << plot_problem << "\n";
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << summary << "\nwrote " << csv << ", " << (dir / "summary.md").string() << " and " << (dir / "plots").string() << "/ ("
            << pending.size() << " runs in " << std::fixed << std::setprecision(1) << s / 60 << " min wall)\n";
  return 0;
}

std::string Usage() {
  std::string u =
      "usage: rigcal study --spec FILE --out DIR [--threads N] [--realizations N]\n\n"
      "Runs every combination of the spec's swept settings for its number of Monte-Carlo realizations:\n"
      "simulate (in memory), calibrate (staged, or staged then joint), compare with the truth. Writes\n"
      "DIR/results.csv (one row per run, appended as runs finish), DIR/summary.md (mean and 3 sigma per\n"
      "combination, the efficiency check) and DIR/plots/*.png (gnuplot). Runs in parallel, one per thread.\n"
      "Run it again with the same --out to resume: finished runs are kept, not repeated. A failed run is\n"
      "recorded with its reason and the study goes on.\n\nSettings (sweep: or set: in the spec):\n";
  for (const auto& [name, help] : StudySettingHelp()) u += "  " + name + ": " + help + "\n";
  return u;
}

const CommandRegistrar kRegister({"study", "a parameter study: simulate, calibrate and compare over swept settings", Usage(),
                                  {"spec", "out", "threads", "realizations"}, RunStudy});

}  // namespace
}  // namespace rigcal
