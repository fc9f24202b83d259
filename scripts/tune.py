"""The tuned-gains result of the README: the paper's law with its gains against gains
tuned by tsmc.tune (NSGA-II, tracking held on every plant as the constraint), for Section
4's arm and the three-link arm, scored on held-out perturbed plants (another seed than
the tuning's). Writes docs/src/figures/pareto_<arm>.png and prints the table rows.

    python scripts/tune.py            # about two minutes on 2 cores
"""

from __future__ import annotations

import math
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import optuna  # noqa: E402

import tsmc  # noqa: E402
from tsmc.tuning import score  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
SAMPLE = {"arm.m1": "relative:±20%", "arm.m2": "relative:±20%", "plant.coulomb": "uniform:0:0.2"}
SPACE = {
    "controller.rho": ("log", 0.01, 1.0),
    "controller.k": ("log", 0.3, 10.0),
    "controller.lambda": ("log", 2.0, 40.0),
    "controller.gamma": ("log", 0.01, 1.0),
}
PAPER = {"controller.rho": 0.1, "controller.k": 1.5, "controller.lambda": 10.0, "controller.gamma": 0.1}



def one(name: str, scenario: tsmc.Scenario, sample: dict, trials: int) -> list:
    tune_plants = {"sample": sample, "n": 8, "seed": 1}
    held_out = {"sample": sample, "n": 32, "seed": 2}
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = tsmc.tune(scenario, space=SPACE, robust=tune_plants, n_trials=trials, enqueue=[PAPER], seed=0)
    feasible = [t for t in study.trials if t.values and all(math.isfinite(v) for v in t.values)]
    front = study.best_trials
    paper_t = study.trials[0]
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.scatter([t.values[1] for t in feasible], [t.values[0] for t in feasible], s=10, c="0.6", label="feasible trials")
    ax.scatter([t.values[1] for t in front], [t.values[0] for t in front], s=22, c="C0", label="Pareto front")
    ax.scatter([paper_t.values[1]], [paper_t.values[0]], s=60, marker="*", c="C3", label="paper's gains")
    ax.set_yscale("log")
    ax.set_xlabel("chattering: Σ total variation of τ (N m), mean over 8 plants")
    ax.set_ylabel("RMS e, worse joint, t ≥ 5 s (rad), mean")
    ax.set_title(f"{name}: {len(study.trials)} NSGA-II trials")
    ax.legend()
    out = ROOT / "docs" / "figures" / f"pareto_{name}.png"
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    # two ends of the front: the lowest RMS, the least chattering
    sharp = min(front, key=lambda t: t.values[0])
    calm = min(front, key=lambda t: t.values[1])
    rows = []
    for label, params in [("paper's gains", PAPER), ("tuned, lowest RMS on the front", sharp.params),
                          ("tuned, least chattering on the front", calm.params)]:
        (rms, chat), failed = score(scenario, params, held_out)
        gains = ", ".join(f"{k.split('.')[1]} {v:.3g}" for k, v in params.items())
        rows.append(f"| {name} | {label} ({gains}) | {rms:.3e} | {chat:.0f} | {32 - failed}/32 |")
    return rows


def main() -> None:
    s4 = tsmc.Scenario.section4().with_(duration=10.0, precision="f32")
    rows = one("section4", s4, SAMPLE, 60)
    three = tsmc.Scenario.load(ROOT / "scenarios" / "three_link.toml").with_(duration=10.0)
    rows += one("three_link", three, {"plant.coulomb": "uniform:0:0.2", "arm.g": "relative:±2%"}, 60)
    print("| arm | gains | RMS e (rad), mean of 32 held-out plants | chattering (N m) | tracking held |")
    print("| --- | --- | --- | --- | --- |")
    for r in rows:
        print(r)


if __name__ == "__main__":
    main()
