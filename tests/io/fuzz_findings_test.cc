// Every input the fuzz harnesses ever found (tests/fuzz/corpus/<reader>/finding-*, added by hand
// from build-asan/fuzz-findings/) stays a regression test: its reader answers with rigcal::Error, not
// another exception or a crash. The Release suite runs it; scripts/sanitize.sh runs it under ASan too.
#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

#include "io/error.h"
#include "tests/fuzz/readers.h"
#include "tests/test_util.h"

namespace rigcal {
namespace {

TEST(FuzzFindings, EveryFindingIsARigcalError) {
  // Findings that once hung OpenCV's parser are abandoned after this long (io/yaml_util.h).
  ::setenv("RIGCAL_PARSE_DEADLINE_S", "1", 1);
  int findings = 0;
  for (const std::string& reader : fuzz::Readers()) {
    const std::filesystem::path dir = std::filesystem::path(RIGCAL_SOURCE_DIR) / "tests/fuzz/corpus" / reader;
    ASSERT_TRUE(std::filesystem::is_directory(dir)) << dir << ": the seed corpus is missing";
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
      if (e.path().filename().string().rfind("finding-", 0) != 0) continue;
      ++findings;
      test::TempDir tmp;
      const std::string file = tmp / "input.yaml";
      std::filesystem::copy_file(e.path(), file);
      try {
        fuzz::Read(reader, file);
        // Some findings become valid input after a fix elsewhere: reading them is fine too.
      } catch (const Error&) {
      } catch (const std::exception& x) {
        ADD_FAILURE() << e.path() << " (" << reader << "): " << x.what();
      }
    }
  }
  EXPECT_GE(findings, 5) << "the findings of 2026-12-17 are gone from the corpus";
}

}  // namespace
}  // namespace rigcal
