// The rigcal program end to end: help, usage errors, and calibrate writing everything it promises.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>

#include <unistd.h>

#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "io/calibration_file.h"
#include "io/capture_format.h"
#include "io/csv.h"
#include "io/export_format.h"
#include "io/import_format.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

std::string Bin() { return test::RigcalBinary(); }

// The number that follows `label` after the first `anchor` of `text` (NaN when there is none).
double NumberAfter(const std::string& text, const std::string& anchor, const std::string& label) {
  const size_t a = text.find(anchor);
  if (a == std::string::npos) return NAN;
  const size_t l = text.find(label, a + anchor.size());
  if (l == std::string::npos) return NAN;
  return std::strtod(text.c_str() + l + label.size(), nullptr);
}

TEST(Cli, HelpAndUsageErrors) {
  auto r = test::Run(Bin() + " help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* c : {"calibrate", "compare", "detect", "info", "show", "simulate", "staged"})
    EXPECT_NE(r.output.find(std::string("  ") + c), std::string::npos) << c;
  r = test::Run(Bin() + " calibrate --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("--d_cell_px"), std::string::npos);
  EXPECT_NE(r.output.find("default 0.1)"), std::string::npos) << r.output;
  EXPECT_EQ(test::Run(Bin() + " frobnicate").exit_code, 2);
  EXPECT_EQ(test::Run(Bin() + " calibrate some/dir").exit_code, 2);  // no --out
  r = test::Run(Bin() + " calibrate some/dir --out x.yaml --corner_loss tukey");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("none, huber or cauchy"), std::string::npos) << r.output;
  r = test::Run(Bin() + " info some/dir --seed 3");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--seed is not a flag of this command"), std::string::npos) << r.output;
}

// The --format flag's text is written by hand beside the registries: each registered format must be
// in it (it once left out herrera and iai_kinect2 for import).
TEST(Cli, FormatFlagNamesEveryRegisteredFormat) {
  const auto r = test::Run(Bin() + " import --help");
  ASSERT_EQ(r.exit_code, 0);
  const size_t flag = r.output.find("file format:");
  ASSERT_NE(flag, std::string::npos) << r.output;
  const std::string text = r.output.substr(flag, r.output.find('\n', flag) - flag);
  auto part = [&](const std::string& verb) {
    const size_t a = text.find(verb + " ");
    return a == std::string::npos ? std::string() : text.substr(a, text.find(';', a) - a);
  };
  for (const auto& [verb, names] : {std::make_pair(std::string("export"), ExportFormatNames()),
                                    std::make_pair(std::string("import"), ImportFormatNames()),
                                    std::make_pair(std::string("convert"), CaptureFormatNames())}) {
    ASSERT_FALSE(names.empty()) << verb;
    for (const auto& n : names) EXPECT_NE(part(verb).find(n), std::string::npos) << verb << " " << n << " in: " << text;
  }
}

TEST(Cli, CalibrateWritesCalibrationReportAndPictures) {
  test::TempDir dir;
  const std::string scenario = std::string(RIGCAL_SOURCE_DIR) + "/datasets/scenarios/default.yaml";
  auto r = test::Run(Bin() + " simulate --scenario " + scenario + " --level observations --seed 5 --out " + (dir / "ds"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string calib = dir / "c.yaml";
  r = test::Run(Bin() + " calibrate " + (dir / "ds") + " --out " + calib + " --depth_step_px 4");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The console has the stages and the summary; Ceres' iterations are in the log beside the file.
  EXPECT_NE(r.output.find("joint (second solve): Ceres Solver Report"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("the whole log: " + calib + ".log"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("iteration 0"), std::string::npos) << r.output;
  EXPECT_NE(test::ReadText(calib + ".log").find("(second solve): iteration 0"), std::string::npos);
  // The pictures are in the one HTML page (drawn and checked in a browser by ReportHtml.*), none
  // beside it.
  const std::string html = test::ReadText(calib + ".report.html");
  int svgs = 0;
  for (size_t p = html.find("<svg"); p != std::string::npos; p = html.find("<svg", p + 1)) ++svgs;
  EXPECT_GE(svgs, 10);
  EXPECT_NE(html.find("id=\"verdict\""), std::string::npos);
  for (const char* suffix : {".D.png", ".residuals_left.png", ".frames.png"}) EXPECT_FALSE(std::filesystem::exists(calib + suffix)) << suffix;
  const RigCalibration c = ReadCalibration(calib);
  const RigCalibration truth = ReadCalibration(dir / "ds/ground_truth.yaml");
  ASSERT_EQ(c.cameras.size(), 3u);
  ASSERT_TRUE(c.T_left_ir && c.T_left_right && c.depth);
  // The answer itself, against the truth (measured, seed 5: |dfx| left 0.003 right 0.05 ir 0.12 px,
  // |dc| up to 0.84 px; T_left_right 0.15 mm, T_left_ir 0.34 mm; shift_u 0.04 px), with sigmas of
  // 0.33-0.68 px that must be neither absent nor inflated.
  for (const char* cam : {"left", "right", "ir"}) {
    ASSERT_TRUE(c.uncertainty.count(cam)) << cam;
    const Uncertainty& u = c.uncertainty.at(cam);
    for (int i = 0; i < 4; ++i) {
      EXPECT_LT(std::abs(c.cameras.at(cam).params[i] - truth.cameras.at(cam).params[i]), 2.0) << cam << " " << i;
      EXPECT_GT(u.stddev.at(i), 0.1) << cam << " " << i;
      EXPECT_LT(u.stddev.at(i), 1.5) << cam << " " << i;
    }
  }
  const double t_ir = (c.T_left_ir->topRightCorner<3, 1>() - truth.T_left_ir->topRightCorner<3, 1>()).norm();
  const double t_right = (c.T_left_right->topRightCorner<3, 1>() - truth.T_left_right->topRightCorner<3, 1>()).norm();
  EXPECT_LT(t_ir, 1.0);
  EXPECT_LT(t_right, 0.5);
  EXPECT_LT(std::abs(c.depth->shift_u_px - truth.depth->shift_u_px), 0.4);
  const std::string report = test::ReadText(calib + ".report.md");
  // The default start is the fast one: the report says the staged procedure did not run.
  for (const char* s : {"linear solver:", "Estimated noise", "| joint | fisheye", "staged OpenCV procedure was not run"})
    EXPECT_NE(report.find(s), std::string::npos) << s;
  EXPECT_EQ(report.find("| staged | fisheye"), std::string::npos) << "staged rows without a staged run";
  // compare prints the translation errors computed here from the two files' matrices.
  r = test::Run(Bin() + " compare " + calib + " " + (dir / "ds/ground_truth.yaml"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NEAR(NumberAfter(r.output, "T_left_ir: rotation", "translation "), t_ir, 1e-4) << r.output;
  EXPECT_NEAR(NumberAfter(r.output, "T_left_right: rotation", "translation "), t_right, 1e-4) << r.output;
  // show prints the file's values with their sigmas.
  r = test::Run(Bin() + " show " + calib);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NEAR(NumberAfter(r.output, "ir: pinhole", "fx "), c.cameras.at("ir").fx(), 1e-4) << r.output;
  EXPECT_NEAR(NumberAfter(r.output, "ir: pinhole", "+- "), c.uncertainty.at("ir").stddev[0], 1e-3) << r.output;
  EXPECT_NEAR(NumberAfter(r.output, "shift [px]:", "u "), c.depth->shift_u_px, 1e-4) << r.output;
}

// --compare_staged puts the staged procedure's rows and report beside the joint's; --start staged
// starts from it; an unknown start is a usage error naming the flag.
// rigcal fuse with the true calibration on a simulated image-level capture: every output per stem,
// of its type and size; every pixel the registered sensor depth covers has a fused value (coverage
// is the union); on the board (stereo has texture there, the sensor depth) both are used and few
// pixels disagree. A folder without right/ is refused by name, an image of another size is named
// and skipped. (The fusion rule against known disparities: tests/solver/apply/fuse_test.cc.)
TEST(Cli, FuseWritesEveryMapAndCoversTheUnion) {
  test::TempDir dir;
  const std::string scenario = std::string(RIGCAL_SOURCE_DIR) + "/datasets/scenarios/pinhole-rgbd.yaml";
  auto r = test::Run(Bin() + " simulate --scenario " + scenario + " --level image --seed 4 --out " + (dir / "ds"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Two board frames that have depth, and one whose right image is of another size.
  const std::string f = dir / "f";
  std::vector<std::string> stems;
  for (const auto& e : std::filesystem::directory_iterator(dir / "ds/depth"))
    if (stems.size() < 2 && std::filesystem::exists(dir / ("ds/right/" + e.path().stem().string() + ".png"))) stems.push_back(e.path().stem().string());
  ASSERT_EQ(stems.size(), 2u);
  for (const char* sub : {"left", "right", "depth"}) std::filesystem::create_directories(f + "/" + sub);
  for (const std::string& s : stems)
    for (const char* sub : {"left", "right", "depth"})
      std::filesystem::copy_file(dir / ("ds/" + std::string(sub) + "/" + s + ".png"), f + "/" + sub + "/" + s + ".png");
  for (const char* sub : {"left", "depth"}) std::filesystem::copy_file(f + "/" + sub + "/" + stems[0] + ".png", f + "/" + sub + "/odd.png");
  cv::imwrite(f + "/right/odd.png", cv::Mat1b(100, 100, uchar(0)));
  const std::string calib = dir / "ds/ground_truth.yaml", out = dir / "out";
  r = test::Run(Bin() + " fuse " + calib + " " + f + " --out " + out);
  EXPECT_EQ(r.exit_code, 1) << r.output;  // one frame failed
  EXPECT_NE(r.output.find("odd.png"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("fused 2 of 3 frames"), std::string::npos) << r.output;
  // Frames are reported in their stems' order, whichever worker finished first (io/ordered_stream.h).
  const std::string first = std::min(stems[0], stems[1]), second = std::max(stems[0], stems[1]);
  ASSERT_NE(r.output.find(second + ": sensor noise"), std::string::npos) << r.output;
  EXPECT_LT(r.output.find(first + ": sensor noise"), r.output.find(second + ": sensor noise")) << r.output;
  // The scene check over the two frames that fused, its summary printed and its table written.
  EXPECT_NE(r.output.find("scene check over 2 frames"), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(out + "/scene_check.md"));
  r = test::Run(Bin() + " register " + calib + " " + f + "/depth/" + stems[0] + ".png --out " + (dir / "reg"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const cv::Mat registered = cv::imread(dir / ("reg/depth/" + stems[0] + ".png"), cv::IMREAD_UNCHANGED);
  const cv::Mat depth = cv::imread(out + "/fused_depth/" + stems[0] + ".png", cv::IMREAD_UNCHANGED),
                disp = cv::imread(out + "/fused_disparity/" + stems[0] + ".png", cv::IMREAD_UNCHANGED),
                sigma = cv::imread(out + "/sigma/" + stems[0] + ".png", cv::IMREAD_UNCHANGED),
                source = cv::imread(out + "/source/" + stems[0] + ".png", cv::IMREAD_UNCHANGED),
                picture = cv::imread(out + "/side_by_side/" + stems[0] + ".png", cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(depth.empty() || disp.empty() || sigma.empty() || source.empty() || picture.empty() || registered.empty());
  EXPECT_EQ(depth.type(), CV_16UC1);
  EXPECT_EQ(disp.type(), CV_16UC1);
  EXPECT_EQ(sigma.type(), CV_16UC1);
  EXPECT_EQ(source.type(), CV_8UC1);
  EXPECT_EQ(depth.size(), registered.size());
  EXPECT_EQ(picture.cols, 5 * depth.cols);
  int sensor = 0, uncovered = 0, both = 0, flagged = 0;
  for (int y = 0; y < depth.rows; ++y)
    for (int x = 0; x < depth.cols; ++x) {
      const int src = source.at<uint8_t>(y, x);
      ASSERT_LE(src, 4);
      EXPECT_EQ(src == 0, depth.at<uint16_t>(y, x) == 0) << x << "," << y;
      EXPECT_EQ(depth.at<uint16_t>(y, x) == 0, disp.at<uint16_t>(y, x) == 0) << x << "," << y;
      if (registered.at<uint16_t>(y, x) > 0) ++sensor, uncovered += src == 0;
      both += src == 3, flagged += src == 4;
    }
  std::cout << "fuse " << stems[0] << ": sensor " << sensor << " px, both " << both << ", flagged " << flagged << "\n";
  EXPECT_EQ(uncovered, 0) << "pixels with sensor depth and no fused value";
  EXPECT_GT(both, 0.01 * depth.total()) << "stereo and sensor agree nowhere";
  EXPECT_LT(flagged, both) << "they disagree more often than they agree";
  r = test::Run(Bin() + " fuse " + calib + " " + (dir / "ds/wall") + " --out " + (dir / "o2"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("has no folder left/"), std::string::npos) << r.output;
}

// A dataset of sphere frames (docs/spheres.md): `calibrate --method dcct` and the default (the
// refinement from DCCT's start), each written whole with its report; the refinement with sigmas and
// within them of the truth's translation. DCCT on a board dataset is refused, nothing written.
TEST(Cli, CalibratesASphereDatasetWithDcctOrTheRefinement) {
  test::TempDir dir;
  const std::string rc = test::RigcalBinary();
  auto r = test::Run(rc + " simulate --scenario " + test::ScenarioPath("dcct-spheres") + " --seed 3 --out " + (dir / "ds"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("64 sphere frames"), std::string::npos) << r.output;
  const RigCalibration truth = ReadCalibration(dir / "ds/ground_truth.yaml");
  auto t_err = [&](const RigCalibration& c) {
    return (c.T_left_ir->topRightCorner<3, 1>() - truth.T_left_ir->topRightCorner<3, 1>()).norm();
  };
  r = test::Run(rc + " calibrate " + (dir / "ds") + " --out " + (dir / "dcct.yaml") + " --method dcct");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "dcct.yaml.report.md"));
  const RigCalibration d = ReadCalibration(dir / "dcct.yaml");
  EXPECT_EQ(d.provenance.at("method"), "dcct");
  EXPECT_LT(t_err(d), 2.0);
  r = test::Run(rc + " calibrate " + (dir / "ds") + " --out " + (dir / "refined.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const RigCalibration j = ReadCalibration(dir / "refined.yaml");
  ASSERT_TRUE(j.uncertainty.count("T_left_ir"));
  const auto& u = j.uncertainty.at("T_left_ir");
  const double sigma_t = std::sqrt(u.stddev[0] * u.stddev[0] + u.stddev[1] * u.stddev[1] + u.stddev[2] * u.stddev[2]);
  EXPECT_GT(sigma_t, 0.05);
  EXPECT_LT(t_err(j), 3.5 * sigma_t);
  EXPECT_NE(test::ReadText(dir / "refined.yaml.report.md").find("ball radius: the depth alone measures"), std::string::npos);
  // A ball declared 6 mm larger than it is: a warning, the report's first line, and --strict's exit 5
  // after the files are written.
  std::string spec = test::ReadText(dir / "ds/dataset.yaml");
  const size_t at = spec.find("radius_mm:");
  ASSERT_NE(at, std::string::npos) << spec;
  spec.replace(at, spec.find('\n', at) - at, "radius_mm: 126.");
  test::WriteText(dir / "ds/dataset.yaml", spec);
  r = test::Run(rc + " calibrate " + (dir / "ds") + " --out " + (dir / "wrong.yaml") + " --strict");
  EXPECT_EQ(r.exit_code, 5) << r.output;
  EXPECT_NE(r.output.find("INCONSISTENT"), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "wrong.yaml"));
  const std::string report = test::ReadText(dir / "wrong.yaml.report.md");
  EXPECT_LT(report.find("INCONSISTENT"), report.find("sphere frames used")) << report;
  r = test::Run(rc + " simulate --scenario " + test::ScenarioPath("kinect-comparison") + " --seed 1 --out " + (dir / "boards"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::Run(rc + " calibrate " + (dir / "boards") + " --out " + (dir / "no.yaml") + " --method dcct");
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("DCCT needs a sphere target"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "no.yaml"));
}

TEST(Cli, CalibrateStartsAndStagedComparison) {
  test::TempDir dir;
  const std::string scenario = std::string(RIGCAL_SOURCE_DIR) + "/datasets/scenarios/pinhole-rgbd.yaml";
  auto r = test::Run(Bin() + " simulate --scenario " + scenario + " --seed 3 --out " + (dir / "ds"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string calib = dir / "c.yaml";
  r = test::Run(Bin() + " calibrate " + (dir / "ds") + " --out " + calib + " --compare_staged --covariance=false");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::string report = test::ReadText(calib + ".report.md");
  for (const char* s : {"| staged | pinhole", "| joint | pinhole", "# rigcal staged calibration"})
    EXPECT_NE(report.find(s), std::string::npos) << s;
  const RigCalibration fast = ReadCalibration(calib);
  r = test::Run(Bin() + " calibrate " + (dir / "ds") + " --out " + calib + " --start staged --covariance=false");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const RigCalibration staged = ReadCalibration(calib);
  // Both starts reach the same minimum: the joint's answer does not depend on where it began.
  EXPECT_NEAR(fast.cameras.at("ir").fx(), staged.cameras.at("ir").fx(), 0.05);
  EXPECT_NEAR(fast.cameras.at("left").cx(), staged.cameras.at("left").cx(), 0.05);
  EXPECT_NEAR(fast.depth->shift_u_px, staged.depth->shift_u_px, 0.01);
  r = test::Run(Bin() + " calibrate " + (dir / "ds") + " --out " + calib + " --start nowhere");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--start must be fast or staged"), std::string::npos) << r.output;
}

// A study split into 3 shards run by GNU parallel and merged gives the rows of the same study run in
// one process (2 runs at a time): every text field equal, every number to 2e-8 of itself, two units of
// its 9th printed digit (docs/studies.md, "Shards": OpenCV's calibration of identical corners differs
// in its last bits with the heap's layout; measured spread over 9 repeats 3.9e-9), `seconds` aside.
// A missing shard makes the merge name the missing runs and exit 3; a shard of another spec is refused.
// The small study of the shard tests: 6 runs of a pinhole pair, a few seconds each.
std::string WriteSmallStudySpec(const test::TempDir& dir) {
  test::WriteText(dir / "small.yaml", "%YAML:1.0\n---\nname: small\nscenario: " + test::ScenarioPath("pinhole-stereo") +
                                          "\nrealizations: 3\nseed: 4\nset: { method: joint }\nsweep:\n   pixel_noise_px: [ 0.3, 1.0 ]\n");
  return dir / "small.yaml";
}

// Merged shards hold the one-process rows: every text field equal, every number within 2e-8 of itself
// (docs/studies.md, "Shards": OpenCV's last bits depend on the heap layout), the run time aside.
void ExpectSameRows(const std::string& one_csv, const std::string& merged_csv) {
  const CsvTable a = ReadCsv(one_csv), b = ReadCsv(merged_csv);
  ASSERT_EQ(a.header, b.header);
  ASSERT_EQ(a.rows.size(), 6u);
  ASSERT_EQ(b.rows.size(), 6u);
  auto key = [](const std::vector<std::string>& row) { return row[1] + "/" + row[0]; };
  std::map<std::string, std::vector<std::string>> one;
  for (const auto& row : a.rows) one[key(row)] = row;
  for (const auto& row : b.rows) {
    ASSERT_TRUE(one.count(key(row))) << key(row);
    const auto& want = one.at(key(row));
    for (size_t c = 0; c < row.size(); ++c) {
      const std::string& h = a.header[c];
      if (h == "seconds") continue;
      char* end = nullptr;
      const double x = std::strtod(want[c].c_str(), &end);
      if (!want[c].empty() && *end == '\0' && std::isfinite(x))
        EXPECT_NEAR(std::stod(row[c]), x, 2e-8 * std::abs(x)) << key(row) << " " << h;
      else
        EXPECT_EQ(row[c], want[c]) << key(row) << " " << h;
    }
  }
}

TEST(Cli, StudyShardsByGnuParallelMergeToTheOneProcessResult) {
  test::TempDir dir;
  const std::string spec = WriteSmallStudySpec(dir);
  auto r = test::Run(Bin() + " study --spec " + spec + " --out " + (dir / "one"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::Run("parallel --version");
  ASSERT_EQ(r.exit_code, 0) << "GNU parallel is missing (scripts/setup.sh --tests installs it)";
  r = test::Run("parallel -j 2 " + Bin() + " study --spec " + spec + " --out " + (dir / "sharded") + " --threads 1 --shard {}/3 ::: 1 2 3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::Run(Bin() + " study --spec " + spec + " --out " + (dir / "sharded") + " --merge");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("merged 3 shard files of 3"), std::string::npos) << r.output;
  ExpectSameRows(dir / "one/results.csv", dir / "sharded/results.csv");
  // A missing shard: named, exit status 3.
  std::filesystem::remove(dir / "sharded/shard-2-of-3.csv");
  std::filesystem::remove(dir / "sharded/shard-2-of-3.spec.yaml");
  r = test::Run(Bin() + " study --spec " + spec + " --out " + (dir / "sharded") + " --merge");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("is in no shard"), std::string::npos) << r.output;
  // A shard of another spec: refused.
  test::WriteText(dir / "sharded/shard-1-of-3.spec.yaml", "%YAML:1.0\n---\nname: other\n");
  r = test::Run(Bin() + " study --spec " + spec + " --out " + (dir / "sharded") + " --merge");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("was made from another spec"), std::string::npos) << r.output;
  r = test::Run(Bin() + " study --spec " + spec + " --out " + (dir / "x") + " --shard 4/3");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--shard must be K/N"), std::string::npos) << r.output;
}

// The job-array path for real, as docs/studies.md shows it: a single-node Slurm on this machine
// (scripts/slurm_local.sh), the shipped batch script as a 3-task array, the merge as a job that
// depends on the array. Slurm not installed is a broken machine (scripts/setup.sh --tests installs it) and
// fails; Slurm installed but unable to start its daemons here is skipped with the daemon's reason.
TEST(Cli, StudyShardsAsSlurmJobArrayMergeToTheOneProcessResult) {
  test::TempDir dir;
  const std::string spec = WriteSmallStudySpec(dir);
  const std::string src = RIGCAL_SOURCE_DIR;
  auto r = test::Run(Bin() + " study --spec " + spec + " --out " + (dir / "one"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // munge's socket path must stay short: the cluster lives in a folder of its own under /tmp.
  const std::string cluster = "/tmp/rigcal-slurm-" + std::to_string(::getpid());
  struct StopCluster {
    std::string script, dir;
    ~StopCluster() {
      test::Run(script + " stop " + dir);
      std::filesystem::remove_all(dir);
    }
  } stop{src + "/scripts/slurm_local.sh", cluster};
  r = test::Run(stop.script + " start " + cluster);
  ASSERT_NE(r.exit_code, 2) << r.output;
  if (r.exit_code != 0) GTEST_SKIP() << "Slurm is installed but could not start here: " << r.output;
  const std::string env = "SLURM_CONF=" + cluster + "/slurm.conf RIGCAL=" + Bin() + " ";
  r = test::Run("cd " + src + " && " + env + "sbatch --parsable --array=1-3 --cpus-per-task=1 --output=" +
                (dir / "task-%a.log") + " scripts/slurm_study.sh " + spec + " " + (dir / "sharded"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string job = r.output.substr(0, r.output.find_first_of("\n;"));
  ASSERT_FALSE(job.empty());
  // The merge waits for the array (afterok); a failed array cancels it (--kill-on-invalid-dep). Both
  // jobs are waited for by polling the queue (sbatch --wait polls with a growing interval: 30 s more).
  r = test::Run(env + "sbatch --parsable --kill-on-invalid-dep=yes --dependency=afterok:" + job + " --output=" + (dir / "merge.log") +
                " --wrap '" + Bin() + " study --spec " + spec + " --out " + (dir / "sharded") + " --merge'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string merge = r.output.substr(0, r.output.find_first_of("\n;"));
  r = test::Run("for i in $(seq 2000); do [ -z \"$(" + env + "squeue -h -j " + job + "," + merge +
                ")\" ] && exit 0; sleep 0.2; done; exit 1");
  std::string logs;
  for (const char* f : {"task-1.log", "task-2.log", "task-3.log", "merge.log"})
    if (std::filesystem::exists(dir / f)) logs += std::string("\n== ") + f + "\n" + test::ReadText(dir / f);
  ASSERT_EQ(r.exit_code, 0) << r.output << logs;
  EXPECT_NE(logs.find("merged 3 shard files of 3"), std::string::npos) << logs;
  for (int k = 1; k <= 3; ++k)
    EXPECT_TRUE(std::filesystem::exists(dir / ("sharded/shard-" + std::to_string(k) + "-of-3.csv"))) << k;
  ExpectSameRows(dir / "one/results.csv", dir / "sharded/results.csv");
}

// A calibration made elsewhere as the start: the true rig of a simulated dataset, put off by 3 px in
// left fx and 5 mm in T_left_ir and stripped of its depth model, goes out as Kalibr's camchain and
// comes back by rigcal import; calibrate --initial must reach the minimum the fast start reaches (the
// same joint problem: equal to 1e-3 px and 1e-3 mm), far from the start it was given.
TEST(Cli, CalibrateFromAnImportedCalibration) {
  test::TempDir dir;
  auto r = test::Run(Bin() + " simulate --scenario " + test::ScenarioPath("default") + " --level observations --seed 5 --out " + (dir / "ds"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  RigCalibration start = ReadCalibration(dir / "ds/ground_truth.yaml");
  start.cameras.at("left").params[0] += 3;
  (*start.T_left_ir)(0, 3) += 5;
  start.depth.reset();
  WriteCalibration(dir / "start.yaml", start);
  r = test::Run(Bin() + " export " + (dir / "start.yaml") + " --format kalibr --out " + (dir / "kalibr"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::Run(Bin() + " import " + (dir / "kalibr/camchain.yaml") + " --format kalibr --out " + (dir / "imported.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::Run(Bin() + " calibrate " + (dir / "ds") + " --initial " + (dir / "imported.yaml") + " --out " + (dir / "c.yaml") + " --depth_step_px 4");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("calibrate: start from"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("has no depth model"), std::string::npos) << r.output;
  r = test::Run(Bin() + " calibrate " + (dir / "ds") + " --out " + (dir / "f.yaml") + " --depth_step_px 4");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const RigCalibration a = ReadCalibration(dir / "c.yaml"), b = ReadCalibration(dir / "f.yaml");
  for (const auto& [name, cam] : b.cameras)
    for (size_t i = 0; i < 4; ++i) EXPECT_NEAR(a.cameras.at(name).params[i], cam.params[i], 1e-3) << name << " " << i;
  EXPECT_GT(std::abs(a.cameras.at("left").fx() - start.cameras.at("left").fx()), 2.0) << "left fx stayed at the start";
  EXPECT_LT((a.T_left_ir->block<3, 1>(0, 3) - b.T_left_ir->block<3, 1>(0, 3)).norm(), 1e-3);
  EXPECT_LT((a.T_left_right->block<3, 1>(0, 3) - b.T_left_right->block<3, 1>(0, 3)).norm(), 1e-3);
  ASSERT_TRUE(a.depth && b.depth);
  EXPECT_NEAR(a.depth->shift_u_px, b.depth->shift_u_px, 1e-3);
  // A start of another rig is refused by name.
  start.cameras.at("left").width = 640;
  WriteCalibration(dir / "other.yaml", start);
  r = test::Run(Bin() + " calibrate " + (dir / "ds") + " --initial " + (dir / "other.yaml") + " --out " + (dir / "o.yaml"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("other.yaml: left is 640x800 px"), std::string::npos) << r.output;
}

// rigcal check's exit status is for scripts: 0 consistent, 4 inconsistent, 1 an error; --out writes
// the report and the per-frame plot. The true rig of one simulated capture judged on another.
TEST(Cli, CheckExitStatusSaysConsistentOrNot) {
  test::TempDir dir;
  auto r = test::Run(Bin() + " simulate --scenario " + test::ScenarioPath("default") + " --level observations --seed 8 --out " + (dir / "ds"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::Run(Bin() + " check " + (dir / "ds/ground_truth.yaml") + " " + (dir / "ds") + " --out " + (dir / "chk"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("**consistent**"), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "chk/check.md"));
  EXPECT_NE(test::ReadText(dir / "chk/check_frames.svg").find("</svg>"), std::string::npos);
  // The depth frames' table: a row per depth frame, the same figures as check.md's Depth table
  // (frame, kind, pixels, Z, raw mean, raw RMS, mean, RMS), drawn in depth_vs_distance.svg.
  const CsvTable t = ReadCsv(dir / "chk/depth_frames.csv");
  ASSERT_GE(t.rows.size(), 5u);
  const std::string md = test::ReadText(dir / "chk/check.md");
  for (const auto& row : t.rows) {
    const size_t at = md.find("| " + row[0] + " | " + row[1] + " |");
    ASSERT_NE(at, std::string::npos) << row[0];
    std::vector<std::string> cells;
    std::stringstream line(md.substr(at + 1, md.find('\n', at) - at - 1));
    for (std::string c; std::getline(line, c, '|');) cells.push_back(c);
    ASSERT_GE(cells.size(), 8u) << row[0];
    EXPECT_NEAR(std::stod(cells[3]), std::stod(row[3]), 1e-3) << row[0] << " Z";
    EXPECT_NEAR(std::stod(cells[7]), std::stod(row[7]), 1e-3) << row[0] << " RMS";
  }
  EXPECT_NE(test::ReadText(dir / "chk/depth_vs_distance.svg").find("</svg>"), std::string::npos);
  RigCalibration off = ReadCalibration(dir / "ds/ground_truth.yaml");
  (*off.T_left_ir)(0, 3) += 2;
  WriteCalibration(dir / "off.yaml", off);
  r = test::Run(Bin() + " check " + (dir / "off.yaml") + " " + (dir / "ds"));
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("INCONSISTENT"), std::string::npos) << r.output;
  r = test::Run(Bin() + " check " + (dir / "missing.yaml") + " " + (dir / "ds"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("missing.yaml"), std::string::npos) << r.output;
}

// Outputs never destroy inputs: an --out or --report that is a file of the dataset (or the calibration
// itself), or a correct-depth folder that is the maps' own folder, is an error naming it, and the input
// is unchanged.
TEST(Cli, OutputsThatAreInputsAreRefused) {
  test::TempDir dir;
  const std::string scenario = std::string(RIGCAL_SOURCE_DIR) + "/datasets/scenarios/pinhole-rgbd.yaml";
  auto r = test::Run(Bin() + " simulate --scenario " + scenario + " --seed 2 --out " + (dir / "ds"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string yaml = test::ReadText(dir / "ds/dataset.yaml"), corners = test::ReadText(dir / "ds/corners.yaml");
  for (const std::string& cmd : {std::string(" calibrate "), std::string(" staged ")}) {
    r = test::Run(Bin() + cmd + (dir / "ds") + " --out " + (dir / "ds/dataset.yaml"));
    EXPECT_NE(r.exit_code, 0) << cmd;
    EXPECT_NE(r.output.find("is an input of this command"), std::string::npos) << cmd << r.output;
    r = test::Run(Bin() + cmd + (dir / "ds") + " --out " + (dir / "c.yaml") + " --report " + (dir / "ds/corners.yaml"));
    EXPECT_NE(r.exit_code, 0) << cmd;
    r = test::Run(Bin() + cmd + (dir / "ds") + " --out " + (dir / "c.yaml") + " --report " + (dir / "c.yaml"));
    EXPECT_NE(r.exit_code, 0) << cmd << ": the report onto the calibration";
  }
  EXPECT_EQ(test::ReadText(dir / "ds/dataset.yaml"), yaml);
  EXPECT_EQ(test::ReadText(dir / "ds/corners.yaml"), corners);
  const std::string depth = dir / "ds/depth";
  const std::string first = std::filesystem::directory_iterator(depth)->path().string();
  const std::string before = test::ReadText(first);
  r = test::Run(Bin() + " correct-depth " + (dir / "ds/ground_truth.yaml") + " " + first + " --out " + depth);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("is an input of this command"), std::string::npos) << r.output;
  EXPECT_EQ(test::ReadText(first), before) << "the depth map was replaced";
}

}  // namespace
}  // namespace rigcal
