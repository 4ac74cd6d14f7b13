#!/usr/bin/env bash
# Benchmark: time, peak memory and size on disk of generating the default dataset (image level).
# Usage: scripts/bench_simulate.sh [SCENARIO]   (run scripts/setup.sh --tests first)
set -euo pipefail
cd "$(dirname "$0")/.."
scenario=${1:-datasets/scenarios/default.yaml}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
/usr/bin/time -f "generation: %e s wall, %U s user, peak memory %M KB" \
  build/rigcal simulate --scenario "$scenario" --seed 1 --out "$out/ds" 2>&1 | grep -v "^I20"
echo "size on disk: $(du -sh "$out/ds" | cut -f1) ($(find "$out/ds" -type f | wc -l) files)"
