#!/bin/bash
# `veer tune` as Slurm array jobs, in two rounds: stage 1's shards, a merge into the stage-1
# file, stage 2's shards from it, a merge into the result (docs/experiment.md, "`veer tune`
# in two rounds"). Stage 2's work depends on stage 1's ranking, hence two array jobs, each
# merge waiting for its round with --dependency=afterok:
#
#   mkdir -p out/tune/shards
#   merge1='target/release/veer merge out/tune/shards/stage1-*.json --out out/tune/merged'
#   merge2='target/release/veer merge out/tune/shards/stage2-*.json --stage1 out/tune/merged/stage1.json --out out/tune'
#   one=$(sbatch --parsable --array=0-7 cluster/tune.slurm)
#   m1=$(sbatch --parsable --dependency=afterok:$one --wrap "$merge1")
#   two=$(sbatch --parsable --dependency=afterok:$m1 --array=0-7 \
#     --export=ALL,VEER_STAGE1=out/tune/merged/stage1.json cluster/tune.slurm)
#   sbatch --dependency=afterok:$two --wrap "$merge2"
#
# Without VEER_STAGE1 a task runs `veer tune --shard $SLURM_ARRAY_TASK_ID/N` (stage 1; tune
# flags in VEER_ARGS, given to stage 1 only: the shard files carry the configuration on);
# with it, `veer tune --stage1 $VEER_STAGE1 --shard $SLURM_ARRAY_TASK_ID/N` (stage 2). The
# two rounds may have different array sizes. out/tune/shards must exist before sbatch (Slurm
# opens the log there before the script runs).
#SBATCH --job-name=veer-tune
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
#SBATCH --output=out/tune/shards/%x-%A-%a.log
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?run with sbatch --array=0-(N-1)}"
n=${SLURM_ARRAY_TASK_COUNT:-$((SLURM_ARRAY_TASK_MAX + 1))}
i=$SLURM_ARRAY_TASK_ID
threads=(--threads "${SLURM_CPUS_PER_TASK:-1}")
if [[ -z "${VEER_STAGE1:-}" ]]; then
  target/release/veer tune ${VEER_ARGS:-} "${threads[@]}" --shard "$i/$n" \
    --out "out/tune/shards/stage1-$i.json"
else
  target/release/veer tune --stage1 "$VEER_STAGE1" "${threads[@]}" --shard "$i/$n" \
    --out "out/tune/shards/stage2-$i.json"
fi
