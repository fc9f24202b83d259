#!/usr/bin/env bash
# One benchmark report: every criterion bench (core step, transcendentals, codec,
# closed loop), the wall time of the 60 s runs, a 100-run sweep, and the firmware's
# instructions per step when QEMU is present. Writes out/bench.md (a Markdown table).
set -euo pipefail
cd "$(dirname "$0")/.."
out=out/bench.md
mkdir -p out
log=$(mktemp)
cargo bench -q -p tsmc-core -p tsmc-proto -p tsmc-hil --bench step --bench math --bench codec --bench closed_loop --bench outputs -- --warm-up-time 1 --measurement-time 3 2>/dev/null | tee "$log" >/dev/null
cargo build --release -q -p tsmc-hil
cargo build --release -q -p tsmc-core --example step_count
bin=target/release/tsmc-hil

# Instructions counted by callgrind (all threads), repeatable on a loaded machine.
instructions() {
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 >/dev/null | sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
# Instructions a unit of work: the difference of two counts over the difference of the
# work ($1 and $2 in the command's own count, $3 units a count; the command after, with
# UNITS in place of the count), which cancels the start-up.
per_unit() {
  local a=$1 b=$2 scale=$3; shift 3
  local ca cb
  ca=$(instructions "${@/UNITS/$a}")
  cb=$(instructions "${@/UNITS/$b}")
  python3 -c "import sys; a,b,s,ca,cb=map(float,sys.argv[1:]); print('{:,.0f}'.format((cb-ca)/((b-a)*s)))" "$a" "$b" "$scale" "$ca" "$cb"
}

# Median wall time of a whole command: hyperfine where installed (apt install
# hyperfine), else five runs timed here.
whole() {
  if command -v hyperfine >/dev/null; then
    hyperfine -N -w 1 -r 10 --export-json "$log.json" "$*" >/dev/null 2>&1
    python3 -c "import json,sys; r=json.load(open(sys.argv[1]))['results'][0]; print('%.3f s (hyperfine, median of %d)' % (r['median'], len(r['times'])))" "$log.json"
  else
    python3 - "$@" <<'PY'
import statistics, subprocess, sys, time
ts = []
for _ in range(5):
    t0 = time.perf_counter()
    subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, check=True)
    ts.append(time.perf_counter() - t0)
print("%.3f s (median of 5)" % statistics.median(ts))
PY
  fi
}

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
  # a benchmark's name and median (criterion's "name time: [lo median hi]", the name
  # on the line before when it is long), its throughput if it has one; the "change:"
  # block against an earlier run is skipped
  awk 'function flush() { if (pending) print row " |"; pending = 0 }
       /^ *change:/ { flush(); inchange = 1; next }
       /time:/ { if (inchange && $1 == "time:") next
                 inchange = 0; flush(); name = $1; if (name == "time:") name = prev
                 gsub(/\[/, "", $0); split($0, a, "time:"); split(a[2], t, " ")
                 row = "| " name " | " t[3] " " t[4]; pending = 1; next }
       /thrpt:/ { if (inchange) next
                  gsub(/\[/, "", $0); split($0, a, "thrpt:"); split(a[2], t, " ")
                  row = row " (" t[3] " " t[4] ")"; next }
       { inchange = 0; flush(); prev = $1 }
       END { flush() }' "$log"
  ideal=$(run_wall out/bench-ideal --link ideal)
  uart=$(run_wall out/bench-uart)
  echo "| 60 s paper run, ideal link (loop wall time) | ${ideal} |"
  echo "| 60 s paper run, emulated UART + node | ${uart} |"
  # the whole default main job with all its outputs, as a user waits for it
  echo "| the default main job, whole process with all outputs | $(whole "$bin" --quiet --out out/bench-job) |"
  echo "| the ideal-link run, whole process with all outputs | $(whole "$bin" --quiet --link ideal --out out/bench-job-ideal) |"
  if command -v valgrind >/dev/null; then
    echo "| \`Controller::step\`, f32, instructions a step (callgrind) | $(per_unit 20000 40000 1 target/release/examples/step_count f32 UNITS) |"
    echo "| \`Controller::step\`, f64, instructions a step (callgrind) | $(per_unit 20000 40000 1 target/release/examples/step_count f64 UNITS) |"
    echo "| closed loop, ideal link, instructions a period (callgrind; one trace row in 10⁵) | $(per_unit 5 10 1000 "$bin" --quiet --no-plots --link ideal --decimate 100000 --duration UNITS --out out/bench-cg) |"
    echo "| closed loop, emulated UART + node, instructions a period (callgrind; one trace row in 10⁵) | $(per_unit 5 10 1000 "$bin" --quiet --no-plots --decimate 100000 --duration UNITS --out out/bench-cg) |"
  else
    echo "| instruction counts | not measured: apt install valgrind |"
  fi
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
rm -f "$log" "$log.json"
cat "$out"
