#include "solver/evaluate/study.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "io/csv.h"
#include "io/error.h"
#include "io/parallel.h"
#include "io/plot.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

TEST(Study, SettingsAreCheckedByName) {
  StudyRunConfig c;
  c.scenario = ReadScenario(test::ScenarioPath("default"));
  ApplyStudySetting("pixel_noise_px", "0.7", &c);
  EXPECT_DOUBLE_EQ(c.scenario.pixel_noise_px, 0.7);
  ApplyStudySetting("hold", "shift_v,W", &c);
  EXPECT_EQ(c.joint.hold, (std::set<std::string>{"shift_v", "W"}));
  ApplyStudySetting("loss", "huber", &c);
  EXPECT_EQ(c.joint.corner_loss.type, LossType::kHuber);
  EXPECT_EQ(c.joint.wall_depth_loss.type, LossType::kHuber);
  ApplyStudySetting("d_cell_px", "8", &c);
  EXPECT_EQ(c.joint.d_cell_px, 8);
  EXPECT_NE(test::ErrorOf([&] { ApplyStudySetting("pixel_noize_px", "1", &c); }).find("unknown setting 'pixel_noize_px'"), std::string::npos);
  EXPECT_NE(test::ErrorOf([&] { ApplyStudySetting("pixel_noise_px", "-1", &c); }).find("pixel_noise_px: -1 is outside"), std::string::npos);
  EXPECT_NE(test::ErrorOf([&] { ApplyStudySetting("pixel_noise_px", "lots", &c); }).find("is not a number"), std::string::npos);
  EXPECT_NE(test::ErrorOf([&] { ApplyStudySetting("method", "both", &c); }).find("not staged, joint or dcct"), std::string::npos);
  EXPECT_NE(test::ErrorOf([&] { ApplyStudySetting("board_frames", "12.5", &c); }).find("not a whole number"), std::string::npos);
  EXPECT_NE(test::ErrorOf([&] { ApplyStudySetting("hold", "nonsense", &c); }).find("unknown block to hold"), std::string::npos);
  EXPECT_NE(test::ErrorOf([&] { ApplyStudySetting("hemisphere_planes", "5", &c); }).find("not on a hemisphere"), std::string::npos);
}

TEST(Study, SpecErrorsNameTheFileAndKey) {
  test::TempDir dir;
  const std::string sc = test::ScenarioPath("kinect-comparison");
  auto spec = [&](const std::string& body) {
    test::WriteText(dir / "s.yaml", "%YAML:1.0\n---\n" + body);
    return test::ErrorOf([&] { StudyCombinations(ReadStudySpec(dir / "s.yaml")); });
  };
  EXPECT_NE(spec("scenario: " + sc + "\nsweeep: { method: [ staged ] }\n").find("sweeep"), std::string::npos);
  EXPECT_NE(spec("realizations: 3\n").find("scenario (the base scenario file) is required"), std::string::npos);
  EXPECT_NE(spec("scenario: " + sc + "\nrealizations: 0\n").find("realizations must be a whole number"), std::string::npos);
  EXPECT_NE(spec("scenario: " + sc + "\nset: { method: joint }\nsweep: { method: [ staged ] }\n").find("both set and swept"),
            std::string::npos);
  const std::string bad = spec("scenario: " + sc + "\nsweep: { pixel_noise_px: [ 0.1, -2 ] }\n");
  EXPECT_NE(bad.find("s.yaml"), std::string::npos) << bad;
  EXPECT_NE(bad.find("pixel_noise_px: -2 is outside"), std::string::npos) << bad;
  EXPECT_NE(spec("scenario: missing.yaml\n").find("missing.yaml"), std::string::npos);
  // The product of the sweep, first key slowest.
  test::WriteText(dir / "ok.yaml", "%YAML:1.0\n---\nscenario: " + sc +
                                       "\nsweep: { pixel_noise_px: [ 0.1, 0.5 ], method: [ staged, joint, staged ] }\n");
  const std::vector<Settings> combos = StudyCombinations(ReadStudySpec(dir / "ok.yaml"));
  ASSERT_EQ(combos.size(), 6u);
  EXPECT_EQ(combos[1], (Settings{{"pixel_noise_px", "0.1"}, {"method", "joint"}}));
  EXPECT_EQ(combos[3], (Settings{{"pixel_noise_px", "0.5"}, {"method", "staged"}}));
}

// A sweep that is not numeric (methods) gets one picture per key error with the combinations side by
// side: x = 1..n labelled by the combination, mean and 3 sigma of |error| (hand-computed here: |-1|,
// |3| give mean 2, sd sqrt(2); 0.5, 0.5 give 0.5, 0). A numeric axis keeps its line plots.
TEST(Study, PlotsOfMethodsSideBySide) {
  test::TempDir dir;
  const std::string sc = test::ScenarioPath("pinhole-stereo");
  test::WriteText(dir / "m.yaml", "%YAML:1.0\n---\nscenario: " + sc + "\nsweep: { method: [ staged, joint ] }\n");
  const StudySpec spec = ReadStudySpec(dir / "m.yaml");
  const std::vector<Settings> combos = StudyCombinations(spec);
  const std::vector<std::string> columns = StudyValueColumns(spec.scenario.rig);
  std::vector<StudyRecord> records;
  for (auto [c, v] : {std::pair<int, double>{0, -1.0}, {0, 3.0}, {1, 0.5}, {1, 0.5}}) {
    StudyRecord r;
    r.combination = c, r.ok = true, r.values["T_left_right_t_mm"] = v;
    records.push_back(r);
  }
  const std::vector<Plot> plots = StudyPlots(spec, combos, records, columns);
  const auto it = std::find_if(plots.begin(), plots.end(), [](const Plot& p) { return p.file_stem == "T_left_right_t_mm_by_combination"; });
  ASSERT_NE(it, plots.end());
  EXPECT_EQ(it->xticks, (std::vector<std::string>{"method staged", "method joint"}));
  ASSERT_EQ(it->series.size(), 1u);
  EXPECT_EQ(it->series[0].x, (std::vector<double>{1, 2}));
  EXPECT_NEAR(it->series[0].mean[0], 2.0, 1e-12);
  EXPECT_NEAR(it->series[0].three_sigma[0], 3 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(it->series[0].mean[1], 0.5, 1e-12);
  EXPECT_NEAR(it->series[0].three_sigma[1], 0.0, 1e-12);
  test::WriteText(dir / "n.yaml", "%YAML:1.0\n---\nscenario: " + sc + "\nsweep: { pixel_noise_px: [ 0.1, 0.5 ] }\n");
  const StudySpec numeric = ReadStudySpec(dir / "n.yaml");
  for (const Plot& p : StudyPlots(numeric, StudyCombinations(numeric), records, columns)) {
    EXPECT_TRUE(p.xticks.empty()) << p.file_stem;
    EXPECT_NE(p.file_stem.find("_vs_pixel_noise_px"), std::string::npos) << p.file_stem;
  }
}

// The joint covariance predicts the scatter of the errors over realizations (mrcal's check): on a
// pinhole stereo pair at observation level, 40 realizations.
TEST(Study, JointCovariancePredictsTheScatter) {
  test::TempDir dir;
  test::WriteText(dir / "s.yaml", "%YAML:1.0\n---\nscenario: " + test::ScenarioPath("pinhole-stereo") +
                                      "\nrealizations: 40\nseed: 9\nset: { method: joint, board_frames: 12 }\n");
  const StudySpec spec = ReadStudySpec(dir / "s.yaml");
  const std::vector<Settings> combos = StudyCombinations(spec);
  std::vector<StudyRecord> records(spec.realizations);
  ParallelFor(spec.realizations, [&](int r) {
    const StudyOutcome o = RunStudyRealization(spec, combos[0], r);
    records[r] = {0, r, o.ok, o.reason, o.seconds, o.iterations, o.values};
  });
  for (const auto& r : records) ASSERT_TRUE(r.ok) << r.reason;
  const std::vector<EfficiencyRow> eff = StudyEfficiency(records, 0, StudyValueColumns(spec.scenario.rig));
  ASSERT_EQ(eff.size(), 14u) << "8 intrinsics and 6 pose components";
  std::vector<double> ratios;
  for (const auto& e : eff) {
    EXPECT_EQ(e.n, 40);
    // Each ratio is uncertain by about 11% (1/sqrt(2n)); [0.6, 1.6] is more than 3.5 of those.
    EXPECT_GT(e.ratio, 0.6) << e.parameter;
    EXPECT_LT(e.ratio, 1.6) << e.parameter;
    ratios.push_back(e.ratio);
  }
  std::sort(ratios.begin(), ratios.end());
  const double median = 0.5 * (ratios[6] + ratios[7]);
  std::cout << "efficiency ratios: median " << median << ", from " << ratios.front() << " to " << ratios.back() << "\n";
  EXPECT_GT(median, 0.8);
  EXPECT_LT(median, 1.25);
}

// The command: CSV rows, failures recorded with their reason, summary and plots, resume without
// recomputation (also after a cut-off last line).
TEST(Study, CommandRecordsFailuresAndResumes) {
  test::TempDir dir;
  test::WriteText(dir / "s.yaml", "%YAML:1.0\n---\nname: small\nscenario: " + test::ScenarioPath("kinect-comparison") +
                                      "\nrealizations: 2\nseed: 4\n"
                                      "set: { hemisphere_planes: 6, depth_step_px: 8, max_iterations: 15 }\n"
                                      "sweep: { hemisphere_viewpoints: [ 1, 3 ], method: [ staged, joint ] }\n");
  const std::string cmd = test::RigcalBinary() + " study --spec " + (dir / "s.yaml") + " --out " + (dir / "out");
  auto r = test::Run(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  CsvTable t = ReadCsv(dir / "out/results.csv");
  ASSERT_EQ(t.rows.size(), 8u);
  const auto col = [&](const std::string& name) {
    return static_cast<size_t>(std::find(t.header.begin(), t.header.end(), name) - t.header.begin());
  };
  int failed = 0, ok = 0;
  std::map<std::string, std::map<std::string, std::pair<double, double>>> err;  // method -> realization -> (t, |fx|)
  std::map<std::string, double> sigma_fx;  // the joint's reported sigma of ir fx, per realization
  for (const auto& row : t.rows) {
    if (row[col("hemisphere_viewpoints")] == "1") {
      // 6 planes seen from one viewpoint: at most 2 boards seen whole, fewer than the 4 views calibration needs.
      EXPECT_EQ(row[col("status")], "failed");
      EXPECT_NE(row[col("reason")].find("usable views"), std::string::npos) << row[col("reason")];
      ++failed;
    } else {
      ASSERT_EQ(row[col("status")], "ok") << row[col("reason")];
      EXPECT_TRUE(std::isfinite(std::stod(row[col("T_left_ir_t_mm")])));
      err[row[col("method")]][row[col("realization")]] = {std::stod(row[col("T_left_ir_t_mm")]), std::abs(std::stod(row[col("ir_fx")]))};
      if (row[col("method")] == "joint") sigma_fx[row[col("realization")]] = std::stod(row[col("sigma_ir_fx")]);
      EXPECT_EQ(row[col("sigma_ir_fx")].empty(), row[col("method")] == "staged");
      ++ok;
    }
  }
  EXPECT_EQ(failed, 4);
  EXPECT_EQ(ok, 4);
  // Same realization, same data: the joint refinement improves on its staged start.
  for (const auto& [real, j] : err["joint"]) {
    std::cout << "realization " << real << ": T_left_ir error joint " << j.first << " mm (staged " << err["staged"][real].first
              << "), |ir fx error| joint " << j.second << " px (staged " << err["staged"][real].second << ")\n";
    EXPECT_LT(j.first, err["staged"][real].first) << "realization " << real;
    EXPECT_LT(j.second, err["staged"][real].second) << "realization " << real;
    // And within about twice the measured errors (seed 4: 16.7 and 19.4 mm, 0.25 and 0.19 px with D held
    // flat and its mean free without walls, 0.13 and 0.11 px when D was held at zero, the truth's value;
    // 6 planes from 3 viewpoints without IR images is little data), and within 3 of the reported sigmas
    // (6.5 and 9.5 px: the free mean trades with the depth camera's focal length at one distance).
    std::cout << "  reported sigma of ir fx " << sigma_fx[real] << " px\n";
    EXPECT_LT(j.first, 40.0) << "realization " << real;
    EXPECT_LT(j.second, 0.6) << "realization " << real;
    EXPECT_LT(j.second, 3 * sigma_fx[real]) << "realization " << real;
  }
  EXPECT_NE(r.output.find("failed: "), std::string::npos) << "failures are reported as they happen";
  const std::string summary = test::ReadText(dir / "out/summary.md");
  EXPECT_NE(summary.find("second paper's Table 1"), std::string::npos);
  EXPECT_NE(summary.find("| hemisphere_viewpoints 3, method joint | 2/2 |"), std::string::npos) << summary;
  EXPECT_NE(summary.find("| hemisphere_viewpoints 1, method joint | 0/2 |"), std::string::npos) << summary;
  EXPECT_NE(summary.find("x left (pinhole calibrate): only"), std::string::npos) << "failure reasons are counted in the summary";
  // The plot is a picture with something drawn in it.
  const cv::Mat plot = cv::imread(dir / "out/plots/T_left_ir_t_mm_vs_hemisphere_viewpoints.png", cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(plot.empty());
  cv::Scalar plot_mean, plot_std;
  cv::meanStdDev(plot, plot_mean, plot_std);
  EXPECT_GT(plot_std[0], 5.0) << "a blank plot";

  // Resume: nothing to do, the file stays as it was.
  const std::string before = test::ReadText(dir / "out/results.csv");
  r = test::Run(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("8 already in"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("0 to run"), std::string::npos) << r.output;
  EXPECT_EQ(test::ReadText(dir / "out/results.csv"), before);
  // An interrupted write: the cut-off row is dropped and only that run is repeated.
  test::WriteText(dir / "out/results.csv", before.substr(0, before.size() - 20));
  r = test::Run(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("7 already in"), std::string::npos) << r.output;
  t = ReadCsv(dir / "out/results.csv");
  EXPECT_EQ(t.rows.size(), 8u);
  EXPECT_FALSE(t.dropped_partial_line);
  // Another spec into the same folder is refused.
  test::WriteText(dir / "other.yaml", "%YAML:1.0\n---\nscenario: " + test::ScenarioPath("kinect-comparison") +
                                          "\nsweep: { pixel_noise_px: [ 0.1 ] }\n");
  r = test::Run(test::RigcalBinary() + " study --spec " + (dir / "other.yaml") + " --out " + (dir / "out"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("was written for a different study"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace rigcal
