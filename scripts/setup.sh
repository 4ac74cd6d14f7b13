#!/usr/bin/env bash
# One place that installs what rigcal needs and builds it (Release). README's two commands and
# .ci/run all call it.
#   scripts/setup.sh           # the main job: its packages, and only the rigcal program built
#   scripts/setup.sh --tests   # also what only the tests need (googletest, Python's OpenCV, clang for
#                              # the sanitizers, a one-node Slurm, GNU parallel, Chromium), and every target
# Idempotent: packages already present are not reinstalled; the build directory is reused.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake pkg-config
  libceres-dev libeigen3-dev libsuitesparse-dev
  libopencv-dev    # with libopencv-contrib-dev (Debian's dependency): cv::rgbd for bench_register
  libgoogle-glog-dev libgflags-dev
  libyaml-cpp-dev  # rigcal import: Kalibr's and ROS's YAML
  gnuplot-nox      # the report's and the studies' plots
)
TEST_PACKAGES=(
  libgtest-dev googletest
  opencv-doc             # OpenCV's own sample chessboards, read by the detection tests
  python3-opencv python3-yaml python3-camera-calibration-parsers bc time parallel
  clang libclang-rt-14-dev  # scripts/sanitize.sh: ASan/UBSan build and libFuzzer harnesses
  slurm-wlm munge  # a single-node Slurm for the study-shard test (scripts/slurm_local.sh)
  chromium chromium-driver python3-selenium  # CALIB.report.html rendered in a real browser
)
tests=0
[ "${1:-}" = --tests ] && tests=1
[ $tests = 1 ] && PACKAGES+=("${TEST_PACKAGES[@]}")

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

BUILD_DIR=${BUILD_DIR:-build}
if [ $tests = 1 ]; then
  cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DRIGCAL_TESTS=ON >/dev/null
  cmake --build "$BUILD_DIR" -j "$(nproc)"
else
  # A build configured for the tests before keeps them (turning them off would only reconfigure).
  tests_on=$(grep -s '^RIGCAL_TESTS:BOOL=' "$BUILD_DIR/CMakeCache.txt" | cut -d= -f2 || true)
  cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DRIGCAL_TESTS="${tests_on:-OFF}" >/dev/null
  echo "setup: building rigcal ($(nproc) jobs)"
  cmake --build "$BUILD_DIR" -j "$(nproc)" --target rigcal
fi
