#!/usr/bin/env bash
# One place that installs what rigcal needs and builds it (Release). README and .ci/run both call it.
# Idempotent: packages already present are not reinstalled; the build directory is reused.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake pkg-config
  libceres-dev libeigen3-dev libsuitesparse-dev
  libopencv-dev libopencv-contrib-dev opencv-doc
  libgoogle-glog-dev libgflags-dev
  libyaml-cpp-dev  # rigcal import: Kalibr's and ROS's YAML
  libgtest-dev googletest
  python3-opencv python3-yaml python3-camera-calibration-parsers bc time parallel
  gnuplot-nox
  clang libclang-rt-14-dev  # scripts/sanitize.sh: ASan/UBSan build and libFuzzer harnesses
  slurm-wlm munge  # a single-node Slurm for the study-shard test (scripts/slurm_local.sh)
)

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
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$BUILD_DIR" -j "$(nproc)"
