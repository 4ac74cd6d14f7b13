// The rigcal program end to end: help, usage errors, and calibrate writing everything it promises.
#include <filesystem>

#include <gtest/gtest.h>

#include "io/calibration_file.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

std::string Bin() { return test::RigcalBinary(); }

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

TEST(Cli, CalibrateWritesCalibrationReportAndPictures) {
  test::TempDir dir;
  const std::string scenario = std::string(RIGCAL_SOURCE_DIR) + "/datasets/scenarios/default.yaml";
  auto r = test::Run(Bin() + " simulate --scenario " + scenario + " --level observations --seed 5 --out " + (dir / "ds"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string calib = dir / "c.yaml";
  r = test::Run(Bin() + " calibrate " + (dir / "ds") + " --out " + calib + " --depth_step_px 4");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* suffix : {"", ".report.md", ".D.png", ".residuals_left.png", ".residuals_right.png", ".residuals_ir.png", ".frames.png"})
    EXPECT_TRUE(std::filesystem::exists(calib + suffix)) << suffix;
  const RigCalibration c = ReadCalibration(calib);
  EXPECT_EQ(c.cameras.size(), 3u);
  EXPECT_TRUE(c.uncertainty.count("left"));
  const std::string report = test::ReadText(calib + ".report.md");
  // The default start is the fast one: the report says the staged procedure did not run.
  for (const char* s : {"linear solver:", "Estimated noise", "| joint | fisheye", "staged OpenCV procedure was not run"})
    EXPECT_NE(report.find(s), std::string::npos) << s;
  EXPECT_EQ(report.find("| staged | fisheye"), std::string::npos) << "staged rows without a staged run";
  r = test::Run(Bin() + " compare " + calib + " " + (dir / "ds/ground_truth.yaml"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("T_left_ir: rotation"), std::string::npos) << r.output;
  r = test::Run(Bin() + " show " + calib);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("+-"), std::string::npos) << "uncertainties shown";
}

// --compare_staged puts the staged procedure's rows and report beside the joint's; --start staged
// starts from it; an unknown start is a usage error naming the flag.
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

}  // namespace
}  // namespace rigcal
