#!/usr/bin/env python3
"""The Section 4 and URDF arms' results, measured once and written where they are read.

Runs the shipped Section 4 scenario (60 s, f32 controller) through the emulated UART
and the ideal link, `compare` (the paper's law and the baselines), and the shipped URDF
arms' scenarios (Panda, UR5, iiwa; 20 s each), with the release binary; writes every
figure the README and the book quote into
docs/numbers/section4.json, and renders the tables and the link paragraph from that
JSON into the marked blocks of README.md and docs/src/results.md. The runs are seeded
simulations, so the figures do not depend on the machine: `--check` runs them again
and fails (exit 1, with the difference) when a page or the JSON no longer says what
the code gives. CI runs `--check`.

    cargo build --release -p tsmc-hil && python3 scripts/results.py [--check]
"""

import argparse
import difflib
import json
import pathlib
import subprocess
import sys
import tempfile

from pages import render

ROOT = pathlib.Path(__file__).resolve().parent.parent
NUMBERS = ROOT / "docs" / "numbers" / "section4.json"


def e(x, digits=2):
    """`5.23e-3`: `digits` after the point, the exponent as a person writes it."""
    m, x_exp = f"{x:.{digits}e}".split("e")
    return f"{m}e{int(x_exp)}"


def e1(x):
    return e(x, 1)


def pct(x):
    return f"{100 * x:.1f} %"


def run(binary, out, *args):
    done = subprocess.run(
        [str(binary), *args, "--quiet", "--no-plots", "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        sys.exit(f"results: {' '.join(args) or 'run'} failed ({done.returncode}):\n{done.stderr}")


def joints(summary):
    keys = [
        "max_abs_error_after_1s",
        "rms_error_after_5s",
        "near_zero_fraction_after_5s",
        "settle_time_1e3",
        "settle_time_1e4",
        "max_abs_torque",
        "torque_total_variation",
        "sliding_condition_fraction",
    ]
    return [{k: j[k] for k in keys} for j in summary["joints"]]


def measure(binary):
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        run(binary, tmp / "uart")
        run(binary, tmp / "ideal", "--link", "ideal")
        run(binary, tmp / "compare", "compare")
        uart = json.loads((tmp / "uart" / "summary.json").read_text())
        ideal = json.loads((tmp / "ideal" / "summary.json").read_text())
        cmp = json.loads((tmp / "compare" / "compare.json").read_text())
        arms = {}
        for arm in ARMS:
            run(binary, tmp / arm, "--scenario", f"scenarios/{arm}.toml")
            arms[arm] = json.loads((tmp / arm / "summary.json").read_text())
        # the Panda on its base parameter set, the same gains
        run(binary, tmp / "panda-base", "--scenario", "scenarios/panda.toml", "--set", 'arm.parameter_set="base"')
        arms["panda-base"] = json.loads((tmp / "panda-base" / "summary.json").read_text())
    link = uart["link_stats"]
    side = lambda s: {
        "joints": joints(s),
        "parameter_error_initial": s["parameter_error_initial"],
        "parameter_error_final": s["parameter_error_final"],
        "duration": s["duration"],
    }
    return {
        "what": "tsmc-hil on scenarios/section4.toml (f32 controller, 60 s); `compare` on the ideal link; scenarios/{panda,ur5,iiwa}.toml (20 s, f64). Seeded: the same on every machine.",
        "written_by": "scripts/results.py",
        "uart": side(uart),
        "ideal": side(ideal),
        "link": {k: link[k] for k in [
            "frames_up", "frames_down", "bytes_up", "bytes_down", "utilisation_up",
            "utilisation_down", "latency_p50", "latency_p99", "latency_max",
            "deadline_misses", "node_crc_errors", "node_decode_errors",
            "host_decode_errors", "watchdog_trips"]},
        "compare": [
            {"law": s["law"], "rho": s["controller"]["rho"], **side(s)} for s in cmp["runs"]
        ],
        "no_adaptation_tries": cmp["no_adaptation_tries"],
        "arms": {arm: {"joints": joints(a), "duration": a["duration"], "status": a["status"]}
                 for arm, a in arms.items()},
    }


def pair(js, key, f):
    return " / ".join(f(j[key]) if j[key] is not None else "never" for j in js)


def section4_table(n):
    u, i = n["uart"]["joints"], n["ideal"]["joints"]
    rows = [
        ("max \\|e\\| over t ≥ 1 s (rad)", "max_abs_error_after_1s", e),
        ("RMS e over t ≥ 5 s (rad)", "rms_error_after_5s", e),
        ("share of t ≥ 5 s with \\|e\\| < 1e-5 rad", "near_zero_fraction_after_5s", pct),
        ("\\|e\\| < 1e-3 for good after", "settle_time_1e3", lambda x: f"{x:.2f} s"),
        ("\\|e\\| < 1e-4 for good after", "settle_time_1e4", lambda x: f"{x:.2f} s"),
        ("max \\|τ\\| (N m)", "max_abs_torque", lambda x: f"{x:.2f}"),
        ("total variation of τ (N m, chattering index)", "torque_total_variation", lambda x: f"{x:.0f}"),
        ("sliding condition \\|(YÃ − D)_i\\| ≤ ρ_i held", "sliding_condition_fraction", pct),
    ]
    out = [
        "| per joint (joint 1 / joint 2) | through the emulated UART (default) | ideal link (`--link ideal`) |",
        "| --- | --- | --- |",
    ]
    for label, key, f in rows:
        out.append(f"| {label} | {pair(u, key, f)} | {pair(i, key, f)} |")
    a = lambda s: f"{s['parameter_error_initial']:.3f} → {s['parameter_error_final']:.3f}"
    out.append(f"| ‖Â − A‖ at 0 s → {n['uart']['duration']:.0f} s | {a(n['uart'])} | {a(n['ideal'])} |")
    return "\n".join(out)


def baselines_table(n):
    names = {"paper": "paper", "linear": "linear `p = r = 1`", "tracking-only": "tracking only `γ = 0`",
             "no-adaptation": "no adaptation `Γ = 0`"}
    runs = n["compare"]
    out = ["| (joint 1 / joint 2) | " + " | ".join(names[r["law"]] for r in runs) + " |",
           "| --- |" + " --- |" * len(runs)]
    first = lambda x: x[0] if isinstance(x, list) else x  # one a joint, or one for all
    rho = lambda r: f"{first(r['rho']):g}" + (" (chosen)" if r["law"] == "no-adaptation" else "")
    out.append("| switching gain ρ | " + " | ".join(rho(r) for r in runs) + " |")
    for label, key, f in [
        ("RMS e, t ≥ 5 s (rad)", "rms_error_after_5s", e),
        ("share with \\|e\\| < 1e-5", "near_zero_fraction_after_5s", pct),
        ("max \\|e\\|, t ≥ 1 s (rad)", "max_abs_error_after_1s", e1),
        ("total variation τ (N m)", "torque_total_variation", lambda x: f"{x:.0f}"),
    ]:
        out.append(f"| {label} | " + " | ".join(pair(r["joints"], key, f) for r in runs) + " |")
    out.append("| ‖Â − A‖ at the end | " + " | ".join(f"{r['parameter_error_final']:.3f}" for r in runs) + " |")
    return "\n".join(out)


def link_paragraph(n):
    l = n["link"]
    mb = lambda b: f"{b / 1e6:.2f} MB"
    lat = lambda x: f"{1e6 * x:.0f} µs"
    same = l["latency_p50"] == l["latency_p99"] == l["latency_max"]
    latency = (f"{lat(l['latency_p50'])} (p50 = p99 = max: no jitter configured)" if same else
               f"p50 {lat(l['latency_p50'])}, p99 {lat(l['latency_p99'])}, max {lat(l['latency_max'])}")
    errors = l["node_crc_errors"] + l["node_decode_errors"] + l["host_decode_errors"]
    return (
        f"Link statistics of the default run: {l['frames_up']:,} frames up ({mb(l['bytes_up'])}), "
        f"{l['frames_down']:,} down ({mb(l['bytes_down'])}: commands and a telemetry frame every "
        f"10 periods), wire utilisation {100 * l['utilisation_up']:.0f} % up and "
        f"{100 * l['utilisation_down']:.0f} % down, measurement-to-command latency {latency}, "
        f"{l['deadline_misses']} deadline misses, {errors} CRC or decode errors, "
        f"{l['watchdog_trips']} watchdog trips."
    )


def tries_sentence(n):
    paper = max(j["rms_error_after_5s"] for j in n["compare"][0]["joints"])
    tries = ", ".join(f"{t['rho']:g} → {e(t['rms_error'])}" for t in n["no_adaptation_tries"])
    matched = [t for t in n["no_adaptation_tries"] if t["rms_error"] <= paper]
    verdict = (f"ρ = {matched[0]['rho']:g} was the first to match it." if matched else
               "None matched: the one with the smallest error was kept.")
    return (f"Tried (ρ → worse-joint RMS e over t ≥ 5 s, rad): {tries}; the paper law's is "
            f"{e(paper)}. {verdict}")


ARMS = ["panda", "ur5", "iiwa"]


def arms_table(n):
    names = {"panda": "Panda", "ur5": "UR5", "iiwa": "iiwa"}

    def worst(js, key, f, largest=True):
        vals = [(j[key], k) for k, j in enumerate(js) if j[key] is not None]
        v, k = (max if largest else min)(vals)
        return f"{f(v)} (joint {k + 1})"

    out = [
        "| arm | max \\|e\\|, t ≥ 1 s (rad) | RMS e, t ≥ 5 s (rad) | sliding condition held | max \\|τ\\| (N m) |",
        "| --- | --- | --- | --- | --- |",
    ]
    for arm in ARMS:
        a = n["arms"][arm]
        js = a["joints"]
        out.append(
            f"| {names[arm]} | {worst(js, 'max_abs_error_after_1s', e1)} | {worst(js, 'rms_error_after_5s', e1)} "
            f"| {worst(js, 'sliding_condition_fraction', pct, largest=False)} "
            f"| {worst(js, 'max_abs_torque', lambda x: f'{x:.1f}')} |"
        )
    return "\n".join(out) + "\n\nThe worst joint of each (joints numbered from the base), 20 s of each shipped scenario."


def panda_base_sentence(n):
    b, f = n["arms"]["panda-base"]["joints"], n["arms"]["panda"]["joints"]
    w = lambda js, key, largest=True: (max if largest else min)(j[key] for j in js)
    return (
        f"On the Panda, 20 s, the same gains, the base set against the full set (worst joint): "
        f"max \\|e\\| after 1 s {e1(w(b, 'max_abs_error_after_1s'))} rad ({e1(w(f, 'max_abs_error_after_1s'))}), "
        f"RMS after 5 s {e1(w(b, 'rms_error_after_5s'))} rad ({e1(w(f, 'rms_error_after_5s'))}), the sliding "
        f"condition held {pct(w(b, 'sliding_condition_fraction', False))} "
        f"({pct(w(f, 'sliding_condition_fraction', False))})."
    )


# (file, opening marker, closing marker, renderer)
BLOCKS = [
    ("README.md", "<!-- ANCHOR: section4 -->", "<!-- ANCHOR_END: section4 -->", section4_table),
    ("docs/src/results.md", "<!-- numbers: link -->", "<!-- /numbers -->", link_paragraph),
    ("docs/src/results.md", "<!-- numbers: baselines -->", "<!-- /numbers -->", baselines_table),
    ("docs/src/results.md", "<!-- numbers: tries -->", "<!-- /numbers -->", tries_sentence),
    ("docs/src/arms.md", "<!-- numbers: arms -->", "<!-- /numbers -->", arms_table),
    ("docs/src/arms.md", "<!-- numbers: panda-base -->", "<!-- /numbers -->", panda_base_sentence),
]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="fail if a page or the JSON is stale")
    ap.add_argument("--bin", default=str(ROOT / "target" / "release" / "tsmc-hil"))
    a = ap.parse_args()
    numbers = measure(pathlib.Path(a.bin))
    json_text = json.dumps(numbers, indent=2, ensure_ascii=False) + "\n"
    pages = {}
    for file, start, end, f in BLOCKS:
        text = pages.get(file, (ROOT / file).read_text())
        pages[file] = render(text, start, end, f(numbers), file)
    stale = []
    if NUMBERS.exists() and NUMBERS.read_text() != json_text or not NUMBERS.exists():
        stale.append((NUMBERS.relative_to(ROOT), NUMBERS.read_text() if NUMBERS.exists() else "", json_text))
    for file, text in pages.items():
        old = (ROOT / file).read_text()
        if old != text:
            stale.append((file, old, text))
    if a.check:
        for file, old, new in stale:
            sys.stdout.writelines(difflib.unified_diff(
                old.splitlines(True), new.splitlines(True), f"{file} (as committed)", f"{file} (as measured)"))
        if stale:
            sys.exit(f"results: {len(stale)} file(s) stale; run scripts/results.py and commit")
        print("results: README.md, docs/src/results.md, docs/src/arms.md and docs/numbers/section4.json are current")
        return
    NUMBERS.write_text(json_text)
    for file, text in pages.items():
        (ROOT / file).write_text(text)
    print(f"results: wrote {NUMBERS.relative_to(ROOT)}, {', '.join(pages)}")


if __name__ == "__main__":
    main()
