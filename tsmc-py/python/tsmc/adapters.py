"""Adapters from :class:`tsmc.Controller` to the simulators users already have.

- :func:`as_nlsys`: a discrete-time python-control system (``control.nlsys`` with
  ``dt = Ts``): inputs ``q, qd, q_des, qd_des, qdd_des`` (5N), output the torque (N);
  its state is the controller's own (kept inside, updated once at each sample
  instant ``k·Ts``, however often python-control evaluates the output there), so the
  ``nlsys`` state is empty. Zero-order hold: the torque holds between samples.
- :func:`torque_callback`: a ``torque(robot, t, q, qd)`` callback for Robotics Toolbox
  for Python's ``robot.fdyn(T, q0, torque_callback)``: the controller steps only at
  ``t = k·Ts`` (the first call at or after each sample instant) and the torque is held
  in between, as a real drive's zero-order hold does, however often the integrator calls.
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
