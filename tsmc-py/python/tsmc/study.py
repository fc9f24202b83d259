"""Studies: a grid or a Monte-Carlo sample of runs of a scenario, run here or on the
engines you already have (a ``concurrent.futures`` executor, a Dask cluster, Ray),
gathered into a pandas DataFrame identical to the CLI's ``sweep.csv``.

Each run's values are a pure function of the study and the run's index, so a study can
be split anywhere and re-run identically; the study travels to the workers as JSON.

>>> s = tsmc.Scenario.section4().with_(duration=6.0)  # past the 5 s window of the rms_e* columns
>>> grid = tsmc.study.Study.grid(s, vary={"controller.rho": [0.05, 0.1, 0.2]})
>>> df = tsmc.study.run(grid)              # on every core of this machine
>>> list(df["controller.rho"]), list(df["status"])
([0.05, 0.1, 0.2], ['ok', 'ok', 'ok'])
>>> mc = tsmc.study.Study.monte_carlo(s, sample={"arm.m2": "relative:±20%"}, n=4, seed=1)
>>> mc.point(2) == mc.point(2), mc.runs
(True, 4)

With Dask: ``run(study, executor=client)`` (a ``dask.distributed.Client``; a lost
worker's batches are re-run, ``retries=1``); with Ray: ``run(study, executor="ray")``
(``ray.init`` first, or it starts a local instance).
"""

from __future__ import annotations

import csv
import io
import math
from typing import Any, Dict, List, Mapping, NamedTuple, Optional, Sequence

from . import Scenario, _tsmc
from .errors import InputError

__all__ = ["Study", "SweepDone", "run"]


class Study:
    """A study: the scenario, the design (grid or Monte-Carlo) and the link."""

    __slots__ = ("_s",)

    def __init__(self, inner: "_tsmc.Study") -> None:
        if not isinstance(inner, _tsmc.Study):
            raise TypeError("use Study.grid, Study.monte_carlo or Study.load")
        self._s = inner

    @classmethod
    def grid(cls, scenario: Scenario, vary: Mapping[str, Sequence[float]], link: str = "ideal") -> "Study":
        """Every combination of the values of ``vary`` (``{"controller.rho": [...], ...}``,
        first key slowest), run on ``link`` (``"ideal"`` or ``"emulated"``)."""
        axes = []
        for k, vs in vary.items():
            values = []
            for i, v in enumerate(vs):
                try:
                    values.append(float(v))
                except (TypeError, ValueError):
                    raise InputError(f"`vary[{k!r}][{i}]`: {v!r} is not a number", f"vary.{k}[{i}]") from None
            axes.append((k, values))
        return cls(_tsmc.Study.grid(scenario._inner, axes, link))

    @classmethod
    def monte_carlo(
        cls,
        scenario: Scenario,
        sample: Mapping[str, str],
        n: int,
        seed: int = 1,
        link: str = "ideal",
    ) -> "Study":
        """``n`` runs with each key of ``sample`` drawn from its distribution:
        ``"uniform:a:b"``, ``"normal:mean:std"``, ``"relative:±20%"`` (of the scenario's
        value); run ``i`` draws from the stream ``i`` of ``seed``."""
        specs = [f"{k}={v}" for k, v in sample.items()]
        return cls(_tsmc.Study.monte_carlo(scenario._inner, specs, int(n), int(seed), link))

    @classmethod
    def load(cls, path: Any) -> "Study":
        """Reads a study file (TOML: ``scenario``, ``link``, ``set``, ``[[vary]]`` or
        ``[monte_carlo]``; see the README)."""
        return cls(_tsmc.Study.load(str(path)))

    @property
    def runs(self) -> int:
        """Number of runs."""
        return self._s.runs

    @property
    def keys(self) -> List[str]:
        """The varied keys (columns after ``index``)."""
        return self._s.keys

    def point(self, index: int) -> List[float]:
        """The values of run ``index``."""
        return self._s.point(int(index))

    def header(self) -> List[str]:
        """The columns of the rows: those of ``sweep.csv``."""
        return self._s.header()

    def sweep_into(
        self,
        out: Any,
        *,
        laws: Sequence[str] = (),
        shard: Optional[str] = None,
        resume: bool = False,
        cell_limit: Optional[float] = None,
        plots: bool = True,
    ) -> "SweepDone":
        """Runs the study into the folder ``out`` exactly as ``tsmc-hil sweep`` does (the
        same code: the same ``sweep.csv`` bytes, sidecar, statistics, plot and exit
        status): each row written as it finishes, resumable after an interrupt
        (``resume=True``), one share of a sharded study (``shard="K/N"``), once for each
        of ``laws`` (``"paper"``, ``"linear"``, ``"tracking-only"``, ``"no-adaptation"``)
        or once with the study's own law. A run that fails is a row with its status,
        not an exception; the result's ``exit_code`` says whether every run ended ok."""
        text, code = self._s.sweep_into(
            str(out), [str(x) for x in laws], shard, bool(resume), cell_limit, bool(plots)
        )
        return SweepDone(text, code)

    def to_json(self) -> str:
        """The study as JSON (what travels to the workers)."""
        return self._s.to_json()

    @classmethod
    def from_json(cls, text: str) -> "Study":
        """From :meth:`to_json`."""
        return cls(_tsmc.Study.from_json(text))

    def __reduce__(self) -> Any:
        return (Study.from_json, (self.to_json(),))

    def __repr__(self) -> str:
        return f"Study(runs={self.runs}, keys={self.keys})"


class SweepDone(NamedTuple):
    """What :meth:`Study.sweep_into` left: the CLI's report, and its exit status (0:
    every run ended ok; 1: a run did not; 130: interrupted, run again with
    ``resume=True``)."""

    report: str
    exit_code: int


def _run_batch(study_json: str, indices: List[int]) -> List[List[str]]:
    """Runs the ``indices`` of a study (on a worker); the rows as ``sweep.csv`` fields."""
    return _tsmc.Study.from_json(study_json).rows(list(indices), False)


def _runs_end(scenario: Scenario) -> float:
    """The session time at which the scenario's runs end (``start_time + duration``, s):
    what decides whether they reach the steady-state window ``t ≥ _tsmc.STEADY_FROM``
    of the RMS metrics."""
    d = scenario.to_dict()
    return float(d.get("start_time", 0.0)) + float(d["duration"])


def _warn_if_short(study_json: str) -> None:
    """Warns, naming the columns, when the study's runs end before the steady-state
    window (``t ≥ STEADY_FROM``, 5 s): their ``rms_e*`` columns are then NaN, "not
    available", for every run, not a failure of the runs. (A varied ``duration`` is
    judged by the base scenario's.)"""
    import json
    import warnings

    try:
        end = _runs_end(Scenario.from_toml(json.loads(study_json)["scenario"]))
    except Exception:  # the study was validated when it was made; nothing to judge here
        return
    if end <= _tsmc.STEADY_FROM:
        warnings.warn(
            f"the study's runs end at {end:g} s, before the steady-state window (t ≥ "
            f"{_tsmc.STEADY_FROM:g} s): its rms_e* columns are NaN (not available) for every "
            "run; lengthen `duration` beyond it for them",
            stacklevel=3,
        )


def _is_dask_client(x: Any) -> bool:
    return all(hasattr(x, a) for a in ("map", "gather", "scheduler_info"))


def run(
    study: Study,
    executor: Any = None,
    batch_size: Optional[int] = None,
) -> Any:
    """Runs every run of ``study`` and returns a pandas DataFrame ordered by run index,
    with the columns and values of the CLI's ``sweep.csv``.

    ``executor``: ``None`` (this process, every core), a ``concurrent.futures.Executor``,
    a ``dask.distributed.Client`` (batches submitted with ``retries=1``, so a lost
    worker's batches are re-run), or ``"ray"`` (a running ``ray.init()``, or a local one).
    ``batch_size``: runs a task (default: the runs split into about 32 tasks, at most 256
    runs a task), so the scheduler's overhead stays small against the runs.
    """
    import pandas as pd

    if not isinstance(study, Study):
        raise TypeError(f"run: study must be a tsmc.study.Study, not {type(study).__name__}")
    n = study.runs
    if batch_size is None:
        batch_size = max(1, min(256, math.ceil(n / 32)))
    if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
        from .errors import InputError

        raise InputError(f"`batch_size`: {batch_size!r} given, must be a whole number ≥ 1", "batch_size")
    batches = [list(range(i, min(i + batch_size, n))) for i in range(0, n, batch_size)]
    js = study.to_json()
    _warn_if_short(js)
    if executor is None:
        rows = study._s.rows(list(range(n)), True)
    else:
        if executor == "ray" or getattr(executor, "__name__", None) == "ray":
            import ray

            if not ray.is_initialized():
                ray.init()
            remote = ray.remote(_run_batch)
            ref = ray.put(js)
            results = ray.get([remote.remote(ref, b) for b in batches])
        elif _is_dask_client(executor):
            futures = executor.map(_run_batch, [js] * len(batches), batches, retries=1, pure=False)
            results = executor.gather(futures)
        elif hasattr(executor, "submit") and hasattr(executor, "map"):
            results = list(executor.map(_run_batch, [js] * len(batches), batches))
        else:
            raise TypeError(
                "run: executor must be None, a concurrent.futures.Executor, a dask.distributed.Client or 'ray'"
            )
        rows = [r for res in results for r in res]
        rows.sort(key=lambda r: int(r[0]))
    seen = [int(r[0]) for r in rows]
    if seen != list(range(n)):
        missing = sorted(set(range(n)) - set(seen))
        from .errors import TsmcError

        raise TsmcError(f"study incomplete: {len(missing)} run(s) missing, first {missing[:20]}")
    text = io.StringIO()
    w = csv.writer(text, lineterminator="\n")
    w.writerow(study.header())
    w.writerows(rows)
    text.seek(0)
    return pd.read_csv(text)
