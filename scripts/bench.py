#!/usr/bin/env python3
"""Every benchmark of the project, measured once and written once: docs/numbers/bench.json.

The book's Performance chapter and the README's headline rows are rendered from that
JSON (scripts/bench-tables.py, run at the end), so a figure exists in one place, with
the machine and the date it was measured on.

    scripts/bench.py            measure everything this machine can, write the JSON,
                                render the pages
    scripts/bench.py --only K   measure only the groups K (comma-separated: criterion,
                                process, callgrind, python, study, sweep, firmware), keeping the
                                JSON's other rows as they were

Groups and how each is measured:
- criterion: every criterion bench of tsmc-core, tsmc-proto and tsmc-hil (`step`, `math`,
  `codec`, `closed_loop`, `outputs`, `spatial`), 1 s warm-up, 3 s measurement; the
  median and its 95 % interval from criterion's own estimates.json (not its printout).
- process: the 60 s paper runs' loop wall time (from their summary.json) and the whole
  process with all outputs (hyperfine, median of 10 runs).
- callgrind: instructions a controller step and a control period (valgrind's callgrind,
  all threads; the difference of two runs of different length over the difference of
  the work, which cancels the start-up): the same on a loaded machine.
- python: scripts/bench_py.py (needs the package: pip install ./tsmc-py).
- study: scripts/bench_study.py, a study's runs/s in this process, on Dask and on Ray
  (needs the study extras: pip install "./tsmc-py[study]").
- sweep: a 100-run sweep of the 60 s paper scenario, whole process.
- firmware: the firmware's own profile (step, and the whole control period by part)
  of lock-step PIL runs under QEMU (`-icount shift=0`: instructions, repeatable),
  every board and build the book quotes, with a Telemetry every period and, for two
  builds, at the default one in ten; each run also counted instruction by instruction
  by the QEMU plugin of scripts/period_count.py (needs scripts/install-qemu.sh and a C
  compiler).

A group whose tool is missing (valgrind, hyperfine, QEMU, the Python package) fails the
script naming what to install, unless it was left out with --only: no row is silently
missing.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import pathlib
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
NUMBERS = ROOT / "docs" / "numbers" / "bench.json"
BIN = ROOT / "target" / "release" / "tsmc-hil"
OUT = ROOT / "out" / "bench"
GROUPS = ["criterion", "process", "callgrind", "python", "study", "sweep", "firmware"]


def sh(*cmd, **kw):
    """Runs `cmd` in the repository, failing the script with its output if it fails."""
    r = subprocess.run([str(c) for c in cmd], cwd=ROOT, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        sys.exit(f"bench: {' '.join(map(str, cmd))} failed ({r.returncode}):\n{r.stdout[-2000:]}{r.stderr[-2000:]}")
    return r


def need(tool, hint):
    if shutil.which(tool) is None:
        sys.exit(f"bench: {tool} is not installed ({hint}); or leave its group out with --only")


def machine():
    model = "unknown CPU"
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, {platform.system()} {platform.release()}"


def criterion():
    """Every criterion bench: {id: {median_ns, low_ns, high_ns}} from estimates.json."""
    start = time.time()
    sh(
        "cargo", "bench", "-q", "-p", "tsmc-core", "-p", "tsmc-proto", "-p", "tsmc-hil",
        "--bench", "step", "--bench", "math", "--bench", "codec", "--bench", "closed_loop",
        "--bench", "outputs", "--bench", "spatial",
        "--", "--warm-up-time", "1", "--measurement-time", "3",
    )
    rows = {}
    for bench in (ROOT / "target" / "criterion").glob("**/new/benchmark.json"):
        est = bench.parent / "estimates.json"
        if est.stat().st_mtime < start:
            continue  # a bench of an earlier run that this one did not run
        b = json.loads(bench.read_text())
        m = json.loads(est.read_text())["median"]
        rows[f"criterion/{b['full_id']}"] = {
            "median_ns": m["point_estimate"],
            "low_ns": m["confidence_interval"]["lower_bound"],
            "high_ns": m["confidence_interval"]["upper_bound"],
            "how": "criterion median (95 % interval), 1 s warm-up, 3 s measurement",
        }
    if not rows:
        sys.exit("bench: criterion wrote no estimates (target/criterion)")
    return rows


def summary(d):
    return json.loads((d / "summary.json").read_text())


def run(dirname, *flags):
    d = OUT / dirname
    sh(BIN, "--quiet", "--no-plots", "--out", d, *flags)
    s = summary(d)
    if s["status"] != "ok":
        sys.exit(f"bench: the run into {d} ended {s['status']}")
    return s


def process():
    need("hyperfine", "apt install hyperfine")
    rows = {}
    for key, flags in [("run/ideal_60s", ["--link", "ideal"]), ("run/uart_60s", [])]:
        s = run(key.replace("/", "-"), *flags)
        rows[key] = {
            "wall_s": s["wall_time_s"],
            "realtime_factor": s["realtime_factor"],
            "how": "the 60 s paper run's loop wall time (summary.json), one run",
        }
    for key, flags in [("process/main_job", []), ("process/ideal_job", ["--link", "ideal"])]:
        with tempfile.NamedTemporaryFile(suffix=".json") as f:
            cmd = " ".join([str(BIN), "--quiet", "--out", str(OUT / key.replace("/", "-")), *flags])
            sh("hyperfine", "-N", "-w", "1", "-r", "10", "--export-json", f.name, cmd)
            r = json.loads(pathlib.Path(f.name).read_text())["results"][0]
        rows[key] = {"median_s": r["median"], "runs": len(r["times"]), "how": "hyperfine, whole process with all outputs"}
    return rows


def instructions(*cmd):
    r = sh("valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", *cmd)
    for line in r.stderr.splitlines():
        if "Collected :" in line:
            return int(line.split("Collected :")[1].split()[0])
    sys.exit(f"bench: callgrind printed no count for {cmd}")


def per_unit(a, b, scale, make):
    """Instructions a unit: (count(b) − count(a)) / ((b − a)·scale)."""
    return (instructions(*make(b)) - instructions(*make(a))) / ((b - a) * scale)


def callgrind():
    need("valgrind", "apt install valgrind")
    sh("cargo", "build", "--release", "-q", "-p", "tsmc-core", "--example", "step_count")
    step = ROOT / "target" / "release" / "examples" / "step_count"
    how = "callgrind, all threads: the difference of two runs over the difference of the work"
    rows = {}
    for p in ["f32", "f64"]:
        rows[f"callgrind/step_{p}"] = {
            "instructions": per_unit(20000, 40000, 1, lambda n, p=p: [step, p, n]),
            "how": how + " (a controller step, two-link, paper gains)",
        }
    for key, flags in [("callgrind/period_ideal", ["--link", "ideal"]), ("callgrind/period_uart", [])]:
        rows[key] = {
            "instructions": per_unit(
                5, 10, 1000,
                lambda n, flags=flags: [BIN, "--quiet", "--no-plots", "--decimate", "100000", "--duration", n,
                                        "--out", OUT / "callgrind", *flags],
            ),
            "how": how + " (a control period of the closed loop, one trace row in 10⁵)",
        }
    return rows


def python_with(modules, hint):
    """A Python that imports `modules`: this one, or the repository's virtualenvs."""
    probe = "import " + ", ".join(modules)
    for cand in [sys.executable, ROOT / ".venv" / "bin" / "python", ROOT / ".venv-ci" / "bin" / "python"]:
        if pathlib.Path(cand).exists() and subprocess.run([str(cand), "-c", probe], capture_output=True).returncode == 0:
            return cand
    sys.exit(f"bench: no Python here imports {', '.join(modules)} ({hint}); or leave its group out with --only")


def python():
    py = python_with(["tsmc"], "pip install ./tsmc-py")
    return json.loads(sh(py, ROOT / "scripts" / "bench_py.py", "--json").stdout)


def study():
    py = python_with(["tsmc", "dask.distributed", "ray"], 'pip install "./tsmc-py[study]"')
    return json.loads(sh(py, ROOT / "scripts" / "bench_study.py", "--json").stdout)


def sweep():
    t0 = time.perf_counter()
    sh(BIN, "sweep", "--quiet", "--no-plots", "--out", OUT / "sweep", "--set", "sensor.position_noise=1e-6",
       "--vary", "sensor.seed=1:100:100")
    return {"process/sweep_100": {
        "seconds": time.perf_counter() - t0, "runs": 100,
        "how": "100 runs of the 60 s paper scenario (seeds 1–100, 1 µrad noise), all cores, whole process",
    }}


# name, board, the build the scenario runs, flags of `tsmc-hil --controller qemu` (the
# scenario, its overrides): a Telemetry every period (every period profiled, each
# with its Telemetry), and two rows at the default rate of one in ten, whose profile
# covers the periods without one
K1 = ["--set", "link.telemetry_every=1"]
K10 = ["--set", "link.telemetry_every=10"]
PANDA = ["--scenario", "scenarios/panda.toml"]
UR5 = ["--scenario", "scenarios/ur5.toml"]
FIRMWARE = [
    ("mps2/two-link", "mps2", "two-link", [*K1]),
    ("f405/two-link", "f405", "two-link", [*K1]),
    ("mps2/planar2", "mps2", "planar2", ["--scenario", "scenarios/section4_planar.toml", *K1]),
    ("mps2/planar3", "mps2", "planar3", ["--scenario", "scenarios/three_link.toml", *K1]),
    ("mps2/planar6", "mps2", "planar6", ["--scenario", "scenarios/six_link.toml", *K1]),
    ("f405/ur5-base", "f405", "spatial6", [*UR5, "--set", 'arm.parameter_set="base"', *K1]),
    ("f405/ur5-full", "f405", "spatial6-full", [*UR5, "--set", 'arm.parameter_set="full"', *K1]),
    ("f405/panda-base", "f405", "spatial7", [*PANDA, "--set", 'arm.parameter_set="base"', *K1]),
    ("f405/panda-full", "f405", "spatial7-full", [*PANDA, "--set", 'arm.parameter_set="full"', *K1]),
    ("f405/two-link-k10", "f405", "two-link", [*K10]),
    ("f405/panda-base-k10", "f405", "spatial7", [*PANDA, "--set", 'arm.parameter_set="base"', *K10]),
]


def firmware():
    if not (ROOT / ".tools" / "qemu-system-arm").exists() and shutil.which("qemu-system-arm") is None and "TSMC_QEMU" not in os.environ:
        sys.exit("bench: QEMU is not installed (scripts/install-qemu.sh); or leave firmware out with --only")
    sys.path.insert(0, str(ROOT / "scripts"))
    import period_count  # the plugin's count beside the firmware's own profile, one run a row

    rows = {}
    for name, board, build, flags in FIRMWARE:
        c = period_count.count(board, build, flags, OUT / ("fw-" + name.replace("/", "-")))
        p = c["firmware_profile"]
        rows[f"firmware/{name}"] = {
            "step": {k: p[k] for k in ["min", "median", "p99", "max", "mean"]},
            "period": {part: p["period"][part] for part in ["receive_decode", "reference", "step", "encode_send", "total"]},
            "periods": p["period"]["periods"],
            "stack_bytes": p["stack_bytes"],
            "telemetry_every": 10 if name.endswith("-k10") else 1,
            "counted": {"total": c["total"], "main": c["main"], "handlers": c["handlers_part"], "periods": c["periods"]},
            "how": "the firmware's own profile of a 3 s lock-step PIL run, instructions under -icount shift=0 "
                   "(each Telemetry reports the period before it); counted: every instruction of every "
                   "period, by the QEMU plugin of scripts/period_count.py",
        }
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", help="comma-separated groups: " + ", ".join(GROUPS))
    args = ap.parse_args()
    groups = GROUPS if args.only is None else args.only.split(",")
    for g in groups:
        if g not in GROUPS:
            sys.exit(f"bench: --only: no group {g!r} (the groups: {', '.join(GROUPS)})")
    OUT.mkdir(parents=True, exist_ok=True)
    # the binary as the PIL tests (and .ci/run's hil_binary) build it, with the
    # dev-dependencies' features: a plain `cargo build -p tsmc-hil` resolves serde's,
    # getrandom's and bitflags' without them and rebuilds most of the tree
    sh("cargo", "test", "--release", "-q", "-p", "tsmc-hil", "--test", "pil", "--no-run")
    old = json.loads(NUMBERS.read_text()) if NUMBERS.exists() else {"rows": {}}
    rows = dict(old["rows"])
    today = datetime.date.today().isoformat()
    host = machine()
    for g in groups:
        t0 = time.perf_counter()
        got = globals()[g]()
        for k, v in got.items():
            v["machine"], v["date"] = host, today
        # a group's old rows go with it: a bench removed is not quoted
        rows = {k: v for k, v in rows.items() if group_of(k) != g}
        rows.update(got)
        print(f"bench: {g}: {len(got)} rows in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
        # written after every group: an interrupted run keeps what finished
        NUMBERS.write_text(json.dumps({"written_by": "scripts/bench.py", "rows": dict(sorted(rows.items()))}, indent=1, ensure_ascii=False) + "\n")
    sh(sys.executable, ROOT / "scripts" / "bench-tables.py")
    print(f"bench: {NUMBERS.relative_to(ROOT)} and the pages written", file=sys.stderr)


def group_of(key):
    head = key.split("/", 1)[0]
    if head == "run":
        return "process"
    if key == "process/sweep_100":
        return "sweep"
    return head


if __name__ == "__main__":
    main()
