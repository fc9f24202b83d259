"""What a Python user meets first: any numpy array-like as an argument, the
python-control bridge run by python-control itself, errors that name the key as
written."""

from pathlib import Path

import numpy as np
import pytest

import tsmc

ROOT = Path(__file__).resolve().parents[2]


def _views(x):
    """``x`` as the array-likes a caller may pass: a list, a tuple, float32, int (where
    integral), a strided view (every other element of a longer array, a column of a
    matrix), a Fortran-ordered column, a read-only array."""
    x = np.asarray(x, dtype=float)
    n = x.size
    longer = np.zeros(2 * n)
    longer[::2] = x
    matrix = np.zeros((n, 3))
    matrix[:, 1] = x
    fortran = np.asfortranarray(np.tile(x[:, None], (1, 2)))
    frozen = x.copy()
    frozen.setflags(write=False)
    out = [list(x), tuple(x), longer[::2], matrix[:, 1], fortran[:, 0], frozen]
    if np.all(x == x.astype(np.float32)):
        out.append(x.astype(np.float32))
    return out


def test_every_array_like_gives_the_same_answer():
    s = tsmc.Scenario.section4().with_(precision="f64")
    q, qd = [0.5, -0.25], [1.0, 0.0]
    want = tsmc.Controller(s).step(np.array(q), np.array(qd), t=0.0, dt=1e-3)
    for vq, vqd in zip(_views(q), _views(qd)):
        got = tsmc.Controller(s).step(vq, vqd, t=0.0, dt=1e-3)
        np.testing.assert_array_equal(got, want)
    p = tsmc.Plant(s)
    m = p.mass_matrix(np.array(q))
    for v in _views(q):
        np.testing.assert_array_equal(p.mass_matrix(v), m)
    for v in _views([0.5, -0.25]):
        p.apply(v)  # accepted: a strided view of torques is as good as a copy


def test_wrong_shapes_and_types_are_input_errors_naming_the_argument():
    s = tsmc.Scenario.section4()
    c, p = tsmc.Controller(s), tsmc.Plant(s)
    bad = [np.zeros((2, 2)), "ab", [[0.0, 1.0]], {"q": 1}, None, [0.0, "x"]]
    for x in bad:
        with pytest.raises(tsmc.InputError) as e:
            c.step(x, [0.0, 0.0], t=0.0, dt=1e-3)
        assert e.value.field == "q", (x, e.value)
        assert "1-D array of numbers" in str(e.value)
        with pytest.raises(tsmc.InputError) as e:
            p.apply(x)
        assert e.value.field == "tau", (x, e.value)
        with pytest.raises(tsmc.InputError) as e:
            p.mass_matrix(x)
        assert e.value.field == "q", (x, e.value)
    # a 1-D vector of the wrong length: the library's own rule, naming it
    with pytest.raises(tsmc.InputError) as e:
        c.step([0.0, 0.0, 0.0], [0.0, 0.0], t=0.0, dt=1e-3)
    assert e.value.field == "q"


def test_python_control_runs_the_controller_end_to_end():
    """``control.input_output_response`` on the ``as_nlsys`` system (python-control
    passes each sample's inputs as a strided column ``U[:, k]``), fed the measurements
    and references of a tsmc run: its torques are the run's, bit for bit (f64, the
    ideal link: the same controller on the same inputs)."""
    import control as ct

    s = tsmc.Scenario.section4().with_(precision="f64", duration=0.5)
    r = tsmc.simulate(s)
    ref = tsmc.Controller(s)
    refs = [ref.reference(t) for t in r.t]
    q_des = np.array([x[0] for x in refs])
    qd_des = np.array([x[1] for x in refs])
    qdd_des = np.array([x[2] for x in refs])
    U = np.vstack([r.q.T, r.qd.T, q_des.T, qd_des.T, qdd_des.T])
    sys = tsmc.adapters.as_nlsys(tsmc.Controller(s), dt=s.to_dict()["period"])
    resp = ct.input_output_response(sys, r.t, U)
    assert resp.outputs.shape == (2, r.t.size)
    np.testing.assert_array_equal(resp.outputs.T, r.tau)


def test_adapters_come_with_the_package():
    import importlib

    fresh = importlib.reload(tsmc)
    assert callable(fresh.adapters.as_nlsys)
    assert callable(fresh.adapters.torque_callback)


def test_errors_name_the_key_as_written():
    s = tsmc.Scenario.section4()
    cases = [
        (lambda: s.with_(arm__m2="heavy"), "arm.m2", "the text \"heavy\" given"),
        (lambda: s.with_(arm__mass2=1.0), "arm.mass2", "nearest is `arm.m2`"),
        (lambda: s.with_(controller__k=[np.nan, 1.0]), "controller.k[0]", "NaN given"),
        (lambda: s.with_(controller__k=[1.0, float("inf")]), "controller.k[1]", "inf given"),
        (lambda: s.with_(controller__k=np.array([1.0, np.nan])), "controller.k[1]", "NaN"),
        (lambda: s.with_(duration=[1, 2]), "duration", "a list given"),
        (lambda: s.with_(decimate=1.5), "decimate", "whole number"),
        (lambda: s.with_(precision="f16"), "precision", "one of f32, f64"),
    ]
    for make, field, said in cases:
        with pytest.raises(tsmc.ScenarioError) as e:
            make()
        assert e.value.field == field, (field, str(e.value))
        assert said in str(e.value), str(e.value)
        assert "TOML parse error" not in str(e.value) and "line" not in str(e.value)
    t = tsmc.Scenario.section4()
    with pytest.raises(tsmc.ScenarioError) as e:
        t.set("arm.mass2", 1)
    assert e.value.field == "arm.mass2"
    assert t == tsmc.Scenario.section4()  # unchanged


def test_from_dict_names_the_key_as_written():
    def with_(path, value):
        d = tsmc.Scenario.section4().to_dict()
        *up, last = path
        node = d
        for k in up:
            node = node[k]
        node[last] = value
        return d

    three = tsmc.Scenario.load(str(ROOT / "scenarios" / "three_link.toml")).to_dict()
    three["arm"]["links"][1]["mas"] = 1.0
    cases = [
        (with_(["arm", "mass2"], 1.0), "arm.mass2", "nearest is `arm.m2`"),
        (with_(["arm", "m2"], "heavy"), "arm.m2", "the text \"heavy\" given"),
        (with_(["controller", "k"], [1.0, float("nan")]), "controller.k[1]", "NaN given"),
        (with_(["controller", "k"], np.array([np.inf, 1.0])), "controller.k[0]", "inf given"),
        (with_(["duration"], [1, 2]), "duration", "a list given"),
        (with_(["controler"], {"k": 1.0}), "controler.k", "is not a scenario key"),
        (three, "arm.links[1].mas", "nearest is `arm.links.mass`"),
    ]
    for d, field, said in cases:
        with pytest.raises(tsmc.ScenarioError) as e:
            tsmc.Scenario.from_dict(d)
        assert e.value.field == field, (field, str(e.value))
        assert said in str(e.value), str(e.value)
        assert "expected f64" not in str(e.value) and "line" not in str(e.value), str(e.value)
    # and a good tree round-trips
    s = tsmc.Scenario.section4()
    assert tsmc.Scenario.from_dict(s.to_dict()) == s


def test_the_last_step_is_cheap_to_take_and_reads_as_before():
    c = tsmc.Controller(tsmc.Scenario.section4(), precision="f64")
    tau = c.step([0.2, 0.9], [0.1, 0.0], t=0.0, dt=1e-3)
    o = c.last
    assert isinstance(o, tsmc.StepOutput)
    np.testing.assert_array_equal(o.torque, tau)
    assert o.s.shape == (2,) and isinstance(o.e_f, float) and o.flags["first"] is True
    # each read is a fresh array: changing one changes nothing in the controller
    o.s[:] = 99.0
    assert np.all(c.last.s != 99.0)
    assert "StepOutput(" in repr(o)


def test_tuning_refuses_what_no_trial_could_score_before_the_first_trial():
    import optuna  # noqa: F401  (tsmc.tune's engine: in the test extra)

    s = tsmc.Scenario.section4().with_(duration=2.0)
    robust = {"sample": {"arm.m2": "relative:±10%"}, "n": 2, "seed": 1}
    cases = [
        # 'rms' is over t ≥ 5 s: a 2 s run has none (every trial would score inf)
        (s, {"controller.rho": ("log", 0.01, 1.0)}, ("rms",), "duration", "t ≥ 5 s"),
        # a log range from 0: named, not Optuna's ValueError
        (s, {"controller.rho": ("log", 0.0, 1.0)}, ("max",), "space.controller.rho", "above 0"),
        # an unknown key: before trial 0
        (s, {"controller.rhoo": ("float", 0.1, 1.0)}, ("max",), "space.controller.rhoo", "not a scenario key"),
        # a bound the key's rule refuses
        (s, {"controller.rho": ("float", -1.0, 1.0)}, ("max",), "space.controller.rho", "-1"),
        (s, {"controller.rho": ("float", 1.0, 0.5)}, ("max",), "space.controller.rho", "low < high"),
        (s, {"controller.rho": ("cubic", 1.0, 0.5)}, ("max",), "space.controller.rho", "kind must be"),
    ]
    for scen, space, objectives, field, said in cases:
        with pytest.raises(tsmc.InputError) as e:
            tsmc.tune(scen, space=space, robust=robust, objectives=objectives, n_trials=1)
        assert e.value.field == field, (space, str(e.value))
        assert said in str(e.value), str(e.value)


def test_a_study_shorter_than_the_rms_window_warns_naming_the_columns():
    from tsmc.study import Study, run

    short = Study.monte_carlo(
        tsmc.Scenario.section4().with_(duration=2.0), sample={"arm.m2": "relative:±10%"}, n=2, seed=1
    )
    with pytest.warns(UserWarning, match=r"rms_e\* columns are NaN \(not available\)"):
        df = run(short)
    assert df.filter(like="rms_e").isna().all().all()
    import warnings

    long = Study.monte_carlo(
        tsmc.Scenario.section4().with_(duration=6.0), sample={"arm.m2": "relative:±10%"}, n=2, seed=1
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        df = run(long)
    assert df.filter(like="rms_e").notna().all().all()


def test_a_torque_limit_below_the_references_need_warns_naming_the_key():
    s = tsmc.Scenario.section4().with_(duration=1.0, controller__torque_limit=[1e-3, 100.0])
    with pytest.warns(UserWarning, match=r"controller\.torque_limit\[0\] = 0\.001 N m is below"):
        r = tsmc.simulate(s, link="ideal")
    assert r.summary["warnings"] and r.status == "ok"


def test_a_study_axis_names_its_bad_entry():
    from tsmc.study import Study

    s = tsmc.Scenario.section4()
    with pytest.raises(tsmc.InputError) as e:
        Study.grid(s, vary={"controller.rho": [0.1, "x"]})
    assert e.value.field == "vary.controller.rho[1]"
    for bad in [float("nan"), -1.0]:
        with pytest.raises(tsmc.ScenarioError) as e:
            Study.grid(s, vary={"controller.rho": [0.1, bad]})
        assert e.value.field == "controller.rho" and "value 1" in str(e.value), str(e.value)


def test_a_file_that_is_not_there_is_a_file_not_found_error(tmp_path):
    """A scenario or a study file that does not exist raises the standard
    FileNotFoundError (a tsmc OutputError too), its path in the message. (PermissionError
    is mapped the same way, from the operating system's reason; CI runs as root, which
    may read any file, so it is not produced here.)"""
    from tsmc.errors import OutputError, TsmcFileNotFoundError

    missing = tmp_path / "nowhere.toml"
    for call in (
        lambda: tsmc.Scenario.load(missing),
        lambda: tsmc.study.Study.load(missing),
    ):
        with pytest.raises(FileNotFoundError) as e:
            call()
        assert isinstance(e.value, TsmcFileNotFoundError) and isinstance(e.value, OutputError)
        assert "nowhere.toml" in str(e.value)


def test_a_study_from_json_is_checked_as_a_new_one():
    """A study that arrives as JSON (a worker's copy, or one edited by hand) is checked
    as Study.grid checks one: a grid value its key's rule refuses names the key."""
    import json

    study = tsmc.study.Study.grid(tsmc.Scenario.section4(), vary={"controller.rho": [0.1, 0.2]})
    again = tsmc.study.Study.from_json(study.to_json())
    assert again.runs == 2
    tree = json.loads(study.to_json())
    tree["design"]["axes"][0]["values"][1] = -1.0
    with pytest.raises(tsmc.ScenarioError) as e:
        tsmc.study.Study.from_json(json.dumps(tree))
    assert e.value.field == "controller.rho"
