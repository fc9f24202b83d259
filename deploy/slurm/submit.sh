#!/usr/bin/env bash
# Submits the array job of N tasks and the merge job that waits for it.
#   deploy/slurm/submit.sh 16
set -euo pipefail
cd "$(dirname "$0")/../.."
n=${1:?usage: submit.sh TASKS}
array=$(sbatch --parsable --array=0-$((n - 1)) deploy/slurm/sweep.sbatch)
sbatch --dependency=afterok:"${array%%;*}" deploy/slurm/merge.sbatch
