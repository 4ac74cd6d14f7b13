// rigcal study --spec FILE --out DIR: a parameter study (datasets/studies/README.md).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <unistd.h>

#include <gflags/gflags.h>
#include <glog/logging.h>

#include "io/atomic_file.h"
#include "io/csv.h"
#include "io/error.h"
#include "io/html_page.h"
#include "io/markdown_html.h"
#include "io/parallel.h"
#include "io/plot.h"
#include "solver/evaluate/study.h"
#include "tools/command.h"
#include "tools/log_routing.h"

DEFINE_string(spec, "", "study: the study spec (OpenCV FileStorage YAML, see datasets/studies/README.md)");
DEFINE_int32(realizations, 0, "study: use this many realizations instead of the spec's (0 = the spec's)");
DEFINE_string(shard, "", "study: K/N runs only shard K (1..N) of N, into DIR/shard-K-of-N.csv (merge with --merge)");
DEFINE_bool(merge, false, "study: combine DIR/shard-*-of-N.csv into results.csv, summary.md and plots");
DEFINE_bool(list_runs, false, "study: print every run (index, shard of --shard's N, combination, realization, seed) and stop");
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

struct StudyTable {
  std::vector<std::string> header;
  size_t first_value = 0;
};

StudyTable MakeHeader(const StudySpec& spec, const std::vector<std::string>& columns) {
  StudyTable t;
  t.header = {"combination", "realization", "seed"};
  for (const auto& [name, values] : spec.sweep) t.header.push_back(name);
  for (const char* h : {"status", "reason", "seconds", "iterations"}) t.header.push_back(h);
  t.header.insert(t.header.end(), columns.begin(), columns.end());
  t.first_value = t.header.size() - columns.size();
  return t;
}

// Rows of a results file of this spec, checked against its combinations: `done` collects the
// (combination, realization) pairs, `keep` the rows, `records` those within the spec's realizations.
// Returns whether the file's last line was cut off.
bool LoadResults(const std::string& csv, const StudySpec& spec, const std::vector<Settings>& combos,
                 const std::vector<std::string>& columns, const StudyTable& table, std::set<std::pair<int, int>>* done,
                 std::vector<std::vector<std::string>>* keep, std::vector<StudyRecord>* records) {
  const CsvTable t = ReadCsv(csv);
  if (t.header != table.header)
    throw Error(csv, "was written for a different study (its columns differ from this spec's); use another --out");
  const size_t first_value = table.first_value;
  for (size_t i = 0; i < t.rows.size(); ++i) {
    const auto& row = t.rows[i];
    StudyRecord r;
    r.combination = std::atoi(row[0].c_str());
    r.realization = std::atoi(row[1].c_str());
    if (r.combination < 0 || r.combination >= static_cast<int>(combos.size()))
      throw Error(csv, "row " + std::to_string(i + 1) + " names combination " + row[0] + ", which this spec does not have");
    for (size_t s = 0; s < spec.sweep.size(); ++s)
      if (row[3 + s] != combos[r.combination][s].second)
        throw Error(csv, "row " + std::to_string(i + 1) + ": " + table.header[3 + s] + " is " + row[3 + s] + " but the spec's combination " +
                             row[0] + " has " + combos[r.combination][s].second + "; use another --out");
    if (!done->insert({r.combination, r.realization}).second) continue;
    r.ok = row[first_value - 4] == "ok";
    r.reason = row[first_value - 3];
    r.seconds = std::atof(row[first_value - 2].c_str());
    r.iterations = std::atoi(row[first_value - 1].c_str());
    for (size_t c = 0; c < columns.size(); ++c)
      if (!row[first_value + c].empty()) r.values[columns[c]] = std::atof(row[first_value + c].c_str());
    keep->push_back(row);
    if (r.realization < spec.realizations) records->push_back(r);  // rows beyond --realizations stay in the file
  }
  if (t.dropped_partial_line) LOG(WARNING) << csv << ": its last line was cut off (an interrupted run); dropped, that run is repeated";
  return t.dropped_partial_line;
}

std::string FileText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The run list in its fixed order (realization by realization, so that an interrupted study has every
// combination about equally far); run i belongs to shard i mod N + 1, which spreads every combination
// (and so the cost) evenly over the shards.
std::vector<std::pair<int, int>> AllRuns(const StudySpec& spec, size_t combinations) {
  std::vector<std::pair<int, int>> runs;
  for (int r = 0; r < spec.realizations; ++r)
    for (int c = 0; c < static_cast<int>(combinations); ++c) runs.emplace_back(c, r);
  return runs;
}

bool ParseShard(const std::string& text, int* k, int* n) {
  char slash = 0;
  std::istringstream s(text);
  return (s >> *k >> slash >> *n) && slash == '/' && s.peek() == EOF && *n >= 1 && *k >= 1 && *k <= *n;
}

// DIR/summary.html: the summary and its plots (as SVG) in one self-contained page (docs/report.md).
void WriteSummaryPage(const std::filesystem::path& dir, const std::string& name, const std::string& summary, std::vector<Plot> plots) {
  const std::string scratch = (dir / ("summary.plots." + std::to_string(::getpid()))).string();
  std::vector<HtmlFigure> figures;
  for (Plot& p : plots) {
    p.svg = true;
    figures.push_back({"plot-" + p.file_stem, p.title, scratch + "/" + p.file_stem + ".svg"});
  }
  const std::string problem = WritePlots(scratch, plots);
  if (!problem.empty()) std::cerr << "study: summary.html: " << problem << "\n";
  const std::string page = HtmlDocument("rigcal study: " + name, "<h1>rigcal study: " + EscapeHtml(name) + "</h1>\n<section id=\"summary\">\n" + MarkdownToHtml(summary) +
                                                            "</section>\n<section id=\"plots\">\n<h2>Plots</h2>\n" + FiguresHtml(figures) +
                                                            "</section>\n");
  std::error_code ec;
  std::filesystem::remove_all(scratch, ec);
  WriteFileAtomically((dir / "summary.html").string(), page);
}

// Returns what was written besides summary.md, for the last line ("no plots" when there are none).
std::string WriteSummaryAndPlots(const std::filesystem::path& dir, const StudySpec& spec, const std::vector<Settings>& combos,
                                 const std::vector<StudyRecord>& records, const std::vector<std::string>& columns) {
  const std::string summary = StudySummary(spec, combos, records, columns);
  WriteFileAtomically((dir / "summary.md").string(), summary);
  const std::vector<Plot> plots = StudyPlots(spec, combos, records, columns);
  const std::string plot_problem = WritePlots((dir / "plots").string(), plots);
  if (!plot_problem.empty()) std::cerr << "study: " << plot_problem << "\n";
  WriteSummaryPage(dir, spec.name, summary, plots);
  std::cout << summary;
  if (plots.empty()) return "no plots (a single combination)";
  if (!plot_problem.empty()) return "no plots (" + plot_problem + ")";
  return std::to_string(plots.size()) + " plots in " + (dir / "plots").string() + "/";
}

// --merge: every shard file of one N, made from this spec, into results.csv (sorted by realization,
// then combination), summary.md and plots; missing and failed runs are named.
int MergeShards(const std::filesystem::path& dir, const StudySpec& spec, const std::vector<Settings>& combos,
                const std::vector<std::string>& columns, const StudyTable& table) {
  std::map<int, std::vector<std::string>> by_n;  // N -> shard files
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    int k = 0, n = 0;
    char tail[8] = {0};
    const std::string name = e.path().filename().string();
    if (std::sscanf(name.c_str(), "shard-%d-of-%d.%7s", &k, &n, tail) == 3 && std::string(tail) == "csv") by_n[n].push_back(e.path().string());
  }
  if (by_n.empty()) throw Error(dir.string(), "has no shard-K-of-N.csv files to merge");
  if (by_n.size() > 1) throw Error(dir.string(), "holds shards of different splits (several N); merge one split at a time");
  const std::string spec_text = FileText(spec.path);
  std::set<std::pair<int, int>> done;
  std::vector<std::vector<std::string>> rows;
  std::vector<StudyRecord> records;
  for (const auto& f : by_n.begin()->second) {
    const std::string shard_spec = f.substr(0, f.size() - 4) + ".spec.yaml";
    if (!std::filesystem::exists(shard_spec) || FileText(shard_spec) != spec_text)
      throw Error(f, "was made from another spec than " + spec.path + " (its " + shard_spec + " differs or is missing)");
    LoadResults(f, spec, combos, columns, table, &done, &rows, &records);
  }
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) {
    return std::make_pair(std::atoi(a[1].c_str()), std::atoi(a[0].c_str())) < std::make_pair(std::atoi(b[1].c_str()), std::atoi(b[0].c_str()));
  });
  std::string text = CsvLine(table.header);
  for (const auto& r : rows) text += CsvLine(r);
  WriteFileAtomically((dir / "results.csv").string(), text);
  WriteFileAtomically((dir / "spec.yaml").string(), spec_text);
  int missing = 0, failed = 0;
  for (const auto& run : AllRuns(spec, combos.size()))
    if (!done.count(run) && ++missing <= 20)
      std::cerr << "study merge: combination " << run.first << " realization " << run.second << " is in no shard\n";
  for (const auto& rec : records) failed += !rec.ok;
  WriteSummaryAndPlots(dir, spec, combos, records, columns);
  std::cout << "\nmerged " << by_n.begin()->second.size() << " shard files of " << by_n.begin()->first << " into "
            << (dir / "results.csv").string() << ": " << rows.size() << " runs, " << missing << " missing, " << failed << " failed\n";
  return missing ? 3 : 0;
}

int RunStudy(const std::vector<std::string>& args) {
  if (!args.empty()) return UsageError("study", "takes no positional arguments");
  if (FLAGS_spec.empty()) return UsageError("study", "--spec FILE is required");
  if (FLAGS_out.empty()) return UsageError("study", "--out DIR is required");
  if (FLAGS_realizations < 0 || FLAGS_realizations > 100000)
    return UsageError("study", "--realizations must be in [0, 100000] (0 = the spec's)");
  StudySpec spec = ReadStudySpec(FLAGS_spec);
  if (FLAGS_realizations > 0) spec.realizations = FLAGS_realizations;
  const std::vector<Settings> combos = StudyCombinations(spec);
  const std::vector<std::string> columns = StudyValueColumns(spec.scenario.rig);
  const StudyTable table = MakeHeader(spec, columns);
  const std::vector<std::string>& header = table.header;
  int shard = 0, shards = 0;
  if (!FLAGS_shard.empty() && !ParseShard(FLAGS_shard, &shard, &shards))
    return UsageError("study", "--shard must be K/N with 1 <= K <= N, e.g. 3/8");
  if (FLAGS_merge && !FLAGS_shard.empty()) return UsageError("study", "--merge and --shard do not go together");
  const std::vector<std::pair<int, int>> runs = AllRuns(spec, combos.size());
  if (FLAGS_list_runs) {
    std::cout << "index\tshard\tcombination\trealization\tseed\tsettings\n";
    for (size_t i = 0; i < runs.size(); ++i) {
      std::string settings;
      for (const auto& [name, value] : combos[runs[i].first]) settings += (settings.empty() ? "" : ", ") + name + "=" + value;
      std::cout << i << "\t" << (shards ? std::to_string(i % shards + 1) + "/" + std::to_string(shards) : "-") << "\t" << runs[i].first
                << "\t" << runs[i].second << "\t" << RealizationSeed(spec, runs[i].second) << "\t" << settings << "\n";
    }
    return 0;
  }

  const std::filesystem::path dir(FLAGS_out);
  MakeDirectories(dir.string());
  if (FLAGS_merge) return MergeShards(dir, spec, combos, columns, table);
  const std::string stem = shards ? "shard-" + std::to_string(shard) + "-of-" + std::to_string(shards) : "results";
  const std::string csv = (dir / (stem + ".csv")).string();
  // Each run's solver lines and warnings go to DIR/<stem>.log, kept when the command returns (not
  // when it throws); the console has the study's own lines (docs/studies.md).
  LogRouting routing((dir / (stem + ".log")).string(), LogRouting::Console::kCommandOnly);
  struct CommitOnReturn {
    LogRouting& r;
    ~CommitOnReturn() {
      if (std::uncaught_exceptions() == 0) r.Commit();
    }
  } commit_log{routing};
  // Resume: rows already written are kept, their runs not repeated.
  std::vector<StudyRecord> records;
  std::vector<std::vector<std::string>> keep;
  std::set<std::pair<int, int>> done;
  bool rewrite = false;
  if (std::filesystem::exists(csv)) rewrite = LoadResults(csv, spec, combos, columns, table, &done, &keep, &records);
  WriteFileAtomically((dir / (shards ? stem + ".spec.yaml" : std::string("spec.yaml"))).string(), FileText(spec.path));
  std::vector<std::pair<int, int>> pending;
  int total = 0;
  for (size_t i = 0; i < runs.size(); ++i) {
    if (shards && static_cast<int>(i % shards) + 1 != shard) continue;
    ++total;
    if (!done.count(runs[i])) pending.push_back(runs[i]);
  }
  std::cout << "study " << spec.name << ": " << combos.size() << " combinations x " << spec.realizations << " realizations"
            << (shards ? ", shard " + FLAGS_shard + ": " : " = ") << total << " runs; " << (total - pending.size()) << " already in " << csv << ", " << pending.size() << " to run on "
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

  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (shards) {
    std::cout << "wrote " << csv << " (" << pending.size() << " runs in " << std::fixed << std::setprecision(1) << s / 60
              << " min wall); `rigcal study --spec " << FLAGS_spec << " --out " << FLAGS_out << " --merge` combines the shards\n";
    return 0;
  }
  const std::string plots = WriteSummaryAndPlots(dir, spec, combos, records, columns);
  std::cout << "\nwrote " << csv << ", " << (dir / "summary.md").string() << ", " << (dir / "summary.html").string() << " and " << plots << " ("
            << pending.size() << " runs in " << std::fixed << std::setprecision(1) << s / 60 << " min wall)\n";
  return 0;
}

std::string Usage() {
  std::string u =
      "usage: rigcal study --spec FILE --out DIR [--threads N] [--realizations N] [--shard K/N | --merge] [--list_runs]\n\n"
      "Runs every combination of the spec's swept settings for its number of Monte-Carlo realizations:\n"
      "simulate (in memory), calibrate (staged, or staged then joint), compare with the truth. Writes\n"
      "DIR/results.csv (one row per run, appended as runs finish), DIR/summary.md and summary.html (mean and 3 sigma per\n"
      "combination, the efficiency check) and DIR/plots/*.png (gnuplot). Runs in parallel, one per thread.\n"
      "Run it again with the same --out to resume: finished runs are kept, not repeated. A failed run is\n"
      "recorded with its reason and the study goes on.\n"
      "On a cluster: --shard K/N runs every N-th run (from the K-th) into DIR/shard-K-of-N.csv, resumable; once\n"
      "all shards are done, --merge writes results.csv, summary.md and plots (exit status 3 if runs are missing).\n"
      "--list_runs prints the runs. Slurm and GNU parallel recipes: docs/studies.md.\n\nSettings (sweep: or set: in the spec):\n";
  for (const auto& [name, help] : StudySettingHelp()) u += "  " + name + ": " + help + "\n";
  return u;
}

const CommandRegistrar kRegister({"study", "a parameter study: simulate, calibrate and compare over swept settings", Usage(),
                                  {"spec", "out", "threads", "realizations", "shard", "merge", "list_runs"}, RunStudy});

}  // namespace
}  // namespace rigcal
