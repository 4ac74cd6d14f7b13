#!/usr/bin/env bash
# Sets up (packages, Release build) and runs the main job on the default data.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
build/rigcal help
