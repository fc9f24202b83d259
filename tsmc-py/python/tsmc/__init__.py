"""tsmc: adaptive terminal sliding-mode control of robot arms, with composite adaptation
driven by the tracking error and an energy-based (filtered power) prediction error.

The Rust library behind the ``tsmc-hil`` command line, from Python:

>>> import tsmc
>>> s = tsmc.Scenario.section4().with_(duration=2.0)
>>> r = tsmc.simulate(s)                      # the ideal link; "emulated" for the UART
>>> r.status
'ok'
>>> r.e.shape                                 # (steps, joints): tracking error (rad)
(2000, 2)
>>> round(r.summary["duration"], 3)
2.0

- :class:`Scenario`: a validated experiment (TOML/dict in, TOML/dict out, picklable);
- :func:`simulate`: one run, results as numpy arrays (:class:`Result`);
- :class:`Controller`: the controller stepped from Python (your own simulator);
- :class:`Plant`: the simulated arm stepped from Python, with ``M``, ``C``, ``G``;
- :class:`Model`: a URDF arm's regressors, dynamics and base parameters;
- :mod:`tsmc.adapters`: python-control and Robotics Toolbox adapters;
- :mod:`tsmc.study`: grids and Monte-Carlo studies, here or on Dask, Ray, an executor;
- :func:`tune` (:mod:`tsmc.tuning`): gain tuning on Optuna over perturbed plants;
- :mod:`tsmc.errors`: the exceptions; each names the field at fault.
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from . import _tsmc
from .errors import (
    FirmwareError,
    InputError,
    LinkError,
    OutputError,
    RunFailed,
    ScenarioError,
    TsmcError,
    UrdfError,
)

__all__ = [
    "Scenario",
    "simulate",
    "Result",
    "Controller",
    "StepOutput",
    "Plant",
    "Model",
    "BaseParameters",
    "keys",
    "TsmcError",
    "ScenarioError",
    "InputError",
    "LinkError",
    "FirmwareError",
    "OutputError",
    "RunFailed",
    "UrdfError",
    "study",
    "adapters",
    "tune",
]


def _json(key: str, value: Any) -> str:
    """A Python value as JSON for the library (numpy scalars and arrays as lists)."""
    try:
        return json.dumps(value, allow_nan=False, default=_default)
    except ValueError:
        raise ScenarioError(
            f"scenario field `{key}`: {value!r} given, must be finite", key
        ) from None
    except TypeError as e:
        raise ScenarioError(f"scenario field `{key}`: {e}", key) from None


def _apply(inner: "_tsmc.Scenario", overrides: Mapping[str, Any]) -> "_tsmc.Scenario":
    """``inner`` with ``overrides`` (dotted keys) set and validated. A non-finite number
    goes as TOML text (``nan``, ``inf``), which JSON cannot carry, so that the library's
    own rule names the field."""
    pairs = []
    for key, value in overrides.items():
        if isinstance(value, np.generic):
            value = value.item()
        if isinstance(value, np.ndarray):
            value = value.tolist()
        spelled = _toml_if_not_finite(value)
        if spelled is not None:
            inner = inner.with_overrides([f"{key}={spelled}"])
            continue
        pairs.append((key, _json(key, value)))
    return inner.with_json_values(pairs) if pairs else inner


def _split_non_finite(d: Mapping[str, Any], prefix: str) -> Tuple[Dict[str, Any], List[str]]:
    """``d`` without the leaves that hold a non-finite number (which JSON cannot carry),
    and those leaves as ``key=TOML`` overrides, so that the library's own rule names
    them (``controller.k[1]``) when they are applied."""
    plain: Dict[str, Any] = {}
    spelled: List[str] = []
    for k, v in d.items():
        path = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, Mapping):
            plain[k], more = _split_non_finite(v, path)
            spelled += more
        elif isinstance(v, (list, tuple)) and v and all(isinstance(x, Mapping) for x in v):
            plain[k] = []
            for i, x in enumerate(v):
                p, more = _split_non_finite(x, f"{path}[{i}]")
                plain[k].append(p)
                spelled += more
        else:
            text = _toml_if_not_finite(v.tolist() if isinstance(v, np.ndarray) else v)
            if text is None:
                plain[k] = v
            else:
                spelled.append(f"{path}={text}")
    return plain, spelled


def _toml_if_not_finite(value: Any) -> Optional[str]:
    """A number, or a (nested) list of numbers, with a non-finite entry as TOML text
    (``nan``, ``[1.0, inf]``), which JSON cannot carry: the library's own rule then names
    the entry (``controller.k[1]``). ``None`` for anything else."""

    def spell(v: Any) -> Optional[str]:
        if isinstance(v, np.generic):
            v = v.item()
        if isinstance(v, bool) or not isinstance(v, (int, float, list, tuple)):
            return None
        if isinstance(v, (list, tuple)):
            parts = [spell(x) for x in v]
            return None if any(p is None for p in parts) else "[" + ", ".join(parts) + "]"
        if isinstance(v, float) and math.isnan(v):
            return "nan"
        if isinstance(v, float) and math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)

    def has_non_finite(v: Any) -> bool:
        if isinstance(v, (list, tuple)):
            return any(has_non_finite(x) for x in v)
        return isinstance(v, (float, np.floating)) and not math.isfinite(float(v))

    return spell(value) if has_non_finite(value) else None


def _default(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(f"{type(o).__name__} is not a scenario value")


def _key(name: str) -> str:
    """A keyword argument's name as a scenario key: ``controller__rho`` → ``controller.rho``."""
    return name.replace("__", ".")


class Scenario:
    """One experiment: the arm, the controller's law and gains, the reference, the plant,
    the sensor and the link, validated on every change.

    Build one with :meth:`section4`, :meth:`load`, :meth:`from_toml` or :meth:`from_dict`;
    change it with :meth:`set` (in place) or :meth:`with_` (a copy). A value that breaks
    a rule raises :class:`tsmc.ScenarioError` naming the field, and leaves the scenario as
    it was. ``tsmc.keys()`` lists every key with its unit, default and rule.

    >>> s = tsmc.Scenario.section4()
    >>> s.set("controller.rho", [0.2, 0.2])
    >>> s2 = s.with_(**{"arm.m2": 1.5}, duration=5.0)   # or arm__m2=1.5
    >>> s2.to_dict()["arm"]["m2"]
    1.5
    >>> s.with_(arm__m1=-2.0)
    Traceback (most recent call last):
    tsmc.errors.ScenarioError: scenario field `arm.m1`: -2 kg given, must be > 0 and finite
    """

    __slots__ = ("_inner",)

    def __init__(self, inner: "_tsmc.Scenario") -> None:
        if not isinstance(inner, _tsmc.Scenario):
            raise TypeError(
                "use Scenario.section4(), .load(path), .from_toml(text) or .from_dict(d)"
            )
        self._inner = inner

    @classmethod
    def section4(cls) -> "Scenario":
        """The paper's Section 4 experiment (the shipped ``scenarios/section4.toml``)."""
        return cls(_tsmc.Scenario.section4())

    @classmethod
    def load(cls, path: Any) -> "Scenario":
        """Reads a scenario TOML file."""
        return cls(_tsmc.Scenario.load(str(path)))

    @classmethod
    def from_toml(cls, text: str) -> "Scenario":
        """Parses scenario TOML text."""
        return cls(_tsmc.Scenario.from_toml(text))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Scenario":
        """A scenario from the same tree as its TOML, as a dict (what :meth:`to_dict` gives).
        An unknown key, a value of the wrong kind or a non-finite entry raises
        :class:`ScenarioError` naming it as written (``arm.mass2``, ``controller.k[1]``)."""
        plain, spelled = _split_non_finite(d, "")
        return cls(_tsmc.Scenario.from_json(json.dumps(plain, default=_default), spelled))

    def to_toml(self) -> str:
        """The scenario as TOML text (``from_toml`` of it gives an equal scenario)."""
        return self._inner.to_toml()

    def to_dict(self) -> Dict[str, Any]:
        """The scenario as a dict of the TOML tree."""
        return json.loads(self._inner.to_json())

    def set(self, key: str, value: Any) -> None:
        """Sets ``key`` (dotted, as in ``tsmc-hil --set``) to ``value`` and validates; on
        an error the scenario is unchanged."""
        self._inner = _apply(self._inner, {key: value})

    def with_(self, **overrides: Any) -> "Scenario":
        """A validated copy with ``overrides`` set (``arm__m2=1.5`` or ``**{"arm.m2": 1.5}``)."""
        return Scenario(_apply(self._inner, {_key(k): v for k, v in overrides.items()}))

    def with_overrides(self, overrides: Iterable[str]) -> "Scenario":
        """A copy with ``key=value`` strings applied, exactly as ``tsmc-hil --set`` does
        (values in TOML: ``controller.law=\"linear\"``, ``plant.coulomb=[0.2,0.2]``)."""
        return Scenario(self._inner.with_overrides(list(overrides)))

    @property
    def name(self) -> str:
        """The scenario's name."""
        return self._inner.name

    @property
    def joints(self) -> int:
        """Joints of the arm."""
        return self._inner.joints

    @property
    def parameters(self) -> int:
        """Parameters the controller estimates."""
        return self._inner.parameters

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Scenario) and self._inner == other._inner

    def __hash__(self) -> int:
        return hash(self.to_toml())

    def __reduce__(self) -> Tuple[Any, Tuple[str]]:
        # its state is its TOML: it travels to worker processes (multiprocessing, Dask, Ray)
        return (Scenario.from_toml, (self.to_toml(),))

    def __repr__(self) -> str:
        return f"Scenario(name={self.name!r}, joints={self.joints}, parameters={self.parameters})"


def keys() -> List[Dict[str, str]]:
    """Every scenario key with its unit, default, rule and description (``tsmc-hil keys``)."""
    return [
        {"key": k, "unit": u, "default": d, "rule": r, "doc": doc}
        for (k, u, d, r, doc) in _tsmc.keys()
    ]


@dataclass(frozen=True)
class Result:
    """A finished run. Arrays are numpy views of the run's own buffers (no copy):
    ``t`` is (steps,), the per-joint signals (steps, joints), ``a_hat`` (steps,
    parameters). ``summary`` is what the CLI writes to ``summary.json``.

    A run that stopped early (``status`` other than ``"ok"``: ``"diverged"``,
    ``"controller_refused"``, ``"link_failed"``, ``"timed_out"``, ``"interrupted"``)
    keeps what it had; :meth:`raise_for_status` turns it into :class:`tsmc.RunFailed`.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_des: np.ndarray
    qd_des: np.ndarray
    e: np.ndarray
    tau: np.ndarray
    s: np.ndarray
    e_f: np.ndarray
    a_hat: np.ndarray
    summary: Dict[str, Any] = field(repr=False)

    @property
    def status(self) -> str:
        """How the run ended: ``"ok"`` or the failure."""
        return self.summary["status"]

    @property
    def ok(self) -> bool:
        """Whether the run ended ``ok``."""
        return self.status == "ok"

    @property
    def link_stats(self) -> Optional[Dict[str, Any]]:
        """What crossed the emulated link (``None`` on the ideal link)."""
        return self.summary.get("link_stats")

    def raise_for_status(self) -> "Result":
        """Raises :class:`tsmc.RunFailed` unless the run ended ``ok``; returns ``self``."""
        if not self.ok:
            why = self.summary.get("status_reason") or ""
            at = self.summary.get("status_time")
            raise RunFailed(f"run {self.status}: {why} (at t = {at} s)", self.status)
        return self

    def to_pandas(self) -> "Any":
        """The trace as a ``pandas.DataFrame`` with the columns of ``trace.csv``
        (``t, q1…, qd1…, q_des1…, qd_des1…, e1…, tau1…, s1…, ef, a1…``); needs pandas."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Result.to_pandas needs pandas: pip install pandas") from e
        cols: Dict[str, np.ndarray] = {"t": self.t}
        for name in ("q", "qd", "q_des", "qd_des", "e", "tau", "s"):
            a = getattr(self, name)
            for j in range(a.shape[1]):
                cols[f"{name}{j + 1}"] = a[:, j]
        cols["ef"] = self.e_f
        for j in range(self.a_hat.shape[1]):
            cols[f"a{j + 1}"] = self.a_hat[:, j]
        return pd.DataFrame(cols)

    def plot(self, what: Sequence[str] = ("errors", "torques", "parameters")) -> List[Any]:
        """The paper's Figures 2–4 (tracking errors, torques, estimates against the true
        parameters) with matplotlib; returns the figures."""
        from ._plot import figures

        return figures(self, what)


def simulate(
    scenario: Scenario,
    link: str = "ideal",
    precision: Optional[str] = None,
    record_every: int = 1,
) -> Result:
    """Runs ``scenario`` and returns its :class:`Result` (bit-identical to the CLI's
    ``trace.csv`` and ``summary.json`` for the same scenario and link).

    ``link``: ``"ideal"`` (the controller stepped in place) or ``"emulated"`` (the
    controller node behind the scenario's emulated UART; ``"uart"`` is the same).
    ``precision``: ``"f32"`` or ``"f64"`` for the controller (default: the scenario's).
    ``record_every``: keep one trace row in this many periods (the scenario's
    ``decimate``).

    The GIL is released while the run goes: threads run in parallel.
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"simulate: scenario must be a tsmc.Scenario, not {type(scenario).__name__}")
    if isinstance(record_every, bool) or not isinstance(record_every, (int, np.integer)) or record_every < 1:
        raise InputError(
            f"`record_every`: {record_every!r} given, must be a whole number ≥ 1", "record_every"
        )
    over: Dict[str, Any] = {}
    if precision is not None:
        if precision not in ("f32", "f64"):
            raise InputError(f"`precision`: {precision!r} given, must be 'f32' or 'f64'", "precision")
        over["precision"] = precision
    if record_every != 1:
        over["decimate"] = int(record_every)
    s = scenario.with_(**over) if over else scenario
    d = _tsmc.simulate(s._inner, link)
    summary = json.loads(d.pop("summary_json"))
    for w in summary.get("warnings", []):
        warnings.warn(w, UserWarning, stacklevel=2)
    return Result(summary=summary, **d)


#: The parts of one controller step (``tsmc_core::Output``): ``torque``, ``equivalent``,
#: ``sliding``, ``switching``, ``error``, ``s``, ``qdd_r`` (arrays, made when read),
#: ``e_f``, ``y`` (floats) and ``flags`` (a dict: ``first``, ``guarded``, ``saturated``,
#: ``projected``).
StepOutput = _tsmc.StepOutput


_GAIN_DEFAULTS: Dict[str, Any] = {
    "law": "paper",
    "lambda": 10.0,
    "k": 1.5,
    "rho": 0.1,
    "adaptation": 0.5,
    "gamma": 0.1,
    "lambda_f": 10.0,
    "p": [13, 15],
    "r": [9, 11],
    "error_floor": 1e-6,
}


class Controller:
    """The paper's controller, stepped from Python: from a :class:`Scenario` (its law,
    gains, ``Â(0)``, arm model and precision), or from gains and an arm with
    :meth:`from_gains`.

    >>> c = tsmc.Controller(tsmc.Scenario.section4())
    >>> tau = c.step([0.1, -0.1], [0.0, 0.0], t=0.0, dt=1e-3)   # reference from the scenario
    >>> tau.shape, c.last.s.shape
    ((2,), (2,))

    A bad input raises :class:`tsmc.InputError` naming it (``q[0]``, ``dt``) and leaves
    the controller's state unchanged.
    """

    def __init__(self, scenario: Scenario, precision: Optional[str] = None) -> None:
        if precision is not None:
            scenario = scenario.with_(precision=precision)
        self._c = _tsmc.Controller(scenario._inner)

    @classmethod
    def from_gains(
        cls,
        arm: Mapping[str, Any],
        a_hat0: Sequence[float],
        precision: str = "f64",
        period: float = 1e-3,
        **gains: Any,
    ) -> "Controller":
        """A controller for ``arm`` (a scenario's ``[arm]`` table as a dict: ``{"model":
        "two-link", "m1": ...}`` or ``{"model": "planar", "g": 9.81, "links": [{"mass":
        ..., "length": ..., "com": ..., "inertia": ..., "friction": ...}, ...]}``) with
        ``Â(0) = a_hat0`` and the gains given (``lambda_``/``lambda``, ``k``, ``rho``,
        ``adaptation``, ``gamma``, ``lambda_f``, ``p``, ``r``, ``law``, ...; the others
        Section 4's). Its scenario reference is ``Θd = 0``: step it with :meth:`step_ref`.
        """
        g = dict(_GAIN_DEFAULTS)
        for k, v in gains.items():
            g[k.rstrip("_")] = v
        g["a_hat0"] = list(a_hat0)
        n = 2 if arm.get("model") == "two-link" else len(arm.get("links", []))
        zeros = [[0.0, 0.0] for _ in range(max(n, 1))]
        d = {
            "name": "controller",
            "duration": max(period, 1.0),
            "period": period,
            "precision": precision,
            "decimate": 1,
            "controller": g,
            "arm": dict(arm),
            "initial": {"q": 0.0, "qd": 0.0},
            "reference": {"offset": 0.0, "amplitude": zeros, "omega": zeros, "phase": zeros},
            "plant": {"max_substep": period},
        }
        return cls(Scenario.from_dict(d))

    def step(self, q: Any, qd: Any, t: float, dt: float) -> np.ndarray:
        """One step on the measurement ``q``, ``qd`` (rad, rad/s) at session time ``t``
        (s), ``dt`` (s) after the previous step, tracking the scenario's reference at
        ``t``; returns the torque (N m)."""
        return self._c.step(q, qd, float(t), float(dt))

    def step_ref(self, q: Any, qd: Any, q_des: Any, qd_des: Any, qdd_des: Any, dt: float) -> np.ndarray:
        """One step with the reference ``Θd``, ``Θ̇d``, ``Θ̈d`` given; returns the torque."""
        return self._c.step_ref(q, qd, q_des, qd_des, qdd_des, float(dt))

    @property
    def last(self) -> Optional[StepOutput]:
        """The parts of the last successful step (``None`` before the first)."""
        return self._c.last

    def reference(self, t: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The scenario's ``Θd``, ``Θ̇d``, ``Θ̈d`` at ``t`` (as :meth:`step` uses it)."""
        q, qd, qdd = self._c.reference(float(t))
        return q, qd, qdd

    @property
    def a_hat(self) -> np.ndarray:
        """The estimates ``Â``."""
        return self._c.a_hat

    def reset(self) -> None:
        """Back to ``Â(0)``, the filters empty."""
        self._c.reset()

    def regressor(self, q: Any, qd: Any, qd_r: Any, qdd_r: Any) -> np.ndarray:
        """The model's torque regressor ``Y`` (joints × parameters): ``Y @ A = M q̈r + C q̇r + G + F``."""
        return self._c.regressor(q, qd, qd_r, qdd_r)

    @property
    def joints(self) -> int:
        """Joints ``N``."""
        return self._c.joints

    @property
    def parameters(self) -> int:
        """Parameters ``Q``."""
        return self._c.parameters

    @property
    def precision(self) -> str:
        """``"f32"`` or ``"f64"``."""
        return self._c.precision

    def __repr__(self) -> str:
        return f"Controller(joints={self.joints}, parameters={self.parameters}, precision={self.precision!r})"


class Plant:
    """The scenario's simulated arm (dynamics, friction, disturbance, payload, torque
    limits, sensor) at its initial state, stepped from Python.

    >>> p = tsmc.Plant(tsmc.Scenario.section4())
    >>> p.step([0.0, 0.0], 1e-3)          # hold zero torque for 1 ms
    >>> q, qd = p.state
    >>> p.mass_matrix(q).shape
    (2, 2)
    """

    def __init__(self, scenario: Scenario) -> None:
        self._p = _tsmc.Plant(scenario._inner)

    def step(self, tau: Any, dt: float) -> None:
        """Applies ``tau`` (N m) for ``dt`` seconds."""
        self._p.step(tau, float(dt))

    def apply(self, tau: Any) -> None:
        """Sets the torque held from now on (N m)."""
        self._p.apply(tau)

    def advance_to(self, t: float) -> None:
        """Integrates to simulated time ``t`` (s, at most 1 s ahead) under the held
        torque. ``apply`` then ``advance_to((k + 1) * Ts)`` is the closed loop exactly
        as :func:`simulate` drives it."""
        self._p.advance_to(float(t))

    @property
    def time(self) -> float:
        """Simulated time (s)."""
        return self._p.time

    @property
    def state(self) -> Tuple[np.ndarray, np.ndarray]:
        """The true ``(q, qd)``."""
        return self._p.state

    def measure(self) -> Tuple[np.ndarray, np.ndarray]:
        """A measurement ``(q, qd)`` through the scenario's sensor (noise advances)."""
        return self._p.measure()

    @property
    def torque(self) -> np.ndarray:
        """The torque being applied (after the actuator limit)."""
        return self._p.torque

    @property
    def energy(self) -> float:
        """Total mechanical energy (J)."""
        return self._p.energy

    def mass_matrix(self, q: Any) -> np.ndarray:
        """``M(q)``."""
        return self._p.mass_matrix(q)

    def coriolis(self, q: Any, qd: Any) -> np.ndarray:
        """``C(q, qd)`` (``Ṁ − 2C`` skew-symmetric)."""
        return self._p.coriolis(q, qd)

    def gravity(self, q: Any) -> np.ndarray:
        """``G(q)``."""
        return self._p.gravity(q)

    def friction(self, qd: Any) -> np.ndarray:
        """The modelled viscous friction ``F(qd)``."""
        return self._p.friction(qd)

    @property
    def parameters(self) -> np.ndarray:
        """The true parameter vector ``A`` of the controller's model."""
        return self._p.parameters

    @property
    def joints(self) -> int:
        """Joints ``N``."""
        return self._p.joints

    def __repr__(self) -> str:
        return f"Plant(joints={self.joints}, time={self.time})"


from . import study  # noqa: E402  (after the classes it uses)
from .tuning import tune  # noqa: E402


@dataclass(frozen=True)
class BaseParameters:
    """The base parameter set of a :class:`Model` (Gautier 1990): the parameters that
    motion identifies and the combinations they stand for.

    ``Y_b = Y[:, independent]`` and ``A_b = A[independent] + beta @ A[dependent]``, so
    ``Y_b @ A_b == Y @ A`` for every state.
    """

    independent: List[str]
    """The base set's parameters, by name (a subset of :attr:`Model.parameter_names`)."""
    dependent: List[str]
    """The others: each enters only through ``beta``."""
    beta: np.ndarray
    """``(len(independent), len(dependent))``."""
    values: np.ndarray
    """``A_b`` for the URDF's parameters."""
    combinations: List[str]
    """Each base parameter as the combination it is (``"l2.Izz + 0.01·l3.m"``)."""
    without_effect: List[str]
    """Dependent parameters that change nothing in the dynamics: no motion identifies them."""


class Model:
    """A URDF arm: the controller's regressors (``tsmc_core::spatial``) and the plant's
    dynamics (``tsmc_plant::SpatialArm``), over its controlled joints, base out.

    Parameters, ten a body in Pinocchio's order ``[m, m·cx, m·cy, m·cz, Ixx, Ixy, Iyy,
    Ixz, Iyz, Izz]`` (about the body frame's origin, body axes; fixed links merged into
    their body), then with ``friction=True`` each joint's viscous and then Coulomb
    coefficient.

    >>> m = tsmc.Model.from_urdf("robots/panda.urdf",
    ...                          joints=[f"panda_joint{i}" for i in range(1, 8)])
    >>> m.n, m.parameters().shape
    (7, (70,))
    >>> q = np.zeros(7)
    >>> y = m.regressor(q, q, q, q)             # at rest: Y·A is the gravity torque
    >>> bool(np.allclose(y @ m.parameters(), m.gravity(q), atol=1e-12))
    True
    """

    def __init__(self, inner: Any) -> None:
        self._m = inner

    @staticmethod
    def from_urdf(
        path: Any,
        joints: Optional[Sequence[str]] = None,
        locked: Optional[Mapping[str, float]] = None,
        friction: bool = False,
        gravity: Sequence[float] = (0.0, 0.0, -9.81),
    ) -> "Model":
        """The model of ``path``'s chain: ``joints`` controlled (default: every movable
        joint that mimics none), every other movable joint locked at ``locked[name]`` or
        0; ``gravity`` in the root link's frame. A bad file raises :class:`UrdfError`
        naming the element (:class:`~tsmc.errors.UrdfNotFoundError`, a
        ``FileNotFoundError``, for a missing one)."""
        import os

        return Model(
            _tsmc.Model.from_urdf(
                os.fspath(path),
                None if joints is None else [str(j) for j in joints],
                None if locked is None else {str(k): float(v) for k, v in locked.items()},
                bool(friction),
                [float(g) for g in gravity],
            )
        )

    @property
    def n(self) -> int:
        """The number of controlled joints."""
        return self._m.n

    @property
    def joint_names(self) -> List[str]:
        """The controlled joints, base out."""
        return self._m.joint_names

    @property
    def parameter_names(self) -> List[str]:
        """Each parameter's name: ``<link>.m`` … ``<link>.Izz``, ``<joint>.viscous``,
        ``<joint>.coulomb``."""
        return self._m.parameter_names

    def parameters(self) -> np.ndarray:
        """The URDF's parameter vector ``A``, shape ``(10n,)`` (``(12n,)`` with friction)."""
        return self._m.parameters()

    def regressor(self, q: Any, qd: Any, qd_r: Any, qdd_r: Any) -> np.ndarray:
        """``Y(q, qd, qd_r, qdd_r)``, shape ``(n, 10n)``: ``Y @ A = M qdd_r + C qd_r + G``
        (``+ F(qd)`` with friction), ``C`` the Christoffel matrix."""
        return self._m.regressor(q, qd, qd_r, qdd_r)

    def energy_regressor(self, q: Any, qd: Any) -> np.ndarray:
        """``h(q, qd)``: ``h @ A`` is the kinetic plus potential energy (zero at the base
        frame's origin)."""
        return self._m.energy_regressor(q, qd)

    def mass_matrix(self, q: Any) -> np.ndarray:
        """``M(q)`` (the plant's CRBA)."""
        return self._m.mass_matrix(q)

    def coriolis(self, q: Any, qd: Any) -> np.ndarray:
        """``C(q, qd)``, the Christoffel Coriolis matrix (``Ṁ − 2C`` skew)."""
        return self._m.coriolis(q, qd)

    def gravity(self, q: Any) -> np.ndarray:
        """``G(q)``."""
        return self._m.gravity(q)

    def forward_dynamics(self, q: Any, qd: Any, tau: Any) -> np.ndarray:
        """``qdd = M⁻¹(tau − C qd − G − F_viscous)``."""
        return self._m.forward_dynamics(q, qd, tau)

    def base_parameters(self) -> BaseParameters:
        """The base parameter set (seeded random states: the same every call)."""
        ind, dep, beta, values, comb, none = self._m.base_parameters()
        return BaseParameters(ind, dep, beta, values, comb, none)

    def __repr__(self) -> str:
        return f"Model(n={self.n}, joints={self.joint_names!r})"


# imported with the package, so that ``tsmc.adapters.as_nlsys`` works after ``import
# tsmc`` (python-control and the Robotics Toolbox are imported only when used)
from . import adapters  # noqa: E402
