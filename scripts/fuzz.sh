#!/usr/bin/env bash
# Bounded fuzzing of the node's input and of the controller step (cargo-fuzz, nightly).
# Usage: scripts/fuzz.sh [seconds per target, default 60]
set -euo pipefail
cd "$(dirname "$0")/.."
secs="${1:-60}"
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked
rustup toolchain list | grep -q nightly || rustup toolchain install nightly --profile minimal
cargo run -q -p tsmc-proto --example fuzz_seeds -- fuzz/corpus
cd fuzz
for t in node_input controller_step; do
  # a copy of the seeds as the working corpus, so the repository's seeds stay small
  mkdir -p "target/corpus/$t"
  cp -n "corpus/$t"/* "target/corpus/$t/" 2>/dev/null || true
  log="target/fuzz-$t.log"
  # the fuzzer's own status decides (a build failure or a crash fails the script);
  # the summary lines are only shown
  if ! cargo +nightly fuzz run "$t" "target/corpus/$t" -- -max_total_time="$secs" -print_final_stats=1 >"$log" 2>&1; then
    tail -n 40 "$log"; echo "fuzzing $t failed (build error or finding): see fuzz/$log"; exit 1
  fi
  grep -iE "done|stat::number_of_executed_units" "$log" || { echo "no fuzzer statistics in fuzz/$log"; exit 1; }
  if [ -n "$(ls -A "artifacts/$t" 2>/dev/null)" ]; then
    ls "artifacts/$t"; echo "findings in fuzz/artifacts/$t"; exit 1
  fi
done
