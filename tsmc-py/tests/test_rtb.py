"""The Robotics Toolbox for Python bridge, on the toolbox's own dynamics of the shipped
UR5 (its URDF read by the toolbox's loader, not ours)."""

import os
import warnings

import numpy as np

import tsmc
from conftest import ROOT


def _ur5():
    import roboticstoolbox as rtb  # in the test extra: a missing one fails, never skips

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # Robot.URDF: the loader still works
        return rtb.Robot.URDF(os.fspath(ROOT / "robots" / "ur5.urdf"))


def test_the_toolbox_reads_the_same_arm():
    """An independent reading of the URDF: the toolbox's gravity torque and mass matrix
    equal tsmc.Model's (1e-9 relative: two implementations of the same rigid-body sums
    in f64; seen 1e-14)."""
    robot = _ur5()
    joints = tsmc.Scenario.load(ROOT / "scenarios" / "ur5.toml").to_dict()["arm"].get("joints")
    m = tsmc.Model.from_urdf(ROOT / "robots" / "ur5.urdf", joints=joints)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, robot.n)
        g, M = m.gravity(q), m.mass_matrix(q)
        np.testing.assert_allclose(robot.gravload(q), g, rtol=1e-9, atol=1e-9 * np.abs(g).max())
        np.testing.assert_allclose(robot.inertia(q), M, rtol=1e-9, atol=1e-9 * np.abs(M).max())


def test_the_controller_tracks_on_the_toolbox_fdyn():
    """tsmc.adapters.fdyn: the UR5 scenario's controller sampled at 1 ms on the toolbox's
    own forward dynamics (its fdyn, one call a period): from the scenario's 0.1 rad
    initial error it converges (on this machine 0.1 → 1.7e-2 rad in 0.25 s; bound 0.05,
    3× that), and the torque it applied is the controller's at each sample."""
    robot = _ur5()
    s = tsmc.Scenario.load(ROOT / "scenarios" / "ur5.toml")
    d = s.to_dict()
    ctl, ref = tsmc.Controller(s), tsmc.Controller(s)
    t, q, qd, tau = tsmc.adapters.fdyn(robot, ctl, 0.25, d["initial"]["q"], dt=d["period"])
    assert t.shape == (251,) and q.shape == (251, 6) and tau.shape == (251, 6)
    q_des = np.array([ref.reference(x)[0] for x in t])
    e = np.abs(q - q_des).max(axis=1)
    assert abs(e[0] - 0.1) < 1e-12
    assert e[-1] < 0.05, e[-1]
    assert np.all(np.isfinite(q)) and np.all(np.isnan(tau[-1]))
    # the first torque is the controller's on the initial state
    np.testing.assert_array_equal(tau[0], ref.step(q[0], qd[0], t=0.0, dt=d["period"]))


def test_fdyn_refuses_bad_arguments_by_name():
    """Before any step: each bad argument an InputError naming it (the controller is
    not stepped, so a later good call starts from its first step)."""
    import pytest

    robot = _ur5()
    s = tsmc.Scenario.load(ROOT / "scenarios" / "ur5.toml")
    q0 = s.to_dict()["initial"]["q"]
    ctl = tsmc.Controller(s)
    cases = [
        (dict(T=0.0), "T"),
        (dict(T=float("nan")), "T"),
        (dict(T=1e-4), "T"),
        (dict(dt=-1e-3), "dt"),
        (dict(dt=True), "dt"),
        (dict(q0=[0.0] * 5), "q0"),
        (dict(q0="abc"), "q0"),
        (dict(q0=[0.0, 0.0, float("inf"), 0.0, 0.0, 0.0]), "q0[2]"),
        (dict(qd0=[[0.0] * 6]), "qd0"),
    ]
    for change, field in cases:
        args = dict(T=0.01, q0=q0, qd0=None, dt=1e-3) | change
        with pytest.raises(tsmc.InputError) as e:
            tsmc.adapters.fdyn(robot, ctl, **args)
        assert e.value.field == field, (change, str(e.value))
    assert ctl.last is None  # nothing stepped
