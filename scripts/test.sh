#!/usr/bin/env bash
# Sets up (packages, Release build) and runs the whole test suite through ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh --tests
cd "${BUILD_DIR:-build}"
ctest --output-on-failure -j "$(nproc)"
