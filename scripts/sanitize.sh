#!/usr/bin/env bash
# The checked build (docs/robustness.md): everything built by clang with AddressSanitizer and
# UndefinedBehaviorSanitizer in build-asan/, the fast tests run under them, then each file reader's
# libFuzzer harness for FUZZ_SECONDS on a copy of its seed corpus (tests/fuzz/corpus/<reader>).
# .ci/run runs it after scripts/test.sh. A finding stops the script with the reader, the input
# (libFuzzer's crash-/timeout-/oom- file, copied to build-asan/fuzz-findings/) and its report.
#   scripts/sanitize.sh                 # tests + 20 s per reader
#   FUZZ_SECONDS=600 scripts/sanitize.sh --fuzz-only   # the longer run docs/robustness.md reports
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh --tests >/dev/null   # packages (clang and its sanitizer runtimes among them)
BUILD=${ASAN_BUILD_DIR:-build-asan}
FUZZ_SECONDS=${FUZZ_SECONDS:-20}
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
# An input on which OpenCV's parser loops is answered with an error after this long (io/yaml_util),
# well inside libFuzzer's -timeout.
export RIGCAL_PARSE_DEADLINE_S=${RIGCAL_PARSE_DEADLINE_S:-1}

CC=clang CXX=clang++ cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRIGCAL_SANITIZE=ON -DRIGCAL_FUZZ=ON >/dev/null
cmake --build "$BUILD" -j "$(nproc)"

if [ "${1:-}" != --fuzz-only ]; then
  # The fast tests: readers, models, the yardstick, the check, the CLI's bad input (the instrumented
  # rigcal binary). The whole joint runs are left to the Release suite (about 3x slower here).
  FAST='^(FuzzFindings|LogRouting|MarkdownHtml|Plot|Camera|FisheyeModel|PinholeModel|Rigid|DepthModel|DepthResidual|FitPlane|Plane|CalibrationFile|Dataset|YamlUtil|Detect|Detectors/DetectBoth|Rectification|Export|Import|Simulate|Compare|Check|InitialStart|Options|RegistrationOptionsTest|BadInput|Fuse|Sphere|Dcct|Ball|DisparityStart|RadiusCheck|SceneCheck\.(Names|Photometric|Limit|Sigma)|Cli\.(HelpAndUsageErrors|OutputsThatAreInputsAreRefused|CheckExitStatusSaysConsistentOrNot))\.?'
  ctest --test-dir "$BUILD" -R "$FAST" -j "$(nproc)" --output-on-failure --timeout 900
fi

findings=$BUILD/fuzz-findings
mkdir -p "$findings"
status=0
for reader in dataset corners calibration scenario study kalibr ros spheres; do
  work=$(mktemp -d)
  cp -r "tests/fuzz/corpus/$reader/." "$work/"
  log=$BUILD/fuzz_$reader.log
  if "$BUILD/tests/fuzz_$reader" "$work" -max_total_time="$FUZZ_SECONDS" -timeout=10 -rss_limit_mb=2048 \
       -max_len=65536 -artifact_prefix="$findings/$reader-" >"$log" 2>&1; then
    echo "fuzz $reader: $(grep -Eo 'Done [0-9]+ runs' "$log" | tail -1) in ${FUZZ_SECONDS} s, no finding"
  else
    echo "fuzz $reader: FINDING (input in $findings, report $log):"
    grep -E "ERROR|SUMMARY|terminate|what\(\)" "$log" | head -5
    status=1
  fi
  rm -rf "$work"
done
exit $status
