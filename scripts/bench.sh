#!/usr/bin/env bash
# One benchmark report: every criterion bench (core step, transcendentals, codec,
# closed loop), the wall time of the 60 s runs, a 100-run sweep, and the firmware's
# instructions per step when QEMU is present. Writes out/bench.md (a Markdown table).
set -euo pipefail
cd "$(dirname "$0")/.."
out=out/bench.md
mkdir -p out
log=$(mktemp)
cargo bench -q -p tsmc-core -p tsmc-proto -p tsmc-hil --bench step --bench math --bench codec --bench closed_loop -- --warm-up-time 1 --measurement-time 3 2>/dev/null | tee "$log" >/dev/null
cargo build --release -q -p tsmc-hil
bin=target/release/tsmc-hil
{
  echo "# Benchmarks"
  echo
  echo "Machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores; $(date -u +%Y-%m-%d)."
  echo "Criterion medians (the middle of the three numbers criterion prints), one run."
  echo
  echo "| benchmark | median |"
  echo "| --- | --- |"
  awk '/time:/ { name=$1; if (name == "time:") name=prev; gsub(/\[/,"",$0); split($0, a, "time:"); split(a[2], t, " "); print "| " name " | " t[3] " " t[4] " |" } { prev=$1 }' "$log"
  ideal=$("$bin" --link ideal --quiet --no-plots --out out/bench-ideal | grep -o 'wall [0-9.]* s ([0-9]*× real time)')
  uart=$("$bin" --quiet --no-plots --out out/bench-uart | grep -o 'wall [0-9.]* s ([0-9]*× real time)')
  echo "| 60 s paper run, ideal link (loop wall time) | ${ideal} |"
  echo "| 60 s paper run, emulated UART + node | ${uart} |"
  sw=$("$bin" sweep --quiet --no-plots --out out/bench-sweep --set sensor.position_noise=1e-6 --vary sensor.seed=1:100:100 | grep -o 'wall [0-9.]* s')
  echo "| sweep of 100 runs of the 60 s paper scenario (seeds 1–100, 1 µrad noise), all cores | ${sw} |"
  if [ -x .tools/qemu-system-arm ] || command -v qemu-system-arm >/dev/null; then
    fw=$("$bin" --controller qemu --duration 2 --quiet --no-plots --out out/bench-pil | grep -o 'min/median/p99/max [0-9/]* instructions, mean [0-9]*')
    echo "| firmware step under QEMU (f32, N = 2) | ${fw} |"
    fwp=$("$bin" --scenario scenarios/section4_planar.toml --controller qemu --duration 2 --quiet --no-plots --out out/bench-pil-planar | grep -o 'min/median/p99/max [0-9/]* instructions, mean [0-9]*')
    echo "| firmware step under QEMU, planar model of the same arm (f32, N = 2, Q = 6) | ${fwp} |"
  else
    echo "| firmware step under QEMU | not measured: run scripts/install-qemu.sh |"
  fi
} > "$out"
rm -f "$log"
cat "$out"
