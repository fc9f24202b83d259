"""MuJoCo as a second plant: the Panda's closed loop, tsmc's controller (``tsmc.Controller``
from ``scenarios/panda.toml``) against an ``MjModel`` loaded from the same URDF, compared
with tsmc's own plant (``tsmc.simulate`` on the ideal link).

Both plants integrate the same rigid-body equations with RK4 at the same step (MuJoCo's
``mjINT_RK4`` at 0.5 ms; tsmc's plant at ``plant.max_substep``, set to the same), the
torque held over each 1 ms period, the URDF's joint damping as viscous friction, no
armature, no contact. What differs is how each computes ``M`` and the bias (MuJoCo's
CRB and RNE in world coordinates, tsmc's CRBA and RNEA in body coordinates): about
1e-15 relative a step. The closed loop amplifies such differences wherever the
switching term's boundary layer is steep (ρ/φ up to 400 N m per rad/s), so the two
runs agree closely, not to the bit: 5.5e-13 rad apart at most over the 2 s (measured,
2-core Xeon, MuJoCo 4.2 from PyPI). The bound, 1e-9 rad, leaves three orders for
rounding to grow differently elsewhere and is six below a modelling difference (a 1 %
mass error moves the trajectories by ~1e-3 rad).
The fingers are fixed in the URDF given to MuJoCo, as tsmc locks them at 0.
"""

from __future__ import annotations

import pathlib

import mujoco
import numpy as np

import tsmc

ROOT = pathlib.Path(__file__).resolve().parents[2]


def mujoco_panda(tmp_path):
    text = (ROOT / "robots" / "panda.urdf").read_text()
    for j in ("panda_finger_joint1", "panda_finger_joint2"):
        text = text.replace(f'<joint name="{j}" type="prismatic"', f'<joint name="{j}" type="fixed"')
    path = tmp_path / "panda_fixed_fingers.urdf"
    path.write_text(text)
    m = mujoco.MjModel.from_xml_path(str(path))
    assert m.nv == 7
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    m.opt.timestep = 5e-4
    return m


def test_panda_closed_loop_in_mujoco_matches_tsmc_plant(tmp_path):
    duration, period, substeps = 2.0, 1e-3, 2
    s = tsmc.Scenario.load(ROOT / "scenarios" / "panda.toml").with_(duration=duration, plant__max_substep=period / substeps)
    ours = tsmc.simulate(s, link="ideal")
    assert ours.status == "ok"

    m = mujoco_panda(tmp_path)
    d = mujoco.MjData(m)
    q0 = np.array([0.1, -0.685, 0.1, -2.256, 0.1, 1.671, 0.885])
    d.qpos[:] = q0
    d.qvel[:] = 0.0
    ctl = tsmc.Controller(s)
    limit = np.array([87.0] * 4 + [12.0] * 3)
    steps = int(round(duration / period))
    q_mj = np.empty((steps, 7))
    for k in range(steps):
        q_mj[k] = d.qpos
        tau = ctl.step(d.qpos.copy(), d.qvel.copy(), k * period, period)
        d.qfrc_applied[:] = np.clip(tau, -limit, limit)
        for _ in range(substeps):
            mujoco.mj_step(m, d)
    e_ours = ours.e
    q_des = np.array([ctl.reference(k * period)[0] for k in range(steps)])
    e_mj = q_mj - q_des
    gap = np.abs(e_mj - e_ours[:steps]).max()
    # both track: the errors fall from 0.1 rad below 1e-2 within the 2 s
    assert np.abs(e_mj[-1]).max() < 1e-2 and np.abs(e_ours[steps - 1]).max() < 1e-2
    assert gap < 1e-9, f"MuJoCo and tsmc's plant differ by {gap:.3e} rad"
