"""tsmc.Controller and tsmc.Plant: the closed loop from Python is the library's, bit for
bit; bad inputs are refused with their name and change nothing."""

from __future__ import annotations

import numpy as np
import pytest

import tsmc


def test_a_python_loop_reproduces_simulate_bit_for_bit():
    for precision in ("f32", "f64"):
        s = tsmc.Scenario.section4().with_(duration=1.0, precision=precision)
        r = tsmc.simulate(s)
        c, p = tsmc.Controller(s), tsmc.Plant(s)
        ts = 1e-3
        for k in range(len(r.t)):
            q_true, qd_true = p.state
            np.testing.assert_array_equal(q_true, r.q[k])
            q, qd = p.measure()
            # the runner's dt: whole microseconds between samples, times 1e-6
            tau = c.step(q, qd, t=k * ts, dt=1000 * 1e-6)
            np.testing.assert_array_equal(tau, r.tau[k])
            np.testing.assert_array_equal(c.last.s, r.s[k])
            p.apply(tau)
            p.advance_to((k + 1) * ts)
        np.testing.assert_array_equal(c.a_hat, r.a_hat[-1])


def test_bad_inputs_are_refused_by_name_and_change_nothing():
    s = tsmc.Scenario.section4()
    c = tsmc.Controller(s, precision="f64")
    ref = tsmc.Controller(s, precision="f64")
    q, qd = [0.1, -0.2], [0.0, 0.3]
    cases = [
        (dict(q=[np.nan, 0.0], qd=qd, t=0.0, dt=1e-3), "q[0]"),
        (dict(q=q, qd=[0.0, np.inf], t=0.0, dt=1e-3), "qd[1]"),
        (dict(q=[1e9, 0.0], qd=qd, t=0.0, dt=1e-3), "q[0]"),  # beyond the input limit
        (dict(q=[0.1], qd=qd, t=0.0, dt=1e-3), "q"),  # wrong length
        (dict(q=q, qd=qd, t=0.0, dt=0.0), "dt"),
        (dict(q=q, qd=qd, t=0.0, dt=-1e-3), "dt"),
        (dict(q=q, qd=qd, t=float("nan"), dt=1e-3), "t"),
        (dict(q=q, qd=qd, t=-1.0, dt=1e-3), "t"),
    ]
    for kwargs, field in cases:
        with pytest.raises(tsmc.InputError) as e:
            c.step(**kwargs)
        assert e.value.field == field, (kwargs, e.value)
        assert isinstance(e.value, ValueError)
        np.testing.assert_array_equal(c.a_hat, ref.a_hat)
    assert c.last is None
    # and then it steps exactly as one that never saw the bad inputs
    for k in range(5):
        np.testing.assert_array_equal(
            c.step(q, qd, t=k * 1e-3, dt=1e-3), ref.step(q, qd, t=k * 1e-3, dt=1e-3)
        )


def test_step_ref_equals_step_with_the_scenarios_reference():
    s = tsmc.Scenario.section4().with_(precision="f64")
    a, b = tsmc.Controller(s), tsmc.Controller(s)
    for k in range(20):
        t = k * 1e-3
        q, qd = np.array([0.6, 1.0]) + 0.01 * k, np.array([0.1, -0.1])
        np.testing.assert_array_equal(a.step(q, qd, t=t, dt=1e-3),
                                      b.step_ref(q, qd, *b.reference(t), dt=1e-3))
    assert a.last.e_f == b.last.e_f
    a.reset()
    np.testing.assert_array_equal(a.a_hat, s.to_dict()["controller"]["a_hat0"])


def test_the_output_parts_add_up_to_the_torque():
    c = tsmc.Controller(tsmc.Scenario.section4(), precision="f64")
    c.step([0.2, 0.9], [0.1, 0.0], t=0.0, dt=1e-3)
    tau = c.step([0.21, 0.91], [0.1, 0.0], t=1e-3, dt=1e-3)
    o = c.last
    # (5): T = T̂ − K S^r − P sgn(S) (no torque limit in Section 4)
    np.testing.assert_allclose(o.equivalent + o.sliding + o.switching, tau, rtol=0, atol=1e-12)
    assert set(o.flags) == {"first", "guarded", "saturated", "projected"}


def test_from_gains_builds_a_planar_controller():
    links = [dict(mass=1.0 + i, length=0.5, com=0.25, inertia=0.02, friction=0.1) for i in range(3)]
    c = tsmc.Controller.from_gains({"model": "planar", "g": 9.81, "links": links},
                                   a_hat0=[0.1] * 9, k=2.0, lambda_=5.0)
    assert (c.joints, c.parameters, c.precision) == (3, 9, "f64")
    tau = c.step_ref([0.0] * 3, [0.0] * 3, [0.1] * 3, [0.0] * 3, [0.0] * 3, dt=1e-3)
    assert tau.shape == (3,) and np.all(np.isfinite(tau))
    with pytest.raises(tsmc.ScenarioError) as e:
        tsmc.Controller.from_gains({"model": "planar", "g": 9.81, "links": links}, a_hat0=[0.1] * 8)
    assert e.value.field == "controller.a_hat0"


def test_plant_refuses_bad_steps_and_keeps_its_state():
    p = tsmc.Plant(tsmc.Scenario.section4())
    before = [a.copy() for a in p.state]
    for tau, dt, field in [([0.0], 1e-3, "tau"), ([np.nan, 0.0], 1e-3, "tau[0]"),
                           ([0.0, 0.0], 0.0, "dt"), ([0.0, 0.0], 2.0, "dt")]:
        with pytest.raises(tsmc.InputError) as e:
            p.step(tau, dt)
        assert e.value.field == field
    assert p.time == 0.0
    for a, b in zip(p.state, before):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(tsmc.InputError):
        p.advance_to(-1.0)


def test_plant_energy_balance_without_torque():
    # free motion with viscous friction only: energy never grows
    p = tsmc.Plant(tsmc.Scenario.section4().with_(initial__qd=[1.0, -1.0]))
    e = [p.energy]
    for _ in range(200):
        p.step([0.0, 0.0], 1e-3)
        e.append(p.energy)
    # RK4 at 1 ms on this arm: the energy error a step is far below 1e-9 J
    assert all(b <= a + 1e-9 for a, b in zip(e, e[1:]))
    assert e[-1] < e[0]


def test_adapters_hold_the_torque_between_samples():
    from tsmc.adapters import torque_callback

    s = tsmc.Scenario.section4().with_(precision="f64")
    c, ref = tsmc.Controller(s), tsmc.Controller(s)
    cb = torque_callback(c, 1e-3)
    q, qd = np.array([0.6, 1.1]), np.zeros(2)
    t0 = cb(None, 0.0, q, qd)
    np.testing.assert_array_equal(cb(None, 0.0004, q + 1.0, qd), t0)  # held
    t1 = cb(None, 0.001, q, qd)  # the next sample steps
    ref.step(q, qd, t=0.0, dt=1e-3)
    np.testing.assert_array_equal(t1, ref.step(q, qd, t=1e-3, dt=1e-3))


def test_as_nlsys_steps_once_a_sample():
    import control as ct
    from tsmc.adapters import as_nlsys

    s = tsmc.Scenario.section4().with_(precision="f64")
    sys = as_nlsys(tsmc.Controller(s), dt=1e-3)
    assert sys.dt == 1e-3 and sys.ninputs == 10 and sys.noutputs == 2
    c = tsmc.Controller(s)
    q, qd = [0.6, 1.1], [0.0, 0.0]
    qdes, qddes, qdddes = c.reference(0.0)
    u = np.concatenate([q, qd, qdes, qddes, qdddes])
    y = sys.output(0.0, [], u)
    np.testing.assert_array_equal(y, c.step(q, qd, t=0.0, dt=1e-3))


def test_nothing_non_finite_goes_in_so_nothing_non_finite_comes_out():
    s = tsmc.Scenario.section4()
    c, p = tsmc.Controller(s), tsmc.Plant(s)
    z = [0.0, 0.0]
    calls = [
        (lambda: p.mass_matrix([np.nan, 0.0]), "q[0]"),
        (lambda: p.gravity([0.0, np.inf]), "q[1]"),
        (lambda: p.coriolis(z, [-np.inf, 0.0]), "qd[0]"),
        (lambda: p.friction([0.0, np.nan]), "qd[1]"),
        (lambda: c.regressor(z, z, [np.nan, 0.0], z), "qd_r[0]"),
        (lambda: c.step_ref(z, z, z, z, [0.0, np.nan], dt=1e-3), "qdd_des[1]"),
        (lambda: c.reference(float("nan")), "t"),
        (lambda: c.reference(-1.0), "t"),
        (lambda: p.apply([np.inf, 0.0]), "tau[0]"),
    ]
    for call, field in calls:
        with pytest.raises(tsmc.InputError) as e:
            call()
        assert e.value.field == field, e.value
