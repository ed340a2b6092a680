#!/bin/bash
# `dribble sweep` over every experiment file as a Slurm job array: the jobs (one run each)
# are spread over the array tasks; a dependent job then writes sweep.md and sweep.csv.
# Choose the array size freely (job i runs in task i mod N):
#
#   jid=$(sbatch --parsable --array=0-31 docs/cluster/sweep-array.slurm)
#   sbatch --dependency=afterok:$jid docs/cluster/collect.slurm sweep
#
# Extra arguments go to `dribble sweep` (give the collecting job the same ones). EXPERIMENTS
# is the list of files (default docs/experiments/*.toml), DRIBBLE the binary, OUT the folder
# (default results/sweep).
#SBATCH --job-name=dribble-sweep
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
#SBATCH --output=dribble-sweep-%a.out
set -euo pipefail
dribble=${DRIBBLE:-dribble}
# shellcheck disable=SC2086
"$dribble" sweep ${EXPERIMENTS:-docs/experiments/*.toml} --out "${OUT:-results/sweep}" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" "$@"
