"""tsmc.tune: a few trials complete, the constraint marks the gains that lose the arm,
and the best trial re-runs to the same score."""

from __future__ import annotations

import math

import pytest

import tsmc
from tsmc.tuning import score

ROBUST = {"sample": {"arm.m2": "relative:±20%", "plant.coulomb": "uniform:0:0.1"}, "n": 4, "seed": 3}


def test_a_few_trials_and_the_best_re_runs_to_its_score():
    s = tsmc.Scenario.section4().with_(duration=6.0)
    paper = {"controller.rho": 0.1, "controller.k": 1.5}
    study = tsmc.tune(
        s,
        space={"controller.rho": ("log", 0.02, 1.0), "controller.k": ("float", 0.5, 5.0)},
        robust=ROBUST,
        n_trials=6,
        enqueue=[paper],
        seed=1,
    )
    assert len(study.trials) == 6
    assert study.trials[0].params == paper  # the enqueued gains ran first
    best = study.best_trials
    assert best, "no Pareto front"
    for t in best:
        values, failed = score(s, t.params, ROBUST)
        assert failed == t.user_attrs["failed_plants"] == 0
        # the same plants and the same gains: the same score, exactly
        assert values == tuple(t.values)
        assert all(math.isfinite(v) for v in values)


def test_gains_that_lose_the_arm_are_infeasible():
    s = tsmc.Scenario.section4().with_(duration=6.0, plant__disturbance={"amplitude": 300.0})
    values, failed = score(s, {"controller.rho": 0.01}, ROBUST)
    assert failed == ROBUST["n"] and values == (math.inf, math.inf)


def test_bad_arguments_name_themselves():
    s = tsmc.Scenario.section4().with_(duration=1.0)
    with pytest.raises(tsmc.InputError) as e:
        tsmc.tune(s, space={"controller.rho": ("log", 0.01, 1)}, robust=ROBUST, objectives=("speed",))
    assert e.value.field == "objectives"
    with pytest.raises(tsmc.InputError) as e:
        tsmc.tune(s, space={"controller.rho": ("cubic", 0.01, 1)}, robust=ROBUST, n_trials=1)
    assert e.value.field == "space.controller.rho"
    with pytest.raises(tsmc.ScenarioError) as e:
        tsmc.tune(s, space={"controller.rho": ("log", 0.01, 1)}, robust={"sample": {"arm.mass": "uniform:1:2"}, "n": 2})
    assert e.value.field == "arm.mass"


def test_processes_share_trials_through_a_storage(tmp_path):
    # what Slurm array tasks do: each calls tune() with the same storage and study name;
    # the trials add up in one Optuna study
    s = tsmc.Scenario.section4().with_(duration=6.0)
    storage = f"sqlite:///{tmp_path / 'tune.db'}"
    space = {"controller.rho": ("log", 0.02, 1.0)}
    for task in range(2):
        study = tsmc.tune(s, space=space, robust=ROBUST, n_trials=3, storage=storage,
                          study_name="shared", seed=task)
    assert len(study.trials) == 6
    assert all(t.user_attrs["failed_plants"] == 0 for t in study.trials)
