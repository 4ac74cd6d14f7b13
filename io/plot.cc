#include "io/plot.h"

#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "io/atomic_file.h"
#include "io/error.h"

namespace rigcal {

namespace {

std::string Quoted(const std::string& s) {
  std::string q = "\"";
  for (char c : s) q += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
  return q + "\"";
}

std::string Shell(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

std::string WritePlots(const std::string& dir, const std::vector<Plot>& plots) {
  if (plots.empty()) return "";
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) return "gnuplot not found (install gnuplot-nox): no plots written";
  MakeDirectories(dir);
  std::string problems;
  for (const Plot& p : plots) {
    const std::filesystem::path base = std::filesystem::path(dir) / p.file_stem;
    std::ostringstream data, script;
    data << std::setprecision(10);
    for (const auto& s : p.series) {
      data << "# " << s.label << "\n";
      for (size_t i = 0; i < s.x.size(); ++i)
        data << s.x[i] << " " << s.mean[i] << " " << (i < s.three_sigma.size() ? s.three_sigma[i] : 0.0) << "\n";
      data << "\n\n";
    }
    const std::string ext = p.svg ? ".svg" : ".png";
    const std::string png = base.string() + ext, tmp = base.string() + ".tmp" + ext;
    script << (p.svg ? "set terminal svg size 900,600 dynamic noenhanced font 'sans,13'\n" : "set terminal pngcairo size 900,600 noenhanced\n")
           << "set output " << Quoted(tmp) << "\n"
           << "set title " << Quoted(p.title) << "\nset xlabel " << Quoted(p.xlabel) << "\nset ylabel " << Quoted(p.ylabel) << "\n"
           << "set key top left\nset grid\nset offsets graph 0.05, graph 0.05, graph 0.05, 0\nset yrange [0:*]\n";
    if (!p.xticks.empty()) {
      script << "set xrange [0.5:" << p.xticks.size() + 0.5 << "]\nset bmargin 10\nset xtics rotate by -30 (";
      for (size_t i = 0; i < p.xticks.size(); ++i) script << (i ? ", " : "") << Quoted(p.xticks[i]) << " " << i + 1;
      script << ")\n";
      if (p.series.size() == 1) script << "unset key\n";
    }
    script << "plot ";
    const char* style = p.points ? "points pt 7 ps 1.2" : p.xticks.empty() ? "yerrorlines" : "yerrorbars pt 7 ps 1.5";
    for (size_t i = 0; i < p.series.size(); ++i)
      script << (i ? ", " : "") << Quoted(base.string() + ".dat") << " index " << i << (p.points ? " using 1:2" : " using 1:2:3")
             << " with " << style << " title " << Quoted(p.series[i].label);
    script << "\n";
    WriteFileAtomically(base.string() + ".dat", data.str());
    WriteFileAtomically(base.string() + ".gp", script.str());
    if (std::system(("gnuplot " + Shell(base.string() + ".gp") + " >/dev/null 2>&1").c_str()) != 0 || !std::filesystem::exists(tmp)) {
      problems += (problems.empty() ? "" : "; ") + std::string("gnuplot failed on ") + base.string() + ".gp";
      continue;
    }
    std::filesystem::rename(tmp, png);
  }
  return problems;
}

}  // namespace rigcal
