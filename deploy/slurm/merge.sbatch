#!/usr/bin/env bash
# Merges the part files of deploy/slurm/sweep.sbatch into $OUT/sweep.csv, with the
# statistics (sweep_stats.json) and the plot (sweep.png). deploy/slurm/submit.sh submits
# it with --dependency=afterany on the array: it runs after the array ends however its
# tasks ended, and a study with a task lost fails here (never waits for ever), naming
# the shares to run again and the command; after those, submit this again:
#   sbatch --export=ALL deploy/slurm/merge.sbatch
#SBATCH --job-name=tsmc-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
set -euo pipefail
: "${TSMC_HIL:?set TSMC_HIL to the path of the tsmc-hil binary (e.g. \$PWD/target/release/tsmc-hil)}"
if [ ! -f "$TSMC_HIL" ] || [ ! -x "$TSMC_HIL" ]; then
  echo "merge.sbatch: TSMC_HIL=$TSMC_HIL is not an executable file" >&2
  exit 2
fi
OUT=${OUT:-out/study}
if ! "$TSMC_HIL" sweep merge "$OUT"; then
  echo "merge.sbatch: run each share named above again with" >&2
  echo "  sbatch --export=ALL,SHARD=K/N deploy/slurm/sweep.sbatch" >&2
  echo "(same TSMC_HIL, OUT and STUDY), then submit this merge again." >&2
  exit 1
fi
