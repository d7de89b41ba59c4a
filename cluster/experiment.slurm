#!/bin/bash
# The paper's experiment as a Slurm array job: one shard per array task, then a merge.
#
#   mkdir -p out/shards                                   # Slurm opens the log there first
#   sbatch --array=0-7 cluster/experiment.slurm            # 8 shards
#   # when all have finished:
#   target/release/veer merge out/shards/* --out out/experiment
#
# Each task runs `veer experiment --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT`: the
# same share of the work on any node, written to its own folder. `veer merge` then writes
# exactly the files of the unsharded run (docs/experiment.md, "On a cluster"). Pass the same
# --config and --seeds to every shard; the shard files carry them to the merge.
#SBATCH --job-name=veer-experiment
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
#SBATCH --output=out/shards/%a.log
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?run with sbatch --array=0-(N-1)}"
n=${SLURM_ARRAY_TASK_COUNT:-$((SLURM_ARRAY_TASK_MAX + 1))}
mkdir -p out/shards
target/release/veer experiment ${VEER_ARGS:-} --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --shard "$SLURM_ARRAY_TASK_ID/$n" --out "out/shards/$SLURM_ARRAY_TASK_ID"
