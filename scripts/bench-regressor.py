#!/usr/bin/env python3
"""The torque regressor from Python: tsmc's (``tsmc.Model.regressor``) against
Pinocchio's ``computeJointTorqueRegressor`` on the same arm, both called from Python in
one run, interleaved, on the same states; prints the median of each, in µs a call.

    python scripts/bench-regressor.py          # needs the package's test extra (pin)
"""

from __future__ import annotations

import pathlib
import statistics
import time

import numpy as np
import pinocchio as pin

import tsmc

ROOT = pathlib.Path(__file__).resolve().parent.parent
ARMS = {"ur5": None, "panda": [f"panda_joint{i}" for i in range(1, 8)]}


def main() -> None:
    for name, joints in ARMS.items():
        ours = tsmc.Model.from_urdf(ROOT / "robots" / f"{name}.urdf", joints=joints)
        full = pin.buildModelFromUrdf(str(ROOT / "robots" / f"{name}.urdf"))
        lock = [] if joints is None else [full.getJointId(n) for n in full.names[1:] if n not in joints]
        model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
        data = model.createData()
        rng = np.random.default_rng(0)
        states = [tuple(rng.uniform(-1, 1, ours.n) for _ in range(3)) for _ in range(200)]
        t_ours, t_pin = [], []
        for _ in range(25):
            start = time.perf_counter()
            for q, v, a in states:
                ours.regressor(q, v, v, a)
            t_ours.append((time.perf_counter() - start) / len(states))
            start = time.perf_counter()
            for q, v, a in states:
                pin.computeJointTorqueRegressor(model, data, q, v, a)
            t_pin.append((time.perf_counter() - start) / len(states))
        mo, mp = statistics.median(t_ours) * 1e6, statistics.median(t_pin) * 1e6
        print(f"{name}: tsmc {mo:.2f} µs, Pinocchio {mp:.2f} µs a call (median of 25 × 200; ratio {mo / mp:.2f})")


if __name__ == "__main__":
    main()
