"""tsmc.Scenario: the same validation as the CLI, round trips, copies, pickling."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import tsmc


def test_section4_round_trips_through_toml_and_dict():
    s = tsmc.Scenario.section4()
    assert (s.name, s.joints, s.parameters) == ("section4", 2, 7)
    assert tsmc.Scenario.from_toml(s.to_toml()) == s
    assert tsmc.Scenario.from_dict(s.to_dict()) == s
    d = s.to_dict()
    assert d["controller"]["p"] == [13, 15] and d["arm"]["model"] == "two-link"


def test_load_reads_the_shipped_files(tmp_path):
    from conftest import ROOT

    assert tsmc.Scenario.load(ROOT / "scenarios" / "section4.toml") == tsmc.Scenario.section4()
    three = tsmc.Scenario.load(ROOT / "scenarios" / "three_link.toml")
    assert (three.joints, three.parameters) == (3, 9)
    with pytest.raises(FileNotFoundError, match="nope.toml"):  # a tsmc OutputError too
        tsmc.Scenario.load(tmp_path / "nope.toml")


def test_set_validates_and_leaves_the_scenario_unchanged_on_error():
    s = tsmc.Scenario.section4()
    s.set("controller.rho", [0.2, 0.3])
    assert s.to_dict()["controller"]["rho"] == [0.2, 0.3]
    before = s.to_toml()
    cases = {
        "arm.m1": -2.0,  # a rule of the key table
        "controller.k": [1.0, float("nan")],  # non-finite inside a list
        "period": math.inf,  # non-finite scalar (sent as TOML `inf`)
        "controller.lambda": [1.0, 2.0, 3.0],  # wrong length for two joints
        "duration": "long",  # wrong type
    }
    for key, value in cases.items():
        with pytest.raises(tsmc.ScenarioError) as e:
            s.set(key, value)
        assert e.value.field is not None and e.value.field.split("[")[0] == key, (key, e.value)
        assert isinstance(e.value, ValueError)
        assert s.to_toml() == before, key


def test_errors_name_the_field_as_written():
    s = tsmc.Scenario.section4()
    with pytest.raises(tsmc.ScenarioError) as e:
        s.with_(controller__k=[1.5, -1.0])
    assert e.value.field == "controller.k[1]", e.value  # the user's name, not the core's `gains.k`
    with pytest.raises(tsmc.ScenarioError, match="arm.m1.*-2 kg given, must be > 0"):
        s.with_(**{"arm.m1": -2})
    with pytest.raises(tsmc.ScenarioError, match="is not a scenario key"):
        s.with_(arm__mass=1.0)


def test_with_is_a_copy_and_accepts_numpy_values():
    s = tsmc.Scenario.section4()
    s2 = s.with_(duration=np.float64(5.0), controller__rho=np.array([0.3, 0.3]), sensor__seed=np.int64(7))
    assert s2.to_dict()["duration"] == 5.0 and s2.to_dict()["sensor"]["seed"] == 7
    assert s.to_dict()["duration"] == 60.0
    assert s2 != s


def test_with_overrides_has_the_cli_set_semantics():
    s = tsmc.Scenario.section4().with_overrides(['controller.law="linear"', "plant.coulomb=[0.2,0.2]"])
    d = s.to_dict()
    assert d["controller"]["law"] == "linear" and d["plant"]["coulomb"] == [0.2, 0.2]


def test_pickles_as_its_toml():
    s = tsmc.Scenario.section4().with_(duration=3.0)
    t = pickle.loads(pickle.dumps(s))
    assert t == s and t.to_toml() == s.to_toml()


def test_keys_table_matches_the_cli():
    rows = tsmc.keys()
    names = {r["key"] for r in rows}
    assert {"arm.m1", "controller.rho", "link.baud", "duration"} <= names
    m1 = next(r for r in rows if r["key"] == "arm.m1")
    assert m1["unit"] == "kg" and "> 0" in m1["rule"]


def test_the_fourier_reference_and_limits_from_python():
    """The optimised scenario loads, runs and converges as the CLI's does; a Fourier
    reference built from a dict round-trips; its wrong fields are refused by name."""
    from conftest import ROOT

    s = tsmc.Scenario.load(ROOT / "scenarios" / "section4_fourier.toml")
    d = s.to_dict()
    assert d["reference"]["kind"] == "fourier" and d["reference"]["harmonics"] == [[1, 4], [2, 3]]
    assert d["limits"]["qd_max"] == [2.0, 2.0]
    assert tsmc.Scenario.from_dict(d) == s
    # the paper's law and gains, 30 s: within 10 % of the initial parameter error (the
    # Rust test's bound, tsmc-hil/tests/exciting.rs), Section 4's reference far from it
    r = tsmc.simulate(s.with_(duration=30.0), link="ideal")
    r.raise_for_status()
    assert r.summary["parameter_error_final"] < 0.1 * r.summary["parameter_error_initial"]
    r4 = tsmc.simulate(tsmc.Scenario.section4().with_(duration=30.0), link="ideal")
    assert r4.summary["parameter_error_final"] > 0.8 * r4.summary["parameter_error_initial"]
    for key, value, field in [
        ("reference.base_period", 0.0, "reference.base_period"),
        ("reference.harmonics", [[0, 4], [2, 3]], "reference.harmonics[0][0]"),
        ("reference.amplitude", [[0.1, 0.1], [0.1, 0.1]], "reference.amplitude"),
        ("reference.kind", "chebyshev", "reference.kind"),
        ("limits.qd_max", [2.0, -1.0], "limits.qd_max[1]"),
    ]:
        with pytest.raises(tsmc.ScenarioError) as e:
            s.with_(**{key: value})
        assert e.value.field == field, (key, e.value)
