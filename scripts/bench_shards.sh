#!/usr/bin/env bash
# Wall time of one small study run in one process and as 1, 2 and 4 shards, by GNU parallel and as a
# Slurm job array on a single-node Slurm of this machine (scripts/slurm_local.sh). Prints figures; not
# a test. docs/studies.md, "Shards", has its output.
#   scripts/bench_shards.sh [SPEC]     (default: the 6-run study of the shard tests)
set -euo pipefail
cd "$(dirname "$0")/.."
rigcal=$PWD/build/rigcal
work=$(mktemp -d /tmp/rigcal-bench-shards-XXXX)
cluster=/tmp/rigcal-slurm-bench-$$
trap 'scripts/slurm_local.sh stop "$cluster"; rm -rf "$work" "$cluster"' EXIT

spec=${1:-}
if [ -z "$spec" ]; then
  spec=$work/small.yaml
  cat >"$spec" <<EOF
%YAML:1.0
---
name: small
scenario: $PWD/datasets/scenarios/pinhole-stereo.yaml
realizations: 3
seed: 4
set: { method: joint }
sweep:
   pixel_noise_px: [ 0.3, 1.0 ]
EOF
fi
runs=$("$rigcal" study --spec "$spec" --out "$work/list" --list_runs | grep -c '^ *[0-9]')
echo "study: $spec ($runs runs), $(nproc) cores"

seconds() { local t0; t0=$(date +%s.%N); "$@" >/dev/null 2>&1 || { echo nan; return; }; echo "$(date +%s.%N) - $t0" | bc; }
printf '%-34s %10s\n' "how" "wall [s]"
printf '%-34s %10.1f\n' "one process (--threads $(nproc))" "$(seconds "$rigcal" study --spec "$spec" --out "$work/one")"
for n in 1 2 4; do
  t=$(seconds bash -c "parallel -j $(nproc) $rigcal study --spec $spec --out $work/gnu$n --threads 1 --shard {}/$n ::: \$(seq $n) &&
                       $rigcal study --spec $spec --out $work/gnu$n --merge")
  printf '%-34s %10.1f\n' "GNU parallel, $n shards + merge" "$t"
done
if scripts/slurm_local.sh start "$cluster" >/dev/null; then
  export SLURM_CONF=$cluster/slurm.conf RIGCAL=$rigcal
  # Timed until both jobs have left the queue (polled every 0.1 s): sbatch --wait polls with a
  # growing interval and would add up to half a minute of its own.
  slurm_study() {  # slurm_study N
    local jid mid
    jid=$(sbatch --parsable --array=1-"$1" --cpus-per-task=1 --output="$work/slurm$1-%a.log" scripts/slurm_study.sh "$spec" "$work/slurm$1")
    mid=$(sbatch --parsable --kill-on-invalid-dep=yes --dependency=afterok:"$jid" --output="$work/merge$1.log" \
      --wrap "$rigcal study --spec $spec --out $work/slurm$1 --merge")
    while [ -n "$(squeue -h -j "$jid,$mid" 2>/dev/null)" ]; do sleep 0.1; done
    grep -q "merged $1 shard files of $1" "$work/merge$1.log"
  }
  for n in 1 2 4; do
    printf '%-34s %10.1f\n' "Slurm job array, $n tasks + merge" "$(seconds slurm_study "$n")"
  done
else
  echo "Slurm could not start here (scripts/slurm_local.sh start says why)"
fi
