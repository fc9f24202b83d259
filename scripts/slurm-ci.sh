#!/usr/bin/env bash
# The Slurm recipes (deploy/slurm) run against a real Slurm, as the README says to run
# them: needs the one-node cluster of scripts/slurm-cluster.sh and a release tsmc-hil.
# Each path ends with the merged sweep.csv equal (cmp) to the unsharded study's:
#   1. submit.sh 4: the array, the merge after it;
#   2. a task cancelled mid-run (scancel): the merge runs after the array anyway and
#      fails naming the share; the README's recovery command, then the merge again;
#   3. a task killed (SIGKILL of its tsmc-hil): the same;
#   4. a stepped array (--array=0-6:2);
#   5. a task requeued by Slurm itself (scontrol requeue) mid-run: it resumes;
#   6. a task re-run without its share (sbatch --array=1): refused, no part written.
set -euo pipefail
cd "$(dirname "$0")/.."
export TSMC_HIL="$PWD/target/release/tsmc-hil"
test -x "$TSMC_HIL" || { echo "slurm-ci: build tsmc-hil first (cargo build --release -p tsmc-hil)" >&2; exit 1; }
work="$PWD/target/slurm-ci"
rm -rf "$work"
mkdir -p "$work"
# 40 runs of 60 s over the emulated UART a task: long enough to be cancelled mid-run
export STUDY="--link uart --duration 60 --sample arm.m2=relative:±20% --sample plant.coulomb=uniform:0:0.2 --runs 160 --sample-seed 7"
# shellcheck disable=SC2086
"$TSMC_HIL" sweep --quiet --no-plots --out "$work/full" $STUDY > /dev/null

# the state of job (or array task) $1, once Slurm has it
state() { scontrol show job "$1" 2> /dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -n 1; }
# waits until job $1 has ended (at most $2 s, default 600), prints its end state
wait_end() {
  local id=$1 limit=${2:-600} s
  for _ in $(seq "$limit"); do
    s=$(state "$id")
    case "$s" in
      PENDING | RUNNING | REQUEUED | CONFIGURING | COMPLETING | SUSPENDED | "") sleep 1 ;;
      *) echo "$s"; return 0 ;;
    esac
  done
  echo "slurm-ci: job $id still ${s:-unknown} after ${limit} s" >&2
  scontrol show job "$id" >&2 || true
  return 1
}
# waits until array task $1 runs and its part $2 has at least one finished run
wait_running_with_rows() {
  local id=$1 part=$2
  for _ in $(seq 600); do
    if [ "$(state "$id")" = RUNNING ] && [ -f "$part" ] && [ "$(wc -l < "$part")" -ge 2 ]; then
      return 0
    fi
    sleep 0.2
  done
  echo "slurm-ci: task $id never ran with a finished run in $part" >&2
  return 1
}
same() {
  cmp "$1/sweep.csv" "$work/full/sweep.csv"
  echo "slurm-ci: $1/sweep.csv equals the unsharded study"
}
submit() { # OUT → "array merge"
  OUT=$1 deploy/slurm/submit.sh 4 | tee "$1.submit" >&2
  sed -n 's/^array job \([0-9]*\) .*, merge job \([0-9]*\) .*/\1 \2/p' "$1.submit"
}
part() { printf '%s/sweep.part-%05d-of-00004.csv' "$1" "$2"; }
recover() { # OUT K: the README's recovery command, then the merge again
  local job
  job=$(OUT=$1 SHARD="$2/4" sbatch --parsable --export=ALL --output="$1/logs/slurm-rerun-%j.out" deploy/slurm/sweep.sbatch)
  test "$(wait_end "${job%%;*}")" = COMPLETED
  job=$(OUT=$1 sbatch --parsable --export=ALL --output="$1/logs/slurm-merge-%j.out" deploy/slurm/merge.sbatch)
  test "$(wait_end "${job%%;*}")" = COMPLETED
}

echo "=== 1. the normal path"
read -r array merge < <(submit "$work/normal")
test "$(wait_end "$merge")" = COMPLETED
same "$work/normal"

echo "=== 2. a task cancelled mid-run"
read -r array merge < <(submit "$work/cancelled")
wait_running_with_rows "${array}_1" "$(part "$work/cancelled" 1)"
scancel "${array}_1"
# the merge is not left pending: it runs after the array and fails, naming the share
test "$(wait_end "$merge")" = FAILED
grep -q "run shares 1 of 4 again" "$work/cancelled/logs/slurm-merge-$merge.out"
grep -q "SHARD=K/N" "$work/cancelled/logs/slurm-merge-$merge.out"
recover "$work/cancelled" 1
same "$work/cancelled"

echo "=== 3. a task killed"
read -r array merge < <(submit "$work/killed")
wait_running_with_rows "${array}_2" "$(part "$work/killed" 2)"
pkill -KILL -f -- "--out $work/killed .*" || true
pkill -KILL -f -- "--out $work/killed" || true
test "$(wait_end "$merge")" = FAILED
grep -q "again" "$work/killed/logs/slurm-merge-$merge.out"
# the shares the merge named, each recovered with the one command
shares=$(sed -n 's/.*run shares \([0-9, ]*\) of 4 again.*/\1/p' "$work/killed/logs/slurm-merge-$merge.out" | tr -d ' ' | tr ',' ' ')
test -n "$shares"
for k in $shares; do
  job=$(OUT="$work/killed" SHARD="$k/4" sbatch --parsable --export=ALL --output="$work/killed/logs/slurm-rerun-%j.out" deploy/slurm/sweep.sbatch)
  test "$(wait_end "${job%%;*}")" = COMPLETED
done
job=$(OUT="$work/killed" sbatch --parsable --export=ALL --output="$work/killed/logs/slurm-merge-%j.out" deploy/slurm/merge.sbatch)
test "$(wait_end "${job%%;*}")" = COMPLETED
same "$work/killed"

echo "=== 4. a stepped array"
mkdir -p "$work/stepped/logs"
array=$(OUT="$work/stepped" sbatch --parsable --export=ALL --array=0-6:2 --output="$work/stepped/logs/slurm-%A_%a.out" deploy/slurm/sweep.sbatch)
array=${array%%;*}
merge=$(OUT="$work/stepped" sbatch --parsable --export=ALL --dependency=afterany:"$array" --output="$work/stepped/logs/slurm-merge-%j.out" deploy/slurm/merge.sbatch)
test "$(wait_end "${merge%%;*}")" = COMPLETED
same "$work/stepped"

echo "=== 5. a task requeued by Slurm mid-run"
read -r array merge < <(submit "$work/requeued")
wait_running_with_rows "${array}_3" "$(part "$work/requeued" 3)"
scontrol requeue "${array}_3"
test "$(wait_end "$merge")" = COMPLETED
ls "$work/requeued/logs/" | grep -q "task-3-job-.*-attempt-1.log"
same "$work/requeued"

echo "=== 6. a task re-run without its share"
mkdir -p "$work/unnamed/logs"
job=$(OUT="$work/unnamed" sbatch --parsable --export=ALL --array=1 --output="$work/unnamed/logs/slurm-%A_%a.out" deploy/slurm/sweep.sbatch)
test "$(wait_end "${job%%;*}_1")" = FAILED
grep -q "needs its share named" "$work/unnamed/logs/"task-1-job-*.log
test -z "$(ls "$work/unnamed" | grep part || true)"

echo "slurm-ci: every path ended as documented"
