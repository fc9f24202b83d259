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

# A field of a run's summary.json (the numbers come from the JSON, not from the
# human-readable table, so a change of wording cannot silently empty a row).
field() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2], {}, {'d': d}))" "$1/summary.json" "$2"; }

# The loop wall time and real-time factor of the 60 s paper run into $1 (more flags after).
run_wall() {
  local dir=$1; shift
  "$bin" --quiet --no-plots --out "$dir" "$@" >/dev/null
  test "$(field "$dir" "d['status']")" = ok || { echo "bench run into $dir did not end ok" >&2; exit 1; }
  field "$dir" "'wall %.3f s (%.0f× real time)' % (d['wall_time_s'], d['realtime_factor'])"
}

# The firmware's step profile of a 2 s run under QEMU into $1 (more flags after).
firmware_profile() {
  local dir=$1; shift
  "$bin" --controller qemu --precision f32 --duration 2 --quiet --no-plots --out "$dir" "$@" >/dev/null
  field "$dir" "'min/median/p99/max %(min)d/%(median)d/%(p99)d/%(max)d instructions, mean %(mean).0f' % d['link_stats']['firmware_profile']"
}

# The whole control period of the run in $1 (written by firmware_profile).
firmware_period() {
  field "$1" "'mean %(mean).0f, median %(median).0f, p99 %(p99).0f, max %(max).0f instructions' % d['link_stats']['firmware_profile']['period']['total']"
}
{
  echo "# Benchmarks"
  echo
  echo "Machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores; $(date -u +%Y-%m-%d)."
  echo "Criterion medians (the middle of the three numbers criterion prints), one run."
  echo
  echo "| benchmark | median |"
  echo "| --- | --- |"
  awk '/time:/ { name=$1; if (name == "time:") name=prev; gsub(/\[/,"",$0); split($0, a, "time:"); split(a[2], t, " "); print "| " name " | " t[3] " " t[4] " |" } { prev=$1 }' "$log"
  ideal=$(run_wall out/bench-ideal --link ideal)
  uart=$(run_wall out/bench-uart)
  echo "| 60 s paper run, ideal link (loop wall time) | ${ideal} |"
  echo "| 60 s paper run, emulated UART + node | ${uart} |"
  # the whole default main job with all its outputs, as a user waits for it
  job=$(python3 - "$bin" <<'PY'
import statistics, subprocess, sys, time
ts = []
for _ in range(5):
    t0 = time.perf_counter()
    subprocess.run([sys.argv[1], "--quiet", "--out", "out/bench-job"], stdout=subprocess.DEVNULL, check=True)
    ts.append(time.perf_counter() - t0)
print("%.3f s" % statistics.median(ts))
PY
)
  echo "| the default main job, whole process with all outputs (median of 5) | ${job} |"
  if python3 -c "import tsmc" 2>/dev/null; then python3 scripts/bench_py.py; elif [ -x .venv/bin/python ] && .venv/bin/python -c "import tsmc" 2>/dev/null; then .venv/bin/python scripts/bench_py.py; else echo "| Python package | not measured: pip install ./tsmc-py |"; fi
  t0=$(date +%s.%N)
  "$bin" sweep --quiet --no-plots --out out/bench-sweep --set sensor.position_noise=1e-6 --vary sensor.seed=1:100:100 >/dev/null
  sw=$(python3 -c "import sys; print('%.2f' % ($(date +%s.%N) - float(sys.argv[1])))" "$t0")
  echo "| sweep of 100 runs of the 60 s paper scenario (seeds 1–100, 1 µrad noise), all cores, whole process | ${sw} s |"
  if [ -x .tools/qemu-system-arm ] || command -v qemu-system-arm >/dev/null; then
    fw=$(firmware_profile out/bench-pil)
    echo "| firmware step under QEMU (f32, N = 2) | ${fw} |"
    fwp=$(firmware_profile out/bench-pil-planar --scenario scenarios/section4_planar.toml)
    echo "| firmware step under QEMU, planar model of the same arm (f32, N = 2, Q = 6) | ${fwp} |"
    fwf=$(firmware_profile out/bench-pil-f405 --board f405)
    echo "| firmware step under QEMU, STM32F405 (netduinoplus2) | ${fwf} |"
    echo "| firmware whole control period, STM32F405 | $(firmware_period out/bench-pil-f405) |"
  else
    echo "| firmware step under QEMU | not measured: run scripts/install-qemu.sh |"
  fi
} > "$out"
rm -f "$log"
cat "$out"
