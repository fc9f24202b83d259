#!/usr/bin/env bash
# Submits a study as an array of N tasks and the merge after it (however the tasks end).
#   TSMC_HIL=$PWD/target/release/tsmc-hil OUT=/shared/study deploy/slurm/submit.sh 16
# Prints the array's and the merge's job ids (the array's is what scancel and
# `scontrol requeue` take) and the command that re-runs a lost task. The study is the
# STUDY variable (the sweep's flags; deploy/slurm/sweep.sbatch has the default).
set -euo pipefail
cd "$(dirname "$0")/../.."
n=${1:?usage: TSMC_HIL=PATH OUT=DIR deploy/slurm/submit.sh TASKS}
case "$n" in '' | *[!0-9]* | 0) echo "submit.sh: TASKS must be a whole number ≥ 1, not '$n'" >&2; exit 2 ;; esac
: "${TSMC_HIL:?set TSMC_HIL to the path of the tsmc-hil binary (e.g. \$PWD/target/release/tsmc-hil)}"
if [ ! -f "$TSMC_HIL" ] || [ ! -x "$TSMC_HIL" ]; then
  echo "submit.sh: TSMC_HIL=$TSMC_HIL is not an executable file" >&2
  exit 2
fi
export TSMC_HIL
export OUT=${OUT:-out/study}
mkdir -p "$OUT/logs"
# Slurm's own log of each job (what ran before a task's own log opened), in OUT
array=$(sbatch --parsable --export=ALL --array=0-$((n - 1)) \
  --output="$OUT/logs/slurm-%A_%a.out" deploy/slurm/sweep.sbatch)
array=${array%%;*}
merge=$(sbatch --parsable --export=ALL --dependency=afterany:"$array" \
  --output="$OUT/logs/slurm-merge-%j.out" deploy/slurm/merge.sbatch)
merge=${merge%%;*}
echo "array job $array ($n tasks), merge job $merge (runs after the array, however it ends)"
echo "logs: $OUT/logs"
echo "a task lost: sbatch --export=ALL,SHARD=K/$n deploy/slurm/sweep.sbatch, then sbatch --export=ALL deploy/slurm/merge.sbatch"
