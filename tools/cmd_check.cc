// rigcal check CALIB DATASET: a calibration judged on captures it was not made from, without refitting
// it (solver/evaluate/check.h, docs/check.md). Exit status 0 consistent, 4 inconsistent, 1 error.
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include <gflags/gflags.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <glog/logging.h>

#include "io/atomic_file.h"
#include "io/calibration_file.h"
#include "io/calibration_input.h"
#include "io/dataset.h"
#include "io/csv.h"
#include "io/error.h"
#include "io/plot.h"
#include "io/rectification.h"
#include "solver/apply/apply.h"
#include "solver/evaluate/check.h"
#include "tools/command.h"

DEFINE_double(tolerance, 0.05, "check: a group is inconsistent when its pooled measured / predicted ratio exceeds 1 + max(tolerance, 4 standard errors)");
DECLARE_string(out);
DECLARE_string(report);
DECLARE_string(detector);
DECLARE_bool(redetect);
DECLARE_int32(threads);
DECLARE_int32(depth_step_px);

namespace rigcal {
namespace {

constexpr int kInconsistent = 4;

// Each frame's measured / predicted ratio per group, the stems on the axis, frames beyond 3 times
// their prediction a series of their own (DIR/check_frames.svg).
std::string WriteFramePlot(const std::string& dir, const CheckResult& r) {
  std::map<std::string, std::map<std::string, double>> ratios;
  for (const auto& t : r.corners) ratios["corners " + t.from + "->" + t.to][t.stem] = t.rms_px / t.predicted_px;
  for (const auto& d : r.depth)
    ratios["depth " + d.kind + (d.kind == "board" ? " |mean|" : " RMS")][d.stem] = (d.kind == "board" ? std::abs(d.mean_mm) : d.rms_mm) / d.predicted_mm;
  std::set<std::string> stems;
  for (const auto& [type, by_stem] : ratios)
    for (const auto& [stem, v] : by_stem) stems.insert(stem);
  if (stems.empty()) return "";
  Plot p = Plot::SvgPoints("check_frames", "per frame: measured / predicted (1: as good as the noise allows)", "frame",
                           "ratio");
  p.xticks.assign(stems.begin(), stems.end());
  Plot::Series far{"beyond 3", {}, {}, {}};
  for (const auto& [type, by_stem] : ratios) {
    Plot::Series s{type, {}, {}, {}};
    for (const auto& [stem, v] : by_stem) {
      const double x = std::distance(stems.begin(), stems.find(stem)) + 1;
      s.x.push_back(x), s.mean.push_back(v);
      if (v > 3) far.x.push_back(x), far.mean.push_back(v);
    }
    p.series.push_back(s);
  }
  if (!far.x.empty()) p.series.push_back(far);
  return WritePlots(dir, {p});
}

// Every depth frame's figures, one row each (DIR/depth_frames.csv: what the picture below draws, for
// plotting several calibrations together, as scripts/real_data_figures.sh does).
void WriteDepthTable(const std::string& path, const CheckResult& r) {
  std::string text = CsvLine({"stem", "kind", "points", "z_mm", "raw_mean_mm", "raw_rms_mm", "mean_mm", "rms_mm", "noise_mm", "predicted_mm", "calibration_mm"});
  auto num = [](double v) {
    std::ostringstream o;
    o << std::setprecision(7) << v;
    return o.str();
  };
  for (const auto& d : r.depth)
    text += CsvLine({d.stem, d.kind, std::to_string(d.points), num(d.z_mm), num(d.raw_mean_mm), num(d.raw_rms_mm), num(d.mean_mm),
                     num(d.rms_mm), num(d.noise_mm), num(d.predicted_mm), num(d.calibration_mm)});
  WriteFileAtomically(path, text);
}

// DIR/depth_vs_distance.svg (DepthAgainstDistancePlot).
std::string WriteDepthPlot(const std::string& dir, const CheckResult& r) {
  const Plot p = DepthAgainstDistancePlot(
      r.depth, "depth error per frame against distance (boards: against the colour corners' plane; walls: about their plane)");
  return p.series.empty() ? "" : WritePlots(dir, {p});
}

// Edges of the corrected depth registered into the rectified left view, drawn red over that view:
// where depth and colour disagree, the board's outline in depth sits off its outline in the image.
// An edge is a registered pixel whose right or lower neighbour is missing or more than 2% away.
cv::Mat3b EdgeOverlay(const cv::Mat& rectified_grey, const cv::Mat1f& registered) {
  cv::Mat3b out;
  cv::cvtColor(rectified_grey, out, cv::COLOR_GRAY2BGR);
  for (int v = 0; v + 1 < registered.rows; ++v)
    for (int u = 0; u + 1 < registered.cols; ++u) {
      const float z = registered(v, u);
      if (!(z > 0)) continue;
      const float r = registered(v, u + 1), d = registered(v + 1, u);
      if (!(r > 0) || !(d > 0) || std::abs(r - z) > 0.02f * z || std::abs(d - z) > 0.02f * z) out(v, u) = cv::Vec3b(0, 0, 255);
    }
  return out;
}

// One picture per board frame with a left image and a depth map (DIR/overlay/<stem>.png). Needs the
// stereo pair (the rectified view) and the depth model; returns how many were written, or why none.
std::string WriteOverlays(const Dataset& ds, const RigCalibration& calib, const std::string& dir) {
  if (!calib.Has("right") || !calib.depth || !calib.Has("ir")) return "no overlay pictures: they need the stereo pair and the depth model";
  const SensorFrames* left = ds.Sensor("left");
  const SensorFrames* depth = ds.Sensor("depth");
  if (!left || !depth) return "no overlay pictures: the dataset has no left images or no depth maps";
  const Rectification rect = ComputeRectification(calib);
  const DepthRegistration reg(calib, rect);
  cv::Mat map1, map2;
  RectificationMaps(calib.cameras.at("left"), rect.R1, rect.P1, rect.size, &map1, &map2);
  std::filesystem::create_directories(dir + "/overlay");
  int written = 0;
  for (const auto& [stem, file] : depth->files) {
    if (!left->files.count(stem)) continue;
    const cv::Mat grey = cv::imread(left->files.at(stem), cv::IMREAD_GRAYSCALE);
    const cv::Mat raw = cv::imread(file, cv::IMREAD_UNCHANGED);
    if (grey.empty() || raw.empty() || raw.type() != CV_16UC1) {
      LOG(WARNING) << "check: no overlay for " << stem << " (" << (grey.empty() ? left->files.at(stem) : file) << " unreadable)";
      continue;
    }
    cv::Mat rectified;
    cv::remap(grey, rectified, map1, map2, cv::INTER_LINEAR);
    WriteImageAtomically(dir + "/overlay/" + stem + ".png", EdgeOverlay(rectified, reg.Register(raw)));
    ++written;
  }
  return std::to_string(written) + " overlay pictures in " + dir + "/overlay (depth edges red on the rectified left view)";
}

int RunCheck(const std::vector<std::string>& args) {
  if (args.size() != 2) return UsageError("check", "expects a CALIBRATION file and a DATASET folder");
  if (!(FLAGS_tolerance >= 0 && FLAGS_tolerance < 100)) return UsageError("check", "--tolerance must be in [0, 100)");
  if (FLAGS_depth_step_px < 1 || FLAGS_depth_step_px > 64) return UsageError("check", "--depth_step_px must be 1-64");
  const RigCalibration calib = ReadCalibration(args[0]);
  InputOptions io;
  io.threads = FLAGS_threads;
  io.use_corner_cache = !FLAGS_redetect;
  if (!ParseDetector(FLAGS_detector, &io.detect.detector)) return UsageError("check", "--detector must be sb or classic");
  const Dataset ds = LoadDataset(args[1]);
  const std::string report = !FLAGS_report.empty() ? FLAGS_report : (FLAGS_out.empty() ? "" : FLAGS_out + "/check.md");
  if (!report.empty()) {
    std::vector<std::string> inputs = DatasetFiles(ds);
    inputs.push_back(args[0]);
    RefuseToOverwrite(report, inputs);
    if (!FLAGS_report.empty()) CheckOutputFile(report);
  }
  const CalibrationInput in = InputFromDataset(ds, io);
  for (const auto& p : in.problems) LOG(WARNING) << p;
  for (const auto& n : in.notes) LOG(INFO) << n;
  CheckOptions o;
  o.tolerance = FLAGS_tolerance;
  o.depth_step_px = FLAGS_depth_step_px;
  o.threads = FLAGS_threads;
  const CheckResult r = CheckCalibration(in, calib, o);
  const std::string text = CheckReport(r, args[0], args[1]);
  std::cout << text;
  if (!FLAGS_out.empty()) {
    std::filesystem::create_directories(FLAGS_out);
    const std::string frames_problem = WriteFramePlot(FLAGS_out, r);
    std::cout << "\nwrote " << FLAGS_out << "/check_frames.svg" << (frames_problem.empty() ? "" : " (" + frames_problem + ")");
    if (!r.depth.empty()) {
      WriteDepthTable(FLAGS_out + "/depth_frames.csv", r);
      const std::string problem = WriteDepthPlot(FLAGS_out, r);
      std::cout << ", " << FLAGS_out << "/depth_frames.csv" << (problem.empty() ? ", " + FLAGS_out + "/depth_vs_distance.svg" : " (" + problem + ")");
    }
    std::cout << "; " << WriteOverlays(ds, calib, FLAGS_out);
  }
  if (!report.empty()) {
    WriteFileAtomically(report, text);
    std::cout << (FLAGS_out.empty() ? "\nwrote " : ", ") << report;
  }
  std::cout << "\n" << (r.Consistent() ? "consistent" : "INCONSISTENT") << "\n";
  CommitCornerCache(in);  // the detection is cached only now that the command has succeeded
  return r.Consistent() ? 0 : kInconsistent;
}

const CommandRegistrar kRegister({"check", "judge a calibration on captures it was not made from (exit 4: inconsistent)",
                                  "usage: rigcal check CALIBRATION DATASET [--out DIR] [--report FILE]\n\n"
                                  "Without refitting anything: each board pose from one camera alone, its corners predicted in\n"
                                  "the other cameras through the calibration; depth against the board planes and about wall\n"
                                  "planes, raw and corrected; each against what the data say the noise is. A verdict per group;\n"
                                  "exit status 0 consistent, 4 inconsistent, 1 error. --out DIR writes check.md, a plot of\n"
                                  "the per-frame ratios (check_frames.svg), and the depth frames' figures (depth_frames.csv)\n"
                                  "with depth error against distance (depth_vs_distance.svg). docs/check.md.",
                                  {"tolerance", "out", "report", "detector", "redetect", "threads", "depth_step_px"}, RunCheck});

}  // namespace
}  // namespace rigcal
