"""Adapters from :class:`tsmc.Controller` to the simulators users already have.

- :func:`as_nlsys`: a discrete-time python-control system (``control.nlsys`` with
  ``dt = Ts``): inputs ``q, qd, q_des, qd_des, qdd_des`` (5N), output the torque (N);
  its state is the controller's own (kept inside, updated once at each sample
  instant ``k·Ts``, however often python-control evaluates the output there), so the
  ``nlsys`` state is empty. Zero-order hold: the torque holds between samples.
- :func:`fdyn`: the controller in closed loop with a Robotics Toolbox for Python robot,
  sampled as a drive samples: once a period it steps on the state at ``k·Ts`` and the
  robot's own ``fdyn`` integrates the period under that torque held (one ``fdyn`` call a
  period, so the adaptive integrator never straddles a sample).
- :func:`torque_callback`: a ``torque(robot, t, q, qd)`` callback for one
  ``robot.fdyn(T, q0, torque_callback)`` over the whole run: the controller steps at the
  first call at or after each ``t = k·Ts`` and the torque is held in between. An adaptive
  integrator (RK45, the default) may make that first call on a trial state it then
  rejects, so the controller can step on a state the arm never had: use :func:`fdyn`
  for a faithful sampled loop, this callback where the integrator's steps are fixed.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Optional

import numpy as np

from . import Controller


def as_nlsys(controller: Controller, dt: float, name: str = "tsmc") -> Any:
    """A python-control ``NonlinearIOSystem`` (discrete time, ``dt`` = the control
    period) that steps ``controller`` once a sample. Needs ``pip install control``."""
    import control as ct

    n = controller.joints
    names = [f"{g}{j + 1}" for g in ("q", "qd", "q_des", "qd_des", "qdd_des") for j in range(n)]

    held: dict = {"k": None, "tau": None}

    def output(t: float, x: Any, u: Any, params: Any = None) -> np.ndarray:
        # one step a sample: python-control may evaluate the output more than once at
        # the same instant; the later calls return the same torque
        k = int(round(t / dt))
        if held["k"] != k:
            u = np.asarray(u, dtype=float)
            parts = [u[i * n:(i + 1) * n] for i in range(5)]
            held["tau"] = controller.step_ref(*parts, dt)
            held["k"] = k
        return held["tau"]

    return ct.nlsys(
        None,
        output,
        inputs=names,
        outputs=[f"tau{j + 1}" for j in range(n)],
        dt=dt,
        name=name,
    )


def torque_callback(controller: Controller, dt: float) -> Callable[..., np.ndarray]:
    """A ``torque(robot, t, q, qd)`` callback for RTB's ``fdyn``: steps ``controller``
    (against its scenario's reference) once at each ``k·dt`` and holds the torque."""
    state: dict = {"last": None, "tau": None}

    def torque(robot: Any, t: float, q: Any, qd: Any) -> np.ndarray:
        k = int(math.floor(t / dt + 1e-9))  # the latest sample instant at or before t
        if state["last"] is None or k > state["last"]:
            gap = dt if state["last"] is None else (k - state["last"]) * dt
            state["tau"] = controller.step(q, qd, t=k * dt, dt=gap)
            state["last"] = k
        return state["tau"]

    return torque


def fdyn(robot: Any, controller: Controller, T: float, q0: Any, qd0: Any = None, dt: float = 1e-3) -> Any:
    """Runs ``controller`` on a Robotics Toolbox robot for ``T`` s, sampled every ``dt``:
    at ``t = k·dt`` the controller steps on the robot's state, then ``robot.fdyn(dt, q, Q,
    qd0=qd)`` integrates one period under that torque held. Returns ``(t, q, qd, tau)``:
    the sample times (``K + 1`` of them, ``0 … K·dt``), the states at them and the torque
    applied from each (NaN after the last)."""
    from .errors import InputError

    for name, x in (("dt", dt), ("T", T)):
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not (math.isfinite(x) and x > 0):
            raise InputError(f"`{name}`: {x!r} given, must be > 0 and finite", name)
    steps = int(round(T / dt))
    if steps < 1:
        raise InputError(f"`T`: {T!r} given, must be at least one period dt = {dt!r}", "T")
    n = robot.n

    def state(name: str, x: Any) -> np.ndarray:
        try:
            v = np.array(x, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"`{name}`: {x!r} given, must be {n} numbers", name) from None
        if v.shape != (n,):
            raise InputError(f"`{name}`: shape {v.shape} given, must be ({n},): the robot's joints", name)
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            raise InputError(f"`{name}[{bad[0]}]`: {v[bad[0]]} given, must be finite", f"{name}[{bad[0]}]")
        return v

    q = state("q0", q0)
    qd = np.zeros(n) if qd0 is None else state("qd0", qd0)
    ts = np.arange(steps + 1) * dt
    qs, qds, taus = [q.copy()], [qd.copy()], []
    for k in range(steps):
        tau = np.asarray(controller.step(q, qd, t=k * dt, dt=dt), dtype=float)
        # held through the period, whatever state the integrator evaluates
        r = robot.fdyn(dt, q, Q=lambda robot, t, q_, qd_: tau, qd0=qd)
        q, qd = np.array(r.q[-1], dtype=float), np.array(r.qd[-1], dtype=float)
        qs.append(q.copy())
        qds.append(qd.copy())
        taus.append(tau)
    taus.append(np.full(n, np.nan))
    return ts, np.array(qs), np.array(qds), np.array(taus)
