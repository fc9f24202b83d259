#!/usr/bin/env bash
# Merges the part files of deploy/slurm/sweep.sbatch into $OUT/sweep.csv (refuses, naming
# them, when a part or a run index is missing or twice), with the statistics
# (sweep_stats.json) and the plot (sweep.png). Submit after the array job:
#   sbatch --dependency=afterok:<array job id> deploy/slurm/merge.sbatch
#SBATCH --job-name=tsmc-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
#SBATCH --output=tsmc-merge-%j.out
set -euo pipefail
TSMC_HIL=${TSMC_HIL:-tsmc-hil}
OUT=${OUT:-out/study}
exec "$TSMC_HIL" sweep merge "$OUT"
