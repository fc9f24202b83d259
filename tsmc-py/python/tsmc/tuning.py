"""Gain tuning on Optuna: every trial's gains scored over the same seeded perturbed
plants (a Monte-Carlo :class:`tsmc.study.Study`), with "tracking held on every plant"
as a constraint.

>>> import optuna                                                    # doctest: +SKIP
>>> s = tsmc.Scenario.section4().with_(duration=10.0)
>>> result = tsmc.tune(s, space={"controller.rho": ("log", 0.01, 1.0)},
...                    robust={"sample": {"arm.m2": "relative:±20%"}, "n": 8, "seed": 1},
...                    n_trials=20)                                   # doctest: +SKIP
>>> result.best_trials[0].params                                     # doctest: +SKIP

The objectives, each over the plants of ``robust`` (``"mean"`` or ``"cvar95"``, the mean
of the worst 5 %, at least one plant):

- ``"rms"``: the worse joint's RMS tracking error over ``t ≥ 5 s`` (rad);
- ``"max"``: the worse joint's max ``|e|`` over ``t ≥ 1 s`` (rad);
- ``"chattering"``: the total variation of the torque, summed over the joints (N m).

A trial whose runs do not all end ``ok`` with tracking held is infeasible (its
constraint value is the number of plants that failed), and scores ``inf``.

Trials can be spread: ``executor`` runs each trial's plants on a Dask client, Ray or a
``concurrent.futures`` executor; or several processes (Slurm array tasks) call
:func:`tune` with the same ``storage`` (``"sqlite:///tune.db"`` on a shared disk, or an
``optuna.storages.JournalStorage``) and ``study_name``: Optuna shares the trials.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Dict, Mapping, Optional, Sequence, Tuple

import numpy as np

from . import Scenario
from .errors import InputError, ScenarioError
from .study import Study, run, _runs_end

__all__ = ["tune", "score", "OBJECTIVES"]

OBJECTIVES = ("rms", "max", "chattering")


def _per_run(df: Any, name: str) -> np.ndarray:
    cols = [c for c in df.columns if c.startswith({"rms": "rms_e", "max": "max_e", "chattering": "chattering"}[name])]
    v = df[cols].to_numpy(dtype=float)
    # the worse joint for the errors, the sum over joints for the chattering; a missing
    # figure (a run that did not get there) is NaN
    return v.max(axis=1) if name != "chattering" else v.sum(axis=1)


def _aggregate(x: np.ndarray, how: str) -> float:
    if np.any(~np.isfinite(x)):
        return math.inf
    if how == "mean":
        return float(np.mean(x))
    if how == "cvar95":
        tail = max(1, math.ceil(0.05 * len(x)))
        return float(np.mean(np.sort(x)[-tail:]))
    raise InputError(f"`aggregate`: {how!r} given, must be 'mean' or 'cvar95'", "aggregate")


def score(
    scenario: Scenario,
    params: Mapping[str, Any],
    robust: Mapping[str, Any],
    objectives: Sequence[str] = ("rms", "chattering"),
    aggregate: str = "mean",
    link: str = "ideal",
    executor: Any = None,
) -> Tuple[Tuple[float, ...], int]:
    """The objectives of ``params`` (scenario keys → values) over the plants of ``robust``
    (``{"sample": {...}, "n": ..., "seed": ...}``), and the number of plants on which
    tracking did not hold."""
    s = scenario.with_(**params)
    st = Study.monte_carlo(s, sample=robust["sample"], n=robust["n"], seed=robust.get("seed", 1), link=link)
    df = run(st, executor=executor)
    failed = int((~df["tracked"].astype(bool)).sum())
    values = tuple(_aggregate(_per_run(df, o), aggregate) for o in objectives)
    if failed:
        values = tuple(math.inf for _ in objectives)
    return values, failed


def _suggest(trial: Any, key: str, spec: Any) -> Any:
    """The trial's value for ``key`` (``spec``'s kind was checked by :func:`_check_space`
    before the first trial: one of log, float, int, choice)."""
    kind = spec[0]
    if kind == "log":
        return trial.suggest_float(key, spec[1], spec[2], log=True)
    if kind == "float":
        return trial.suggest_float(key, spec[1], spec[2])
    if kind == "int":
        return trial.suggest_int(key, spec[1], spec[2])
    return trial.suggest_categorical(key, list(spec[1]))


def _check_space(scenario: Scenario, space: Mapping[str, Tuple[Any, ...]]) -> None:
    """Every entry of ``space`` checked before the first trial, naming it: a known kind,
    finite bounds in order (a log range above 0), and the key set to each bound accepted
    by the scenario (an unknown key, a bound its rule refuses)."""
    for key, spec in space.items():
        at = f"space.{key}"
        if not isinstance(spec, (tuple, list)) or not spec:
            raise InputError(f"`space[{key!r}]`: {spec!r}: expected (kind, ...)", at)
        kind = spec[0]
        if kind == "choice":
            if len(spec) != 2 or not list(spec[1]):
                raise InputError(f"`space[{key!r}]`: {spec!r}: expected ('choice', [values, ...])", at)
            bounds = list(spec[1])
        elif kind in ("log", "float", "int"):
            if len(spec) != 3:
                raise InputError(f"`space[{key!r}]`: {spec!r}: expected ({kind!r}, low, high)", at)
            lo, hi = spec[1], spec[2]
            if not all(isinstance(x, (int, float)) and math.isfinite(x) for x in (lo, hi)) or not lo < hi:
                raise InputError(f"`space[{key!r}]`: {spec!r}: low and high must be finite with low < high", at)
            if kind == "log" and lo <= 0:
                raise InputError(f"`space[{key!r}]`: {spec!r}: a log range must start above 0 ({lo} given)", at)
            if kind == "int" and not (float(lo).is_integer() and float(hi).is_integer()):
                raise InputError(f"`space[{key!r}]`: {spec!r}: an int range takes whole numbers", at)
            bounds = [lo, hi]
        else:
            raise InputError(f"`space[{key!r}]`: {spec!r}: kind must be 'log', 'float', 'int' or 'choice'", at)
        for b in bounds:
            try:
                scenario.with_(**{key: b})
            except ScenarioError as e:
                raise InputError(f"`space[{key!r}]`: the value {b!r} is refused: {e}", at) from None


def _check_window(scenario: Scenario, objectives: Sequence[str]) -> None:
    """An objective the runs cannot reach is refused before the first trial: ``"rms"``
    is the RMS over ``t ≥ STEADY_FROM`` (5 s), which a shorter run does not have (every
    trial would score inf)."""
    from . import _tsmc

    end = _runs_end(scenario)
    if "rms" in objectives and end <= _tsmc.STEADY_FROM:
        raise InputError(
            f"`objectives`: 'rms' is the RMS error over t ≥ {_tsmc.STEADY_FROM:g} s, and the "
            f"scenario's runs end at {end:g} s: lengthen `duration` or tune 'max' instead",
            "duration",
        )


def tune(
    scenario: Scenario,
    space: Mapping[str, Tuple[Any, ...]],
    robust: Mapping[str, Any],
    objectives: Sequence[str] = ("rms", "chattering"),
    n_trials: int = 50,
    aggregate: str = "mean",
    sampler: str = "nsga2",
    seed: int = 0,
    link: str = "ideal",
    executor: Any = None,
    storage: Any = None,
    study_name: Optional[str] = None,
    enqueue: Sequence[Mapping[str, Any]] = (),
) -> Any:
    """Tunes the keys of ``space`` (``{"controller.rho": ("log", 0.01, 1), "controller.k":
    ("float", 0.5, 5), ...}``; a per-joint key takes one value for every joint) for
    ``objectives`` (minimised) over the perturbed plants of ``robust``. Returns the
    ``optuna.Study`` (``.best_trials`` is the Pareto front; each trial's
    ``user_attrs["failed_plants"]`` the plants where tracking did not hold).

    ``sampler``: ``"nsga2"`` or ``"tpe"`` (both honour the constraint). ``enqueue``:
    parameter sets evaluated first (the paper's gains, say, to compare against).
    """
    import optuna

    for o in objectives:
        if o not in OBJECTIVES:
            raise InputError(f"`objectives`: {o!r} given, must be among {OBJECTIVES}", "objectives")
    if not space:
        raise InputError("`space`: empty", "space")
    _check_space(scenario, space)
    # the same plants for every trial: checked once here (a bad key fails before a trial)
    Study.monte_carlo(scenario, sample=robust["sample"], n=robust["n"], seed=robust.get("seed", 1), link=link)
    _check_window(scenario, objectives)

    # the constraint (≤ 0 feasible): the plants on which tracking did not hold. Optuna ≥ 5
    # takes it from the trial (Trial.set_constraint); older ones from constraints_func
    modern = hasattr(optuna.trial.Trial, "set_constraint")
    extra: Dict[str, Any] = {} if modern else {
        "constraints_func": lambda t: [float(t.user_attrs.get("failed_plants", 0))]
    }
    if sampler == "nsga2":
        smp = optuna.samplers.NSGAIISampler(seed=seed, **extra)
    elif sampler == "tpe":
        smp = optuna.samplers.TPESampler(seed=seed, multivariate=True, **extra)
    else:
        raise InputError(f"`sampler`: {sampler!r} given, must be 'nsga2' or 'tpe'", "sampler")
    study = optuna.create_study(
        directions=["minimize"] * len(objectives),
        sampler=smp,
        storage=storage,
        study_name=study_name,
        load_if_exists=storage is not None,
    )
    for p in enqueue:
        study.enqueue_trial(dict(p))

    def objective(trial: Any) -> Tuple[float, ...]:
        params = {k: _suggest(trial, k, v) for k, v in space.items()}
        values, failed = score(scenario, params, robust, objectives, aggregate, link, executor)
        trial.set_user_attr("failed_plants", failed)
        if modern:
            trial.set_constraint("failed_plants", float(failed))
        return values

    study.optimize(objective, n_trials=n_trials)
    return study
