#!/usr/bin/env bash
# A rigcal study as a Slurm job array: one shard per array task, threads from the task's CPUs.
#   sbatch --array=1-16 --cpus-per-task=4 scripts/slurm_study.sh SPEC OUT
# then, when every task has finished (e.g. sbatch --dependency=afterok:<jobid>):
#   build/rigcal study --spec SPEC --out OUT --merge
# OUT must be on a folder every node sees; shards write their own files (OUT/shard-K-of-N.csv), and a
# task that is requeued resumes its shard. docs/studies.md, "Shards".
#SBATCH --job-name=rigcal-study
#SBATCH --output=rigcal-study-%A_%a.log
set -euo pipefail
spec=${1:?usage: sbatch --array=1-N scripts/slurm_study.sh SPEC OUT}
out=${2:?usage: sbatch --array=1-N scripts/slurm_study.sh SPEC OUT}
: "${SLURM_ARRAY_TASK_ID:?not a Slurm array task}"
count=${SLURM_ARRAY_TASK_COUNT:-${SLURM_ARRAY_TASK_MAX}}
# Slurm runs a copy of this script from its spool folder: the default binary is found from the
# folder sbatch was called in (the repository), not from $0.
rigcal=${RIGCAL:-${SLURM_SUBMIT_DIR:-.}/build/rigcal}
exec "$rigcal" study --spec "$spec" --out "$out" --shard "${SLURM_ARRAY_TASK_ID}/${count}" --threads "${SLURM_CPUS_PER_TASK:-1}"
