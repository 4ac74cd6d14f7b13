// Which log lines `rigcal calibrate` shows on the console and which it leaves to CALIB.log.
#include "tools/log_routing.h"

#include <filesystem>

#include <glog/logging.h>
#include <gtest/gtest.h>

#include "io/progress.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

TEST(LogRouting, ConsoleShowsProgressWarningsAndCommandsOnly) {
  EXPECT_TRUE(LogRouting::OnConsole(google::GLOG_INFO, kProgressSourceFile));
  EXPECT_TRUE(LogRouting::OnConsole(google::GLOG_INFO, "cmd_calibrate.cc"));
  EXPECT_TRUE(LogRouting::OnConsole(google::GLOG_WARNING, "calibrate.cc"));
  EXPECT_TRUE(LogRouting::OnConsole(google::GLOG_ERROR, "joint_problem.cc"));
  EXPECT_FALSE(LogRouting::OnConsole(google::GLOG_INFO, "calibrate.cc"));  // the solver's detail
  EXPECT_FALSE(LogRouting::OnConsole(google::GLOG_INFO, "calibration_input.cc"));
  // A study: its runs' warnings and progress are the log's, its own lines and errors the console's.
  const auto study = LogRouting::Console::kCommandOnly;
  EXPECT_TRUE(LogRouting::OnConsole(google::GLOG_INFO, "cmd_study.cc", study));
  EXPECT_TRUE(LogRouting::OnConsole(google::GLOG_ERROR, "calibrate.cc", study));
  EXPECT_FALSE(LogRouting::OnConsole(google::GLOG_WARNING, "calibrate.cc", study));
  EXPECT_FALSE(LogRouting::OnConsole(google::GLOG_INFO, kProgressSourceFile, study));
}

// Every line reaches the file, in order, whatever the console shows; after the routing ends, glog
// writes to the file no more.
TEST(LogRouting, EveryLineGoesToTheFile) {
  test::TempDir dir;
  const std::string path = dir / "c.yaml.log";
  {
    LogRouting routing(path);
    LOG(INFO) << "detail line 1";
    Progress("progress line 2");
    LOG(WARNING) << "warning line 3";
    routing.Commit();
  }
  LOG(INFO) << "after the routing";
  const std::string log = test::ReadText(path);
  const size_t a = log.find("detail line 1"), b = log.find("progress line 2"), c = log.find("warning line 3");
  ASSERT_NE(a, std::string::npos) << log;
  ASSERT_NE(b, std::string::npos) << log;
  ASSERT_NE(c, std::string::npos) << log;
  EXPECT_LT(a, b);
  EXPECT_LT(b, c);
  EXPECT_EQ(log.find("after the routing"), std::string::npos);
}

// A command that fails (no Commit) leaves no log behind, as it leaves no other output.
TEST(LogRouting, AFailedCommandLeavesNoLog) {
  test::TempDir dir;
  const std::string path = dir / "c.yaml.log";
  {
    LogRouting routing(path);
    LOG(INFO) << "a line";
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
}

TEST(LogRouting, AnUnwritableLogIsAnErrorNamingIt) {
  try {
    LogRouting routing("/nonexistent-dir/c.yaml.log");
    FAIL() << "no error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/c.yaml.log"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rigcal
