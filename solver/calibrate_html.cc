#include "solver/calibrate_html.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <set>
#include <sstream>
#include <tuple>
#include <unistd.h>

#include "io/atomic_file.h"
#include "io/error.h"
#include "io/html_page.h"
#include "io/markdown_html.h"
#include "io/plot.h"

namespace rigcal {

namespace {

std::string Join(const std::string& a, const std::string& b) { return a.empty() ? b : b.empty() ? a : a + "; " + b; }

std::string Fixed(double v, int digits) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(digits) << v;
  return o.str();
}

// One plot per residual type (their units differ): RMS per frame with the stems on the axis, the
// frames the joint left out of that type as a series of their own.
void FramePlots(const JointResult& j, std::vector<Plot>* plots, std::vector<HtmlFigure>* figs) {
  std::map<std::string, std::set<std::string>> out;
  for (const auto& r : j.rejected) out[r.type].insert(r.stem);
  int k = 0;
  for (const auto& [type, by_stem] : j.frame_rms) {
    if (by_stem.empty()) continue;
    const std::string unit = type.find("corners") != std::string::npos ? "RMS [px]" : "RMS [depth unit]";
    Plot p = Plot::SvgPoints("frames_" + std::to_string(k++), type + ": RMS residual per frame", "frame", unit);
    Plot::Series kept{"used", {}, {}, {}}, left{"left out", {}, {}, {}};
    for (const auto& [stem, rms] : by_stem) {
      p.xticks.push_back(stem);
      Plot::Series& s = out[type].count(stem) ? left : kept;
      s.x.push_back(p.xticks.size());
      s.mean.push_back(rms);
    }
    p.series.push_back(kept);
    if (!left.x.empty()) p.series.push_back(left);
    figs->push_back({"frames-" + std::to_string(k), type + ": per-frame RMS residual; frames left out of it are a series of their own.",
                     p.file_stem + ".svg"});
    plots->push_back(p);
  }
}

// Each camera's corner residuals (u and v) over the robust noise estimate the joint uses (1.4826 x
// the median |r|), as a density beside the unit normal's: a heavier tail is what the noise model
// does not explain.
void ResidualDistributions(const JointResult& j, std::vector<Plot>* plots, std::vector<HtmlFigure>* figs) {
  constexpr double kBin = 0.25, kEdge = 6.0;
  for (const auto& [cam, res] : j.corner_residuals) {
    std::vector<double> r;
    for (const auto& x : res) r.push_back(x.second.x()), r.push_back(x.second.y());
    if (r.size() < 40) continue;
    std::vector<double> a(r.size());
    std::transform(r.begin(), r.end(), a.begin(), [](double v) { return std::abs(v); });
    std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
    const double sigma = 1.4826 * a[a.size() / 2];
    if (!(sigma > 0)) continue;
    const int bins = static_cast<int>(2 * kEdge / kBin);
    std::vector<double> count(bins, 0.0);
    for (double v : r) {
      const int b = static_cast<int>(std::floor((v / sigma + kEdge) / kBin));
      if (b >= 0 && b < bins) count[b] += 1;
    }
    Plot p;
    p.file_stem = "distribution_" + cam;
    p.title = cam + " corner residuals over their estimated noise (" + Fixed(sigma, 3) + " px)";
    p.xlabel = "residual / estimated noise";
    p.ylabel = "density";
    p.lines = p.svg = true;
    Plot::Series h{"residuals (u and v)", {}, {}, {}}, g{"unit normal", {}, {}, {}};
    for (int b = 0; b < bins; ++b) {
      const double x = -kEdge + (b + 0.5) * kBin;
      h.x.push_back(x), h.mean.push_back(count[b] / (r.size() * kBin));
      g.x.push_back(x), g.mean.push_back(std::exp(-0.5 * x * x) / std::sqrt(2 * M_PI));
    }
    p.series = {h, g};
    figs->push_back({"distribution-" + cam,
                     cam + ": the corner residuals' distribution against the noise the joint estimated (1.4826 x their median |r|) "
                           "and the unit normal.",
                     p.file_stem + ".svg"});
    plots->push_back(p);
  }
}

// Depth against distance on the calibration's own frames (rigcal check's judge), raw and corrected.
void DepthPlot(const JointResult& j, std::vector<Plot>* plots, std::vector<HtmlFigure>* figs) {
  if (j.own_depth.empty()) return;
  const Plot p = DepthAgainstDistancePlot(j.own_depth, "depth error per frame against distance (own frames)");
  figs->push_back({"depth-vs-distance",
                   "Depth against the board plane of the colour corners (boards) or about the wall's plane (walls), per frame, "
                   "without D (raw) and with the whole model (corrected).",
                   p.file_stem + ".svg"});
  plots->push_back(p);
}

// f(Z) D in mm at 2 m: what D changes in the corrected depth of a surface 2 m away.
void DMap(const JointResult& j, std::vector<HeatMap>* maps, std::vector<HtmlFigure>* figs) {
  const auto& depth = j.calib.depth;
  if (!depth || depth->distortion_map.empty()) return;
  const DepthCorrector corr = depth->Corrector();
  const int step = 8;
  const cv::Mat1f& D = depth->distortion_map;
  HeatMap m;
  m.file_stem = "d_map";
  m.title = "what D changes at 2 m: corrected depth with D minus without it";
  m.cbar_label = "mm at 2 m";
  m.step_px = step;
  m.width = D.cols, m.height = D.rows;
  m.values = cv::Mat1f(D.rows / step, D.cols / step, NAN);
  double meas;
  if (!corr.Measured(0.0, 2000.0, &meas)) return;
  for (int r = 0; r < m.values.rows; ++r)
    for (int c = 0; c < m.values.cols; ++c) {
      double a, b;
      if (corr.Corrected(D(r * step, c * step), meas, &a) && corr.Corrected(0.0, meas, &b)) m.values(r, c) = a - b;
    }
  figs->push_back({"d-map", "The depth pattern D as millimetres of correction at 2 m, over the depth image.", m.file_stem + ".svg"});
  maps->push_back(m);
}

void ProjectionMaps(const JointResult& j, std::vector<HeatMap>* maps, std::vector<HtmlFigure>* figs) {
  for (const auto& p : j.projection) {
    if (!p.ok) continue;
    const Camera& cam = j.calib.cameras.at(p.camera);
    for (size_t k = 0; k < p.maps.size() && k < p.distances_mm.size(); ++k) {
      const std::string at = std::isfinite(p.distances_mm[k]) ? Fixed(p.distances_mm[k] / 1000, 0) + " m" : "infinity";
      HeatMap m;
      m.file_stem = "projection_" + p.camera + "_" + std::to_string(k);
      m.title = p.camera + ": 1-sigma projection uncertainty at " + at + " (worst direction)";
      m.cbar_label = "px";
      m.values = p.maps[k];
      m.step_px = p.map_step_px;
      m.width = cam.width, m.height = cam.height;
      m.contours = true;
      figs->push_back({"projection-" + p.camera + "-" + std::to_string(k),
                       p.camera + ": how far a point at " + at + " may project from where this calibration puts it (1 sigma, px).",
                       m.file_stem + ".svg"});
      maps->push_back(m);
    }
  }
}

void ResidualVectors(const JointResult& j, std::vector<VectorPlot>* plots, std::vector<HtmlFigure>* figs) {
  for (const auto& [cam, res] : j.corner_residuals) {
    if (res.empty() || !j.calib.cameras.count(cam)) continue;
    std::vector<double> len;
    for (const auto& r : res) len.push_back(r.second.norm());
    std::nth_element(len.begin(), len.begin() + len.size() * 99 / 100, len.end());
    const double p99 = std::max(1e-6, len[len.size() * 99 / 100]);
    VectorPlot v;
    v.file_stem = "residuals_" + cam;
    v.scale = 20.0 / p99;
    v.title = cam + " corner residuals, drawn " + Fixed(v.scale, 0) + "x (the 99th percentile, " + Fixed(p99, 2) + " px, as 20 px)";
    v.width = j.calib.cameras.at(cam).width, v.height = j.calib.cameras.at(cam).height;
    v.arrows = res;
    figs->push_back({"residuals-" + cam, cam + ": each corner's residual (observed minus predicted) at its pixel, magnified.", v.file_stem + ".svg"});
    plots->push_back(v);
  }
}

std::string Verdict(const JointResult& j) {
  const auto it = j.calib.provenance.find("verdict");
  const std::string verdict = it == j.calib.provenance.end() ? "no verdict recorded" : it->second;
  const bool passed = verdict.rfind("passed", 0) == 0;
  std::ostringstream o;
  o << "<section id=\"verdict\" class=\"" << (passed ? "passed" : "failed") << "\">\n<h2>Verdict: " << (passed ? "passed" : "not clean")
    << "</h2>\n<p>" << EscapeHtml(verdict) << "</p>\n<ul>\n";
  o << "<li>Exit status: 0; with <code>--strict</code> " << (passed ? "also 0" : "5 (after writing everything)") << ".</li>\n";
  o << "<li>Frames left out: " << (j.rejected.empty() ? "none" : "");
  for (size_t i = 0; i < j.rejected.size(); ++i)
    o << (i ? ", " : "") << EscapeHtml(j.rejected[i].stem + " (" + j.rejected[i].type + ")");
  o << ".</li>\n<li>Camera guard: " << (j.guard_tripped ? "<b>tripped</b>: the cameras are the depth stage's, from their corners" : "held")
    << ".</li>\n";
  o << "<li>Held or undetermined: " << (j.held.empty() ? "nothing" : "") << "</li>\n";
  if (!j.held.empty()) {
    o << "<ul>\n";
    for (const auto& h : j.held) o << "<li>" << EscapeHtml(h) << "</li>\n";
    o << "</ul>\n";
  }
  o << "</ul>\n";
  if (!j.warnings.empty()) {
    o << "<h3>Read before using it</h3>\n<ul>\n";
    for (const auto& w : j.warnings) o << "<li>" << EscapeHtml(w) << "</li>\n";
    o << "</ul>\n";
  }
  o << "</section>\n";
  return o.str();
}

// Staged against joint, one judge, the same frames: corrected depth per frame against distance, and
// per pair of cameras the corners carried from one to the other per frame; then the judge's verdicts.
void VersusPlots(const StagedAgainstJoint& v, std::vector<Plot>* plots, std::vector<HtmlFigure>* figs) {
  Plot d = Plot::SvgPoints("versus_depth", "corrected depth against the board or wall plane, per frame: staged and joint",
                           "mean depth of the frame [mm]", "RMS [mm]");
  std::map<std::string, Plot::Series> depth;  // by kind, staged before joint
  for (const auto& [who, r] : {std::make_pair(std::string("staged"), &v.staged), std::make_pair(std::string("joint"), &v.joint)})
    for (const DepthFrameCheck& f : r->depth) {
      Plot::Series& s = depth[f.kind + (who == "staged" ? " 0" : " 1")];
      s.label = who + ", " + f.kind + "s";
      s.x.push_back(f.z_mm), s.mean.push_back(f.rms_mm);
    }
  for (const auto& entry : depth) d.series.push_back(entry.second);
  if (!d.series.empty()) {
    figs->push_back({"versus-depth", "Both calibrations' corrected depth on the calibration's own frames, judged as rigcal check judges.",
                     d.file_stem + ".svg"});
    plots->push_back(d);
  }
  // Corners carried from one camera to another: one plot per pair, the stems both saw on the axis.
  std::map<std::string, std::map<std::string, std::pair<double, double>>> pairs;  // "from -> to" -> stem -> (staged, joint)
  for (const auto& [who, r] : {std::make_pair(0, &v.staged), std::make_pair(1, &v.joint)})
    for (const CornerTransfer& t : r->corners) {
      auto& cell = pairs[t.from + " -> " + t.to].emplace(t.stem, std::make_pair(NAN, NAN)).first->second;
      (who == 0 ? cell.first : cell.second) = t.rms_px;
    }
  int k = 0;
  for (const auto& [pair, stems] : pairs) {
    Plot p = Plot::SvgPoints("versus_corners_" + std::to_string(k++), "corners carried " + pair + ", per frame: staged and joint", "frame",
                             "RMS [px]");
    Plot::Series s{"staged", {}, {}, {}}, j{"joint", {}, {}, {}};
    for (const auto& [stem, rms] : stems) {
      if (!std::isfinite(rms.first) || !std::isfinite(rms.second)) continue;
      p.xticks.push_back(stem);
      s.x.push_back(p.xticks.size()), s.mean.push_back(rms.first);
      j.x.push_back(p.xticks.size()), j.mean.push_back(rms.second);
    }
    if (p.xticks.empty()) continue;
    p.series = {s, j};
    figs->push_back({"versus-corners-" + std::to_string(k), "Each frame's corners predicted " + pair +
                                                               " through each calibration, against those observed (rigcal check's judge).",
                     p.file_stem + ".svg"});
    plots->push_back(p);
  }
}

std::string VersusTable(const StagedAgainstJoint& v) {
  std::ostringstream o;
  o << "<h3>The judge's verdicts</h3>\n";
  for (const auto& [who, why] : {std::make_pair("staged", &v.staged_problem), std::make_pair("joint", &v.joint_problem)})
    if (!why->empty()) o << "<p>The " << who << " calibration could not be judged: " << EscapeHtml(*why) << "</p>\n";
  std::map<std::string, std::pair<const CheckVerdict*, const CheckVerdict*>> rows;
  for (const CheckVerdict& c : v.staged.verdicts) rows[c.group].first = &c;
  for (const CheckVerdict& c : v.joint.verdicts) rows[c.group].second = &c;
  if (rows.empty()) return o.str();
  o << "<table>\n<tr><th>group</th><th>staged: ratio (limit)</th><th>joint: ratio (limit)</th></tr>\n";
  auto cell = [](const CheckVerdict* c) {
    if (!c) return std::string("-");
    return Fixed(c->ratio, 3) + " (" + Fixed(c->limit, 3) + ")" + (c->consistent ? "" : " <b>inconsistent</b>");
  };
  for (const auto& [group, r] : rows) o << "<tr><td>" << EscapeHtml(group) << "</td><td>" << cell(r.first) << "</td><td>" << cell(r.second) << "</td></tr>\n";
  o << "</table>\n<p>Ratio: measured over what an exact calibration would show (1 when exact); both on the calibration's own "
       "frames, so neither is a held-out figure (rigcal check on other frames is).</p>\n";
  return o.str();
}

}  // namespace

StagedAgainstJoint JudgeStagedAndJoint(const CalibrationInput& in, const RigCalibration& staged, const RigCalibration& joint, int threads) {
  StagedAgainstJoint v;
  CheckOptions co;
  co.threads = threads;
  for (const auto& [calib, out, why] : {std::make_tuple(&staged, &v.staged, &v.staged_problem), std::make_tuple(&joint, &v.joint, &v.joint_problem)}) {
    try {
      *out = CheckCalibration(in, *calib, co);
    } catch (const Error& e) {
      *why = e.what();
    }
  }
  return v;
}

std::string JointHtmlReport(const JointResult& joint, const std::string& markdown, const std::string& scratch_dir, std::string* problems,
                            const StagedAgainstJoint* versus) {
  std::vector<Plot> plots;
  std::vector<HeatMap> maps;
  std::vector<VectorPlot> vectors;
  std::vector<HtmlFigure> figs;
  FramePlots(joint, &plots, &figs);
  ResidualDistributions(joint, &plots, &figs);
  DepthPlot(joint, &plots, &figs);
  DMap(joint, &maps, &figs);
  ProjectionMaps(joint, &maps, &figs);
  ResidualVectors(joint, &vectors, &figs);
  std::vector<HtmlFigure> versus_figs;
  if (versus) VersusPlots(*versus, &plots, &versus_figs);
  *problems = Join(Join(WritePlots(scratch_dir, plots), WriteHeatMaps(scratch_dir, maps)), WriteVectorPlots(scratch_dir, vectors));
  for (auto* list : {&figs, &versus_figs})
    for (HtmlFigure& f : *list) f.svg_file = (std::filesystem::path(scratch_dir) / f.svg_file).string();
  const std::string versus_html =
      versus ? "<section id=\"staged-against-joint\">\n<h2>Staged against joint</h2>\n" + FiguresHtml(versus_figs) + VersusTable(*versus) + "</section>\n"
             : std::string();
  const std::string title =
      "rigcal calibration report: " + (joint.calib.provenance.count("source") ? joint.calib.provenance.at("source") : std::string());
  return HtmlDocument(title, "<h1>rigcal calibration report</h1>\n" + Verdict(joint) + "<section id=\"plots\">\n<h2>Plots</h2>\n" +
                                 FiguresHtml(figs) + "</section>\n" + versus_html + "<section id=\"report\">\n" + MarkdownToHtml(markdown) +
                                 "</section>\n");
}

std::string WriteJointHtmlReport(const std::string& path, const JointResult& joint, const std::string& markdown,
                                 const StagedAgainstJoint* versus) {
  const std::string scratch = path + ".plots." + std::to_string(::getpid());
  std::string problems;
  std::string page;
  try {
    page = JointHtmlReport(joint, markdown, scratch, &problems, versus);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove_all(scratch, ec);
    throw;
  }
  std::error_code ec;
  std::filesystem::remove_all(scratch, ec);
  WriteFileAtomically(path, page);
  return problems;
}

}  // namespace rigcal
