#!/usr/bin/env bash
# A tsmc study as a Slurm job array. Task K of N runs the runs with index mod N = K into
# $OUT/sweep.part-0000K-of-0000N.csv (+ .json); tsmc-hil takes K and N from the array:
# K = (SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN) / SLURM_ARRAY_TASK_STEP,
# N = SLURM_ARRAY_TASK_COUNT — or from SHARD=K/N when set (a task run again).
#
#   TSMC_HIL=/path/to/tsmc-hil OUT=/shared/study deploy/slurm/submit.sh 16
# submits this array and the merge (deploy/slurm/merge.sbatch) after it, and prints
# both job ids and the command that re-runs a lost task:
#   sbatch --export=ALL,SHARD=K/16 deploy/slurm/sweep.sbatch
# (every task runs with --resume: a re-run keeps the runs its part finished).
#
# TSMC_HIL is the binary's path (checked before anything runs: a job's working folder
# holds the crate folder tsmc-hil/, so a bare `tsmc-hil` is not what runs). OUT must be
# on a disk every node sees; each attempt of each task logs to
# $OUT/logs/task-<K>-job-<job id>-attempt-<restart count>.log.
#SBATCH --job-name=tsmc-study
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail
: "${TSMC_HIL:?set TSMC_HIL to the path of the tsmc-hil binary (e.g. \$PWD/target/release/tsmc-hil)}"
if [ ! -f "$TSMC_HIL" ] || [ ! -x "$TSMC_HIL" ]; then
  echo "sweep.sbatch: TSMC_HIL=$TSMC_HIL is not an executable file" >&2
  exit 2
fi
OUT=${OUT:-out/study}
STUDY=${STUDY:---sample arm.m2=relative:±20% --sample plant.coulomb=uniform:0:0.2 --runs 1000 --sample-seed 1 --link ideal}
mkdir -p "$OUT/logs"
task=${SHARD:-${SLURM_ARRAY_TASK_ID:-single}}
exec >> "$OUT/logs/task-${task//\//-of-}-job-${SLURM_JOB_ID:-none}-attempt-${SLURM_RESTART_COUNT:-0}.log" 2>&1
echo "tsmc-study: task ${task}, job ${SLURM_JOB_ID:-none}, attempt ${SLURM_RESTART_COUNT:-0}, on $(hostname), $(date -u +%FT%TZ)"
shard=()
if [ -n "${SHARD:-}" ]; then
  shard=(--shard "$SHARD")
fi
# shellcheck disable=SC2086 # STUDY is a list of flags
exec "$TSMC_HIL" sweep --quiet --no-plots --resume --out "$OUT" "${shard[@]}" $STUDY
