#!/usr/bin/env bash
# Benchmark: time and peak memory of the staged procedure and of the joint refinement on the default
# scenario, Ceres iterations, and time per iteration at three sizes of depth data (depth step 4, 2, 1
# with a 16 px D grid), plus the full per-pixel D. Prints figures; not a test. Run scripts/setup.sh first.
set -euo pipefail
cd "$(dirname "$0")/.."
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
build/rigcal simulate --scenario datasets/scenarios/default.yaml --seed 1 --out "$work/ds" >/dev/null 2>&1
build/rigcal detect "$work/ds" >/dev/null 2>&1
echo "machine: $(nproc) cores"
/usr/bin/time -f "staged: %e s wall, peak memory %M KB" build/rigcal staged "$work/ds" --out "$work/staged.yaml" 2>&1 >/dev/null | grep -v "^[IW]20"
printf "%-28s %10s %10s %8s %10s %12s %10s\n" "joint configuration" "depth res." "D values" "iters" "solve [s]" "s/iteration" "peak [MB]"
for cfg in "4 16" "2 16" "1 16" "1 1"; do
  set -- $cfg
  /usr/bin/time -f "%M" -o "$work/mem" build/rigcal calibrate "$work/ds" --out "$work/j.yaml" --depth_step_px "$1" --d_cell_px "$2" --covariance=false >/dev/null 2>&1
  line=$(grep -E "iterations, setup" "$work/j.yaml.report.md")
  it=$(echo "$line" | sed -E 's/^([0-9]+) iterations.*/\1/')
  solve=$(echo "$line" | sed -E 's/.*solve ([0-9.]+) s.*/\1/')
  res=$(echo "$line" | sed -E 's/.*; ([0-9]+) depth residuals.*/\1/')
  dv=$(echo "$line" | sed -E 's/.* ([0-9]+) D values.*/\1/')
  printf "%-28s %10s %10s %8s %10s %12.2f %10d\n" "step $1, D cell $2 px" "$res" "$dv" "$it" "$solve" "$(echo "$solve / $it" | bc -l)" "$(( $(cat "$work/mem") / 1024 ))"
done
echo "(peak memory of rigcal calibrate: detection cache, staged and joint in one process)"
