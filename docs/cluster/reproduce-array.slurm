#!/bin/bash
# The study's protocol as a Slurm job array: each array task trains and tests its slice of
# the 10 runs; a dependent job then collects them into summary.json, REPORT.md and the plots.
#
#   jid=$(sbatch --parsable docs/cluster/reproduce-array.slurm)
#   sbatch --dependency=afterok:$jid docs/cluster/collect.slurm reproduce
#
# Extra arguments are passed to `dribble reproduce` (the collecting job must get the same
# ones), e.g. `sbatch docs/cluster/reproduce-array.slurm --config docs/experiments/c28_holder_on.toml`.
# DRIBBLE names the binary (default: dribble on PATH), OUT the output folder (default results).
#SBATCH --job-name=dribble-reproduce
#SBATCH --array=0-9
#SBATCH --cpus-per-task=1
#SBATCH --time=00:20:00
#SBATCH --output=dribble-reproduce-%a.out
set -euo pipefail
dribble=${DRIBBLE:-dribble}
"$dribble" reproduce --out "${OUT:-results}" --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" "$@"
