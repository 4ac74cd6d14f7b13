#!/usr/bin/env bash
# Sets up (packages, Release build) and runs the main job on the default data: simulates the
# default scenario (the paper's rig; generated, not shipped) into out/default unless it is there,
# calibrates it (detection, the fast start, the joint Ceres refinement, and the staged OpenCV
# procedure beside it for the report), and compares the
# result with the simulation's ground truth.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
mkdir -p out
if [ ! -f out/default/ground_truth.yaml ]; then
  rm -rf out/default
  build/rigcal simulate --scenario datasets/scenarios/default.yaml --seed 1 --out out/default
fi
build/rigcal calibrate out/default --out out/default-calibration.yaml --compare_staged
echo
echo "== errors against the ground truth (rigcal compare)"
build/rigcal compare out/default-calibration.yaml out/default/ground_truth.yaml
