"""The URDF arms against Pinocchio, an independent implementation of the same rigid-body
quantities: for the UR5, the Panda (its seven arm joints; the fingers locked at 0, as
Pinocchio's reduced model locks them) and the iiwa, at random states,

- the parameters (``Inertia.toDynamicParameters`` of each joint's body, fixed links
  merged) and the torque regressor (``computeJointTorqueRegressor``, ``q̇r = q̇``),
- ``M`` (CRBA), ``G``, ``C`` (``computeCoriolisMatrix``) and ``C q̇r`` through ``Y``,
- the energy regressor (kinetic plus potential),
- the forward dynamics (ABA).

Tolerance: relative 1e-9 of the largest entry compared (and absolute 1e-9 below 1).
Both sides are f64 recursions over the same seven frames with different operation
orders (tsmc: body-frame rotation–translation pairs, Plücker 6×6 matrices and dual
numbers in the plant; Pinocchio: world-frame spatial algebra); each output has a few
hundred roundings, ~1e-13 relative, and the check of 1e-9 sits four orders above that
while any wrong sign, factor or index changes an entry by a parameter's size
(≥ 1e-4 relative for these arms).
"""

from __future__ import annotations

import pathlib

import numpy as np
import pinocchio as pin
import pytest

import tsmc

ROOT = pathlib.Path(__file__).resolve().parents[2]
ROBOTS = ROOT / "robots"
ARMS = {
    "ur5": None,
    "panda": [f"panda_joint{i}" for i in range(1, 8)],
    "iiwa": None,
}
RTOL = 1e-9


def close(ours, theirs, what):
    ours, theirs = np.asarray(ours), np.asarray(theirs)
    assert ours.shape == theirs.shape, (what, ours.shape, theirs.shape)
    scale = max(1.0, float(np.abs(theirs).max()))
    err = float(np.abs(ours - theirs).max())
    assert err <= RTOL * scale, f"{what}: max |Δ| {err:.3e} at scale {scale:.3e}"


def pinocchio_model(name, joints):
    full = pin.buildModelFromUrdf(str(ROBOTS / f"{name}.urdf"))
    if joints is None:
        return full
    lock = [full.getJointId(n) for n in full.names[1:] if n not in joints]
    return pin.buildReducedModel(full, lock, pin.neutral(full))


@pytest.fixture(params=sorted(ARMS), scope="module")
def arm(request):
    name = request.param
    ours = tsmc.Model.from_urdf(ROBOTS / f"{name}.urdf", joints=ARMS[name])
    with_friction = tsmc.Model.from_urdf(ROBOTS / f"{name}.urdf", joints=ARMS[name], friction=True)
    theirs = pinocchio_model(name, ARMS[name])
    assert list(theirs.names[1:]) == ours.joint_names
    return name, ours, with_friction, theirs


def states(n, count=25, seed=1):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield (rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n), rng.uniform(-2, 2, n), rng.uniform(-4, 4, n))


def test_parameters_are_pinocchios(arm):
    _, ours, _, theirs = arm
    want = np.concatenate([theirs.inertias[i].toDynamicParameters() for i in range(1, theirs.njoints)])
    close(ours.parameters(), want, "A")


def test_torque_regressor_and_dynamics(arm):
    name, ours, with_friction, theirs = arm
    data = theirs.createData()
    a = ours.parameters()
    damping = with_friction.parameters()[10 * ours.n : 11 * ours.n]
    for q, v, vr, acc in states(ours.n):
        y = ours.regressor(q, v, v, acc)
        close(y, pin.computeJointTorqueRegressor(theirs, data, q, v, acc), f"{name} Y")
        close(y @ a, pin.rnea(theirs, data, q, v, acc), f"{name} Y·A against RNEA")
        m = pin.crba(theirs, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        close(ours.mass_matrix(q), m, f"{name} M")
        close(ours.gravity(q), pin.computeGeneralizedGravity(theirs, data, q), f"{name} G")
        c = pin.computeCoriolisMatrix(theirs, data, q, v)
        close(ours.coriolis(q, v), c, f"{name} C")
        # the controller's Slotine–Li form with q̇r ≠ q̇ uses the same C
        yr = ours.regressor(q, v, vr, np.zeros(ours.n)) @ a
        close(yr, c @ vr + pin.computeGeneralizedGravity(theirs, data, q), f"{name} C q̇r")
        tau = pin.rnea(theirs, data, q, v, acc)
        # ours subtracts the URDF's viscous damping; Pinocchio's ABA has none
        close(ours.forward_dynamics(q, v, tau), pin.aba(theirs, data, q, v, tau - damping * v), f"{name} ABA")


def test_energy_regressor(arm):
    name, ours, _, theirs = arm
    data = theirs.createData()
    for q, v, _, _ in states(ours.n, seed=2):
        want = pin.computeKineticEnergyRegressor(theirs, data, q, v) + pin.computePotentialEnergyRegressor(
            theirs, data, q
        )
        close(ours.energy_regressor(q, v), want, f"{name} energy regressor")
        e = ours.energy_regressor(q, v) @ ours.parameters()
        close(e, pin.computeKineticEnergy(theirs, data, q, v) + pin.computePotentialEnergy(theirs, data, q), f"{name} E")


def test_base_parameters_reproduce_the_dynamics(arm):
    name, ours, _, _ = arm
    b = ours.base_parameters()
    names = ours.parameter_names
    idx = [names.index(n) for n in b.independent]
    assert len(b.independent) + len(b.dependent) == len(names)
    assert len(b.independent) < len(names), "a fixed-base arm always has unidentifiable parameters"
    for q, v, vr, acc in states(ours.n, count=10, seed=3):
        y = ours.regressor(q, v, vr, acc)
        close(y[:, idx] @ b.values, y @ ours.parameters(), f"{name} Y_b A_b")
    # the first joint turns about the base's vertical: its body's mass, and first
    # moment along the axis, never enter the dynamics
    first = ours.parameter_names[0].split(".")[0]
    assert f"{first}.m" in b.without_effect


def test_bad_urdf_names_the_element(tmp_path):
    bad = tmp_path / "bad.urdf"
    text = (ROBOTS / "ur5.urdf").read_text().replace('<mass value="3.7"', '<mass value="-3.7"', 1)
    bad.write_text(text)
    with pytest.raises(tsmc.UrdfError, match=r'bad.urdf:\d+:\d+: <mass> of link "shoulder_link": value=-3.7 must be ≥ 0'):
        tsmc.Model.from_urdf(bad)
    with pytest.raises(FileNotFoundError):
        tsmc.Model.from_urdf(tmp_path / "missing.urdf")
    with pytest.raises(tsmc.UrdfError) as e:
        tsmc.Model.from_urdf(ROBOTS / "ur5.urdf", joints=["shoulder_pan_joint", "elbow"])
    assert e.value.field == "arm.joints[1]"
