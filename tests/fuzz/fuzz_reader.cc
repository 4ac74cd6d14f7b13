// libFuzzer harness for one file reader (docs/robustness.md, "Sanitizers and fuzzing"): each input
// is written to a file and read by the reader RIGCAL_FUZZ_TARGET names (tests/fuzz/readers.h).
// rigcal::Error is the answer to bad input; anything else (another exception, a crash, a sanitizer
// report, a timeout, memory beyond the limit) is a finding, and libFuzzer writes the input that
// caused it. Built by scripts/sanitize.sh.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include <glog/logging.h>

#include "io/error.h"
#include "tests/fuzz/readers.h"

namespace {

const std::string& InputFile() {
  static const std::string file = [] {
    const std::string d = "/tmp/rigcal-fuzz-" + std::to_string(::getpid());
    std::filesystem::create_directories(d);
    return d + "/input.yaml";
  }();
  return file;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  FLAGS_minloglevel = 3;  // readers log skipped entries; the fuzzer's output is for findings
  google::InitGoogleLogging("fuzz");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  {
    std::ofstream f(InputFile(), std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    rigcal::fuzz::Read(RIGCAL_FUZZ_TARGET, InputFile());
  } catch (const rigcal::Error&) {
    // the expected answer to bad input
  }
  return 0;
}
