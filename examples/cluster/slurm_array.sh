#!/bin/bash
# A phrod sweep as a Slurm job array: task K of N runs the points with index % N == K - 1
# (phrod reads SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_COUNT when
# --shard is given without a value) into its own folder; a rerun of a task skips the points
# it already finished, so a preempted or timed-out task is simply resubmitted.
#
#   sbatch examples/cluster/slurm_array.sh examples/sweep/idapbc_monte_carlo.toml out/mc
#   # when every task is done (or as a dependent job):
#   phrod sweep merge out/mc/shard-* --out out/mc/all
#
#SBATCH --job-name=phrod-sweep
#SBATCH --array=1-16
#SBATCH --cpus-per-task=4
#SBATCH --mem=2G
#SBATCH --time=01:00:00
#SBATCH --output=phrod-sweep-%A_%a.log
set -euo pipefail
SPEC="${1:?usage: sbatch slurm_array.sh SPEC OUT}"
OUT="${2:?usage: sbatch slurm_array.sh SPEC OUT}"
PHROD="${PHROD:-phrod}"   # or the path of target/release/phrod
"$PHROD" sweep "$SPEC" --out "$OUT/shard-$SLURM_ARRAY_TASK_ID" \
    --threads "${SLURM_CPUS_PER_TASK:-1}" --shard --no-plots
