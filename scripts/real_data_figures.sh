#!/usr/bin/env bash
# The pictures of docs/real-data.md, from ../shared/data (run scripts/setup.sh first):
# kinect-v1-xw1120 calibrated by rigcal from its even frames, and the calibration its author published
# (Herrera et al.'s toolbox, all frames), both judged by `rigcal check` on the odd frames; per frame,
# the depth's RMS against the plane of the board's colour corners, against the frame's distance.
#   scripts/real_data_figures.sh [WORKDIR]   # writes docs/img/xw1120-depth-vs-distance.svg
set -euo pipefail
cd "$(dirname "$0")/.."
data=${RIGCAL_SHARED_DATA:-../shared/data}/kinect-v1-xw1120
[ -d "$data" ] || { echo "real_data_figures: $data is missing" >&2; exit 1; }
work=${1:-$(mktemp -d)}
mkdir -p "$work"
R=build/rigcal
board=(--format herrera --cols 10 --rows 7 --square_mm 40)
[ -d "$work/even" ] || $R convert "$data" "${board[@]}" --stems 0000,0002,0004,0006,0008,0010,0012,0014 --out "$work/even" >/dev/null
[ -d "$work/odd" ] || $R convert "$data" "${board[@]}" --stems 0001,0003,0005,0007,0009,0011,0013 --walls=false --out "$work/odd" >/dev/null
[ -f "$work/rigcal.yaml" ] || $R calibrate "$work/even" --out "$work/rigcal.yaml" >/dev/null
[ -f "$work/published.yaml" ] || $R import "$data" --format herrera --out "$work/published.yaml" >/dev/null
for c in rigcal published; do
  rm -rf "$work/check-$c"
  $R check "$work/$c.yaml" "$work/odd" --out "$work/check-$c" >/dev/null || true  # exit 4 is a verdict, not a failure
  test -f "$work/check-$c/depth_frames.csv"
done
out=docs/img/xw1120-depth-vs-distance.svg
gnuplot <<GP
set terminal svg size 900,560 dynamic noenhanced font 'sans,13'
set output '$out.tmp'
set datafile separator ','
set key autotitle columnhead
set title 'kinect-v1-xw1120, odd frames: depth against the colour corners plane'
set xlabel 'mean depth of the frame [mm]'
set ylabel 'RMS [mm]'
set grid
set yrange [0:*]
set key top left
plot '$work/check-rigcal/depth_frames.csv' using 4:8 with points pt 7 ps 1.3 title 'rigcal (even frames), corrected', \
     '$work/check-published/depth_frames.csv' using 4:8 with points pt 5 ps 1.3 title 'published (all frames), corrected', \
     '$work/check-rigcal/depth_frames.csv' using 4:6 with points pt 6 ps 1.3 title 'rigcal, raw (no D)', \
     '$work/check-published/depth_frames.csv' using 4:6 with points pt 4 ps 1.3 title 'published, raw (no D)'
GP
mv "$out.tmp" "$out"
echo "wrote $out (work in $work)"
