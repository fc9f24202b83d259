#!/usr/bin/env bash
# A tsmc study as a Slurm job array: task K of N runs the runs with index mod N = K
# into $OUT/sweep.part-K-of-N.csv (tsmc-hil reads K and N from SLURM_ARRAY_TASK_ID,
# SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_COUNT).
#
#   sbatch --array=0-15 deploy/slurm/sweep.sbatch                 # 16 tasks
#   sbatch --dependency=afterok:<array job id> deploy/slurm/merge.sbatch
# or both at once: deploy/slurm/submit.sh 16
#
# The study is the STUDY variable (the sweep's flags); OUT must be on a disk every node
# sees. A task that dies is re-run with the same command (its part file
# keeps the runs it finished): every task runs with --resume, which starts afresh when
# there is nothing to resume, so `sbatch --array=K deploy/slurm/sweep.sbatch` re-runs
# task K and keeps what it had finished.
#SBATCH --job-name=tsmc-study
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
#SBATCH --output=tsmc-study-%A_%a.out
set -euo pipefail
TSMC_HIL=${TSMC_HIL:-tsmc-hil}
OUT=${OUT:-out/study}
STUDY=${STUDY:---sample arm.m2=relative:±20% --sample plant.coulomb=uniform:0:0.2 --runs 1000 --sample-seed 1 --link ideal}
# shellcheck disable=SC2086 # STUDY is a list of flags
exec "$TSMC_HIL" sweep --quiet --no-plots --resume --out "$OUT" $STUDY
