#!/usr/bin/env python3
"""The benchmark tables of the README and the book, rendered from docs/numbers/bench.json
(which scripts/bench.py writes) into their marked blocks: a measured figure exists
once, in the JSON, with the machine and the date. `--check` fails when a page does not
say what the JSON holds; a row a page needs and the JSON lacks fails naming the group
of scripts/bench.py that measures it."""

import json
import pathlib
import sys

from bench import group_of  # the group that measures a row: bench.py's own rule
from pages import render

ROOT = pathlib.Path(__file__).resolve().parent.parent
NUMBERS = ROOT / "docs" / "numbers" / "bench.json"
README = ROOT / "README.md"
PERFORMANCE = ROOT / "docs" / "src" / "performance.md"
FIRMWARE = ROOT / "docs" / "src" / "firmware.md"
STUDIES = ROOT / "docs" / "src" / "studies.md"


def duration(ns):
    """A duration as a person writes it: 184 ns, 2.24 µs, 77.1 ms, 1.03 s."""
    for unit, scale in [("s", 1e9), ("ms", 1e6), ("µs", 1e3)]:
        if ns >= scale:
            return f"{ns / scale:#.3g}".rstrip(".") + f" {unit}"
    return f"{ns:#.4g}".rstrip(".") + " ns" if ns >= 100 else f"{ns:#.3g}".rstrip(".") + " ns"


def count(x):
    return f"{round(x):,}"


class Rows:
    def __init__(self, numbers):
        self.rows = numbers["rows"]

    def __getitem__(self, key):
        if key not in self.rows:
            sys.exit(f"bench-tables: docs/numbers/bench.json has no row {key!r}: "
                     f"run scripts/bench.py --only {group_of(key)}")
        return self.rows[key]

    def keys(self, prefix):
        return sorted(k for k in self.rows if k.startswith(prefix))

    def measured(self, keys):
        """'measured on M, D' (or 'between D1 and D2') for the rows `keys`."""
        machines = sorted({self.rows[k]["machine"] for k in keys})
        dates = sorted({self.rows[k]["date"] for k in keys})
        when = dates[0] if len(dates) == 1 else f"between {dates[0]} and {dates[-1]}"
        return f"Measured {when} on {'; '.join(machines)}"


def step_cell(r, prec):
    t = r[f"criterion/step/two-link/{prec}"]
    return f"{duration(t['median_ns'])}; {count(r[f'callgrind/step_{prec}']['instructions'])} instructions"


def period_cell(fw):
    t = fw["counted"]["total"]
    return (f"{count(t['mean'])} / {count(t['median'])} / {count(t['max'])} instructions counted once "
            f"(the firmware's own profile: {count(fw['period']['total']['mean'])} mean)")


def headline(r):
    keys = ["criterion/step/two-link/f32", "callgrind/step_f32", "criterion/step/two-link/f64",
            "callgrind/step_f64", "run/uart_60s", "firmware/f405/two-link", "firmware/f405/panda-base",
            "firmware/f405/panda-full", "firmware/f405/panda-base-k10"]
    uart = r["run/uart_60s"]
    pb, pf = r["firmware/f405/panda-base"], r["firmware/f405/panda-full"]
    rows = [
        "| benchmark | median |",
        "| --- | --- |",
        f"| `Controller::step`, f32, two-link, paper gains (`step/two-link/f32`) | {step_cell(r, 'f32')} |",
        f"| `Controller::step`, f64 (`step/two-link/f64`) | {step_cell(r, 'f64')} |",
        f"| 60 s paper run from the CLI through the emulated UART and the node (loop wall time) "
        f"| {uart['wall_s']:.3f} s ({uart['realtime_factor']:.0f}× real time) |",
        f"| firmware whole control period under QEMU (f405, two-link; mean / median / max) "
        f"| {period_cell(r['firmware/f405/two-link'])} |",
        f"| firmware step, Panda base set / full set (f405, `spatial7` / `spatial7-full`; mean) "
        f"| {count(pb['step']['mean'])} / {count(pf['step']['mean'])} instructions; whole period counted once "
        f"{count(pb['counted']['total']['mean'])} / {count(pf['counted']['total']['mean'])} |",
        f"| firmware whole period, Panda base set, a Telemetry every 10 periods (f405; counted once, "
        f"mean over all periods / max) | {count(r['firmware/f405/panda-base-k10']['counted']['total']['mean'])} / "
        f"{count(r['firmware/f405/panda-base-k10']['counted']['total']['max'])} instructions |",
    ]
    return "\n".join(rows) + f"\n\n{r.measured(keys)} (`scripts/bench.py`; firmware: a Telemetry every period unless said)."


def criterion_table(r):
    keys = r.keys("criterion/")
    out = ["| benchmark (`cargo bench -- ID`) | median | 95 % interval |", "| --- | --- | --- |"]
    for k in keys:
        v = r[k]
        out.append(f"| `{k.removeprefix('criterion/')}` | {duration(v['median_ns'])} "
                   f"| {duration(v['low_ns'])} – {duration(v['high_ns'])} |")
    return "\n".join(out) + f"\n\n{r.measured(keys)}."


def process_table(r):
    ideal, uart = r["run/ideal_60s"], r["run/uart_60s"]
    rows = [
        ("run/ideal_60s", "60 s paper run, ideal link (loop wall time)",
         f"{ideal['wall_s']:.3f} s ({ideal['realtime_factor']:.0f}× real time)"),
        ("run/uart_60s", "60 s paper run, emulated UART and node (loop wall time)",
         f"{uart['wall_s']:.3f} s ({uart['realtime_factor']:.0f}× real time)"),
        ("process/main_job", "the default main job, whole process with all outputs (hyperfine, median of 10)",
         f"{r['process/main_job']['median_s']:.3f} s"),
        ("process/ideal_job", "the ideal-link run, whole process with all outputs (hyperfine, median of 10)",
         f"{r['process/ideal_job']['median_s']:.3f} s"),
        ("process/sweep_100", "sweep of 100 runs of the 60 s paper scenario, all cores, whole process",
         f"{r['process/sweep_100']['seconds']:.2f} s"),
        ("callgrind/step_f32", "`Controller::step`, f32, instructions a step (callgrind)",
         count(r["callgrind/step_f32"]["instructions"])),
        ("callgrind/step_f64", "`Controller::step`, f64, instructions a step (callgrind)",
         count(r["callgrind/step_f64"]["instructions"])),
        ("callgrind/period_ideal", "closed loop, ideal link, instructions a control period (callgrind)",
         count(r["callgrind/period_ideal"]["instructions"])),
        ("callgrind/period_uart", "closed loop, emulated UART and node, instructions a control period (callgrind)",
         count(r["callgrind/period_uart"]["instructions"])),
        ("python/simulate_60s", "`tsmc.simulate` of the 60 s paper run, full trace as numpy (median of 15)",
         duration(r["python/simulate_60s"]["seconds"] * 1e9)),
        ("python/controller_step", "`tsmc.Controller.step` from Python (f32, lists in, numpy out)",
         duration(r["python/controller_step"]["seconds"] * 1e9)),
        ("python/last", "reading `ctl.last` / `ctl.last.s` from Python",
         f"{duration(r['python/last']['seconds'] * 1e9)} / {duration(r['python/last_s']['seconds'] * 1e9)}"),
        ("python/two_threads", "`tsmc.simulate` throughput, two threads against one",
         f"{r['python/two_threads']['ratio']:.2f}×"),
    ]
    out = ["| measurement | figure |", "| --- | --- |"]
    out += [f"| {label} | {fig} |" for _, label, fig in rows]
    keys = [k for k, _, _ in rows] + ["python/last_s"]
    return "\n".join(out) + f"\n\n{r.measured(keys)}."


# the builds of the firmware table, in order: key, label
BUILDS = [
    ("firmware/mps2/two-link", "two-link (28), mps2"),
    ("firmware/f405/two-link", "two-link (28), f405"),
    ("firmware/mps2/planar2", "planar, 2 links (`section4_planar`), mps2"),
    ("firmware/mps2/planar3", "planar, 3 links (`three_link`), mps2"),
    ("firmware/mps2/planar6", "planar, 6 links (`six_link`), mps2"),
    ("firmware/f405/ur5-base", "UR5, base set (`spatial6`), f405"),
    ("firmware/f405/ur5-full", "UR5, full set (`spatial6-full`), f405"),
    ("firmware/f405/panda-base", "Panda, base set (`spatial7`), f405"),
    ("firmware/f405/panda-full", "Panda, full set (`spatial7-full`), f405"),
]


def firmware_table(r):
    out = [
        "| build (3 s, lock step) | step mean (median / max) | receive + decode | reference | encode + send "
        "| whole period mean (median / p99 / max) | counted once: mean (main loop + handlers) / max "
        "| stack high-water |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for key, label in BUILDS:
        v = r[key]
        s, p = v["step"], v["period"]
        t = p["total"]
        out.append(
            f"| {label} | {count(s['mean'])} ({count(s['median'])} / {count(s['max'])}) "
            f"| {count(p['receive_decode']['mean'])} | {count(p['reference']['mean'])} "
            f"| {count(p['encode_send']['mean'])} "
            f"| {count(t['mean'])} ({count(t['median'])} / {count(t['p99'])} / {count(t['max'])}) "
            f"| **{count(v['counted']['total']['mean'])}** ({count(v['counted']['main']['mean'])} + "
            f"{count(v['counted']['handlers']['mean'])}) / {count(v['counted']['total']['max'])} "
            f"| {v['stack_bytes']:,} B |"
        )
    keys = [k for k, _ in BUILDS]
    out.append("")
    out.append(
        f"Instructions under `-icount shift=0`: the firmware's own profile (a Telemetry every period; "
        f"{r[keys[0]]['periods']:,} periods a run) and, counted once, every instruction of each period "
        f"by the QEMU plugin of `scripts/period_count.py` in the same run (the main loop's passes that "
        f"handle the period's frame, and the interrupt handlers from entry to return)."
    )
    # the default rate, one Telemetry in ten: the profile then covers the nine periods
    # without one; the mean over all ten is those nine and one period with a Telemetry
    out += [
        "",
        "At the default Telemetry rate (`link.telemetry_every = 10`) the profile covers the periods "
        "that send no Telemetry (each Telemetry reports the period before it):",
        "",
        "| build | step mean | encode + send | period mean without a Telemetry (median / max) "
        "| counted once: mean over all periods / max |",
        "| --- | --- | --- | --- | --- |",
    ]
    for k10, label in [
        ("firmware/f405/two-link-k10", "two-link (28), f405"),
        ("firmware/f405/panda-base-k10", "Panda, base set (`spatial7`), f405"),
    ]:
        a = r[k10]
        t, c = a["period"]["total"], a["counted"]["total"]
        out.append(
            f"| {label} | {count(a['step']['mean'])} | {count(a['period']['encode_send']['mean'])} "
            f"| {count(t['mean'])} ({count(t['median'])} / {count(t['max'])}) "
            f"| **{count(c['mean'])}** / {count(c['max'])} |"
        )
        keys += [k10]
    return "\n".join(out) + f"\n\n{r.measured(keys)}."


STUDY_PATHS = ["sequential", "rayon", "dask_1", "dask_2", "ray_1", "ray_2"]


def study_table(r):
    keys = [f"study/{k}" for k in STUDY_PATHS]
    out = ["| path | runs/s | wall time | overhead a run |", "| --- | --- | --- | --- |"]
    for k in keys:
        v = r[k]
        out.append(f"| {v['path']} | {v['runs'] / v['seconds']:.0f} | {v['seconds']:.2f} s | {v['overhead_ms']:+.2f} ms |")
    return "\n".join(out) + f"\n\n{r[keys[0]]['how']}. {r.measured(keys)}."


def main():
    r = Rows(json.loads(NUMBERS.read_text()))
    pages = {
        README: {"<!-- ANCHOR: performance -->": ("<!-- ANCHOR_END: performance -->", headline(r))},
        PERFORMANCE: {
            "<!-- numbers: bench-criterion -->": ("<!-- /numbers -->", criterion_table(r)),
            "<!-- numbers: bench-process -->": ("<!-- /numbers -->", process_table(r)),
        },
        FIRMWARE: {"<!-- numbers: firmware-periods -->": ("<!-- /numbers -->", firmware_table(r))},
        STUDIES: {"<!-- numbers: study-throughput -->": ("<!-- /numbers -->", study_table(r))},
    }
    stale = []
    for page, blocks in pages.items():
        text = page.read_text()
        new = text
        for start, (end, body) in blocks.items():
            new = render(new, start, end, body, page.relative_to(ROOT))
        if new != text:
            stale.append(page)
            if "--check" not in sys.argv[1:]:
                page.write_text(new)
    if "--check" in sys.argv[1:]:
        if stale:
            sys.exit("bench-tables: " + ", ".join(str(p.relative_to(ROOT)) for p in stale)
                     + " differ from docs/numbers/bench.json: run scripts/bench-tables.py")
        return
    print(f"bench-tables: {len(r.rows)} rows into README.md, performance.md, firmware.md, studies.md")


if __name__ == "__main__":
    main()
