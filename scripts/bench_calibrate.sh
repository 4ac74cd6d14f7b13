#!/usr/bin/env bash
# Benchmark (prints figures; not a test). Run scripts/setup.sh --tests first (it builds the benchmarks). In one run:
#  1. `rigcal calibrate` on the default scenario (seed 1, corners cached): the whole command's wall
#     time and peak memory, and its parts from the report (setup, solve, covariance);
#  2. the joint at three sizes of depth data (depth step 4, 2, 1, D grid 16 px) and with a per-pixel D
#     (--d_cell_px 1 --depth_step_px 1): depth residuals, iterations, solve time, time per iteration
#     per depth residual (it should stay flat: the cost is linear), peak memory;
#  3. corners-only stereo calibration, rigcal's whole command against OpenCV's stereo calibration with
#     the intrinsics refined, side by side (build/bench_stereo): OpenCV's sample pinhole pairs
#     (opencv-doc) and a simulated fisheye set of 34 views x 2 cameras x 48 corners.
# usage: scripts/bench_calibrate.sh [--quick]   (--quick leaves out the per-pixel D and step 1 runs)
set -euo pipefail
cd "$(dirname "$0")/.."
quick=0
[ "${1:-}" = "--quick" ] && quick=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "machine: $(nproc) cores, $(awk '/MemTotal/ {printf "%.0f GiB", $2 / 1048576}' /proc/meminfo); load average $(cut -d' ' -f1-3 /proc/loadavg)"
build/rigcal simulate --scenario datasets/scenarios/default.yaml --seed 1 --out "$work/ds" >/dev/null 2>&1
build/rigcal detect "$work/ds" >/dev/null 2>&1

# Field of the report's timing line: "N iterations (...), setup S s, solve S s, covariance S s; N depth residuals, N D values".
field() { sed -E "s/$1/\\1/" <<<"$2"; }

echo
echo "== 1. rigcal calibrate, default scenario, whole command (best of 2)"
best=999999
for _ in 1 2; do
  /usr/bin/time -f "%e %M" -o "$work/t" build/rigcal calibrate "$work/ds" --out "$work/c.yaml" >/dev/null 2>&1
  read -r wall mem <"$work/t"
  if (( $(echo "$wall < $best" | bc -l) )); then best=$wall; bestmem=$mem; fi
done
line=$(grep -E "iterations \(" "$work/c.yaml.report.md")
printf "whole command %.2f s wall, peak %d MB; setup %s s, solve %s s (%s iterations), covariance %s s\n" "$best" "$((bestmem / 1024))" \
  "$(field '.*setup ([0-9.]+) s.*' "$line")" "$(field '.*solve ([0-9.]+) s.*' "$line")" "$(field '^([0-9]+) iterations.*' "$line")" \
  "$(field '.*covariance ([0-9.]+) s.*' "$line")"
build/rigcal compare "$work/c.yaml" "$work/ds/ground_truth.yaml" | grep -E "T_left_(ir|right)|shift|f\(Z\)" | head -6

echo
echo "== 2. joint size against time (covariance off)"
printf "%-26s %10s %9s %6s %10s %13s %16s %10s\n" "configuration" "depth res." "D values" "iters" "solve [s]" "s/iteration" "us/res./iter." "peak [MB]"
configs=("4 16" "2 16" "1 16" "1 1")
[ $quick = 1 ] && configs=("4 16" "2 16")
for cfg in "${configs[@]}"; do
  set -- $cfg
  /usr/bin/time -f "%e %M" -o "$work/t" build/rigcal calibrate "$work/ds" --out "$work/j.yaml" --depth_step_px "$1" --d_cell_px "$2" \
    --covariance=false >/dev/null 2>"$work/log"
  read -r wall mem <"$work/t"
  line=$(grep -E "iterations \(" "$work/j.yaml.report.md")
  it=$(field '^([0-9]+) iterations.*' "$line")
  solve=$(field '.*solve ([0-9.]+) s.*' "$line")
  res=$(field '.*; ([0-9]+) depth residuals.*' "$line")
  dv=$(field '.* ([0-9]+) D values.*' "$line")
  # Ceres' own time per iteration of the whole problem (median over both solves, iteration 0 left out).
  iter=$(grep -E "joint \((first|second) solve\): iteration [1-9]" "$work/log" | sed -E 's/.*\(([0-9.]+) s\)$/\1/' | sort -g |
    awk '{ v[NR] = $1 } END { print (NR ? v[int((NR + 1) / 2)] : 0) }')
  printf "%-26s %10s %9s %6s %10s %13.3f %16.3f %10d   (whole command %s s)\n" "step $1, D cell $2 px" "$res" "$dv" "$it" "$solve" \
    "$iter" "$(echo "$iter / $res * 1000000" | bc -l)" "$((mem / 1024))" "$wall"
done
echo "(s/iteration: Ceres' time per iteration, median over both solves; solve [s] also holds the preprocessing of"
echo " both solves and the rank test between them; peak memory is the whole process)"

echo
echo "== 3. corners-only stereo: rigcal calibrate (whole command) against OpenCV (intrinsics refined)"
data=/usr/share/doc/opencv-doc/examples/data
if [ -f "$data/left01.jpg" ]; then
  mkdir -p "$work/pairs/left" "$work/pairs/right"
  printf '%%YAML:1.0\n---\nboard: { type: chessboard, cols: 9, rows: 6, square_mm: 25. }\ncameras: { left: { model: pinhole }, right: { model: pinhole } }\n' \
    >"$work/pairs/dataset.yaml"
  for f in "$data"/left[0-9][0-9].jpg; do cp "$f" "$work/pairs/left/$(basename "$f" | sed 's/left//')"; done
  for f in "$data"/right[0-9][0-9].jpg; do cp "$f" "$work/pairs/right/$(basename "$f" | sed 's/right//')"; done
  build/rigcal detect "$work/pairs" >/dev/null 2>&1
  build/bench_stereo "$work/pairs" 5 2>/dev/null
else
  echo "opencv-doc is not installed ($data/left01.jpg missing): scripts/setup.sh --tests installs it"
fi
echo
build/rigcal simulate --scenario datasets/scenarios/fisheye-stereo-corners.yaml --seed 1 --out "$work/fsc" >/dev/null 2>&1
build/bench_stereo "$work/fsc" 5 2>/dev/null
