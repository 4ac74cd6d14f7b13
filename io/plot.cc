#include "io/plot.h"

#include <cmath>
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

std::string Gnuplot(const std::string& script) { return "gnuplot " + Shell(script) + " >/dev/null 2>&1"; }

// Writes BASE.dat and BASE.gp, runs gnuplot (which draws into `tmp`) and renames `tmp` to `out`.
// Returns an empty string or what went wrong.
std::string Draw(const std::filesystem::path& base, const std::string& data, const std::string& script, const std::string& tmp,
                 const std::string& out) {
  WriteFileAtomically(base.string() + ".dat", data);
  WriteFileAtomically(base.string() + ".gp", script);
  if (std::system(Gnuplot(base.string() + ".gp").c_str()) != 0 || !std::filesystem::exists(tmp))
    return "gnuplot failed on " + base.string() + ".gp";
  std::filesystem::rename(tmp, out);
  return "";
}

const char kSvgTerminal[] = "set terminal svg size 900,640 dynamic noenhanced font 'sans,13'\n";

std::string Join(const std::string& a, const std::string& b) { return a.empty() ? b : b.empty() ? a : a + "; " + b; }

std::string DrawHeatMap(const std::string& dir, const HeatMap& m) {
  const std::filesystem::path base = std::filesystem::path(dir) / m.file_stem;
  const std::string svg = base.string() + ".svg", tmp = base.string() + ".tmp.svg", dat = base.string() + ".dat";
  std::ostringstream data, script;
  data << std::setprecision(6);
  for (int j = 0; j < m.values.rows; ++j) {
    for (int i = 0; i < m.values.cols; ++i) {
      const float v = m.values(j, i);
      data << i * m.step_px << " " << j * m.step_px << " ";
      if (std::isfinite(v)) data << v << "\n";
      else data << "NaN\n";
    }
    data << "\n";
  }
  script << kSvgTerminal << "set title " << Quoted(m.title) << "\nset xlabel \"u [px]\"\nset ylabel \"v [px]\"\n"
         << "set cblabel " << Quoted(m.cbar_label) << "\nset xrange [0:" << m.width << "]\nset yrange [" << m.height << ":0]\n"
         << "set size ratio -1\nset palette rgbformulae 33,13,10\n";
  std::string contour_plot;
  if (m.contours) {
    const std::string cont = base.string() + ".contours.dat";
    script << "set contour base\nset cntrparam levels auto 8\nunset surface\nset view map\nset table " << Quoted(cont)
           << "\nsplot " << Quoted(dat) << " using 1:2:3 with lines notitle\nunset table\nunset contour\nset surface\n";
    contour_plot = ", " + Quoted(cont) + " using 1:2 with lines lc rgb 'black' lw 1 notitle";
  }
  script << "set output " << Quoted(tmp) << "\nplot " << Quoted(dat) << " using 1:2:3 with image notitle" << contour_plot << "\n";
  return Draw(base, data.str(), script.str(), tmp, svg);
}

std::string DrawVectors(const std::string& dir, const VectorPlot& p) {
  const std::filesystem::path base = std::filesystem::path(dir) / p.file_stem;
  const std::string svg = base.string() + ".svg", tmp = base.string() + ".tmp.svg";
  std::ostringstream data, script;
  data << std::setprecision(7);
  for (const auto& [at, r] : p.arrows) data << at.x() << " " << at.y() << " " << r.x() * p.scale << " " << r.y() * p.scale << "\n";
  script << kSvgTerminal << "set output " << Quoted(tmp) << "\nset title " << Quoted(p.title)
         << "\nset xlabel \"u [px]\"\nset ylabel \"v [px]\"\nset xrange [0:" << p.width << "]\nset yrange [" << p.height
         << ":0]\nset size ratio -1\nset grid\nplot " << Quoted(base.string() + ".dat")
         << " using 1:2:3:4 with vectors head size 4,20 filled lc rgb '#c03030' notitle\n";
  return Draw(base, data.str(), script.str(), tmp, svg);
}

// Every item drawn by `draw` into DIR, the problems joined; gnuplot missing is one problem.
template <typename T, typename Draw>
std::string DrawAll(const std::string& dir, const std::vector<T>& items, Draw draw) {
  if (items.empty()) return "";
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) return "gnuplot not found (install gnuplot-nox): no plots written";
  MakeDirectories(dir);
  std::string problems;
  for (const T& item : items) problems = Join(problems, draw(dir, item));
  return problems;
}

}  // namespace

std::string WriteHeatMaps(const std::string& dir, const std::vector<HeatMap>& maps) { return DrawAll(dir, maps, DrawHeatMap); }

std::string WriteVectorPlots(const std::string& dir, const std::vector<VectorPlot>& plots) { return DrawAll(dir, plots, DrawVectors); }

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
    const char* style = p.lines    ? "linespoints pt 7 ps 0.6"
                        : p.points ? "points pt 7 ps 1.2"
                        : p.xticks.empty() ? "yerrorlines"
                                           : "yerrorbars pt 7 ps 1.5";
    for (size_t i = 0; i < p.series.size(); ++i)
      script << (i ? ", " : "") << Quoted(base.string() + ".dat") << " index " << i << (p.points || p.lines ? " using 1:2" : " using 1:2:3")
             << " with " << style << " title " << Quoted(p.series[i].label);
    script << "\n";
    problems = Join(problems, Draw(base, data.str(), script.str(), tmp, png));
  }
  return problems;
}

}  // namespace rigcal
