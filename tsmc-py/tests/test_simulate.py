"""tsmc.simulate: bit-identical to the CLI, zero-copy arrays, the GIL released,
statuses as the CLI reports them."""

from __future__ import annotations

import csv
import json
import subprocess
import threading
import time

import numpy as np
import pytest

import tsmc

COLUMNS = ["q", "qd", "q_des", "qd_des", "e", "tau", "s"]


def cli_run(cli, tmp_path, link, overrides):
    out = tmp_path / link
    args = [str(cli), "--quiet", "--no-plots", "--out", str(out), "--link", link]
    for o in overrides:
        args += ["--set", o]
    done = subprocess.run(args, capture_output=True, text=True)
    with open(out / "trace.csv") as f:
        rows = list(csv.reader(f))
    with open(out / "summary.json") as f:
        summary = json.load(f)
    return done.returncode, rows[0], np.array(rows[1:], dtype=float), summary


@pytest.mark.parametrize("precision", ["f64", "f32"])
@pytest.mark.parametrize("link,py_link", [("ideal", "ideal"), ("uart", "emulated")])
def test_trace_and_summary_equal_the_cli(cli, tmp_path, link, py_link, precision):
    overrides = ["duration=3", f'precision="{precision}"']
    code, header, trace, summary = cli_run(cli, tmp_path, link, overrides)
    assert code == 0
    s = tsmc.Scenario.section4().with_overrides(overrides)
    r = tsmc.simulate(s, link=py_link)
    assert r.status == "ok" and r.ok
    df = r.to_pandas()
    assert list(df.columns) == header
    # every value equal bit for bit: the CLI prints the shortest round-trip form of each
    # value in its own precision; an f32 controller's columns (tau, s, ef, a) are f32
    # values, so they are read back as float32
    ours = df.to_numpy()
    if precision == "f32":
        narrow = header.index("tau1")
        np.testing.assert_array_equal(ours[:, :narrow], trace[:, :narrow])
        np.testing.assert_array_equal(ours[:, narrow:].astype(np.float32), trace[:, narrow:].astype(np.float32))
        np.testing.assert_array_equal(ours[:, narrow:], trace[:, narrow:].astype(np.float32).astype(np.float64))
    else:
        np.testing.assert_array_equal(ours, trace)
    volatile = {"wall_time_s", "realtime_factor"}
    assert {k: v for k, v in r.summary.items() if k not in volatile} == {
        k: v for k, v in summary.items() if k not in volatile
    }
    if link == "uart":
        assert r.link_stats["frames_up"] == summary["link_stats"]["frames_up"] > 0
    else:
        assert r.link_stats is None


def test_arrays_are_handed_over_without_a_copy():
    r = tsmc.simulate(tsmc.Scenario.section4().with_(duration=1.0), record_every=10)
    # 1000 periods, one row in 10 (k = 0, 10, ..., 990)
    assert r.t.shape == (100,) and r.q.shape == (100, 2) and r.a_hat.shape == (100, 7)
    for a in (r.t, r.q, r.e, r.a_hat):
        assert not a.flags.owndata  # numpy views of the Rust buffers
        assert a.flags.c_contiguous
    np.testing.assert_array_equal(r.e, r.q - r.q_des)  # e = Θ − Θd of the true state


def test_a_diverged_run_is_reported_as_such():
    # a disturbance far beyond what the gains hold: the arm is lost, the run stops there
    s = tsmc.Scenario.section4().with_(duration=5.0, plant__disturbance={"amplitude": 1e3})
    r = tsmc.simulate(s)
    assert r.status == "diverged" and not r.ok
    assert r.summary["status_reason"] and r.summary["status_time"] < 5.0
    assert len(r.t) < 5001  # it kept what it had
    with pytest.raises(tsmc.RunFailed) as e:
        r.raise_for_status()
    assert e.value.status == "diverged"


def test_bad_arguments_name_themselves():
    s = tsmc.Scenario.section4().with_(duration=0.1)
    with pytest.raises(tsmc.InputError) as e:
        tsmc.simulate(s, link="carrier-pigeon")
    assert e.value.field == "link"
    for bad in (0, -1, 1.5, True):
        with pytest.raises(tsmc.InputError) as e:
            tsmc.simulate(s, record_every=bad)
        assert e.value.field == "record_every"
    with pytest.raises(tsmc.InputError) as e:
        tsmc.simulate(s, precision="f16")
    assert e.value.field == "precision"
    with pytest.raises(tsmc.LinkError, match="port"):
        tsmc.simulate(s, link="serial")
    with pytest.raises(TypeError):
        tsmc.simulate(s.to_dict())


def test_precision_and_record_every_override_the_scenario():
    s = tsmc.Scenario.section4().with_(duration=0.5)
    r32 = tsmc.simulate(s, precision="f32")
    r64 = tsmc.simulate(s, precision="f64", record_every=5)
    assert r32.summary["precision"] == "f32" and r64.summary["precision"] == "f64"
    assert len(r64.t) == 100  # 500 periods, one row in 5
    np.testing.assert_array_equal(r64.t, r32.t[::5])


def test_the_gil_is_released_while_a_run_goes():
    # 600 s of simulated time: about 0.3-0.6 s of work on a fast machine, so the run
    # outlasts many 0.5 ms ticks of this loop there too
    s = tsmc.Scenario.section4().with_(duration=600.0, decimate=10000)
    ticks = 0
    worker = threading.Thread(target=tsmc.simulate, args=(s,))
    worker.start()
    while worker.is_alive():
        ticks += 1
        time.sleep(0.0005)
    # With the GIL held for the whole run, this loop could not run until the run
    # returned: it would count one or two ticks whatever the machine's speed. Released,
    # it ticks for the run's whole length (hundreds of ticks); 10 is far from both.
    # Counting ticks, not seconds, keeps the test independent of the machine's speed.
    assert ticks > 10, ticks


def test_plot_draws_the_paper_figures():
    import matplotlib  # a test dependency (pip install ./tsmc-py[test])
    matplotlib.use("Agg")
    r = tsmc.simulate(tsmc.Scenario.section4().with_(duration=0.5))
    figs = r.plot()
    assert [f._suptitle.get_text()[:6] for f in figs] == ["Fig. 2", "Fig. 3", "Fig. 4"]
    # Figure 2 as the CLI's: the errors, then |e| on a log scale (one curve a joint)
    lin, log = figs[0].axes
    assert (lin.get_yscale(), log.get_yscale()) == ("linear", "log")
    assert len(log.get_lines()) == r.e.shape[1]
    a = np.abs(r.e[:, 0])
    np.testing.assert_array_equal(log.get_lines()[0].get_ydata(), np.where(a > 0, a, np.nan))


@pytest.mark.parametrize("precision", ["f64", "f32"])
def test_cli_trace_arrow_reads_in_pyarrow_pandas_polars(cli, tmp_path, precision):
    """`--arrow`'s trace.arrow: the columns of trace.csv, typed (an f32 controller's as
    float32), read by pyarrow, pandas (read_feather) and polars (read_ipc) alike, and
    equal bit for bit to the values Python's own simulate returns."""
    import polars as pl  # both in the [test] extra: a missing one fails, never skips
    import pyarrow.feather as pa_feather
    out = tmp_path / "run"
    args = [str(cli), "--quiet", "--no-plots", "--arrow", "--out", str(out), "--link", "ideal",
            "--set", "duration=3", "--set", f'precision="{precision}"']
    assert subprocess.run(args).returncode == 0
    table = pa_feather.read_table(out / "trace.arrow")
    meta = {k.decode(): v.decode() for k, v in table.schema.metadata.items()}
    assert meta == {"precision": precision, "joints": "2", "parameters": "7"}
    with open(out / "trace.csv") as f:
        header = next(csv.reader(f))
    assert table.column_names == header
    narrow = header.index("tau1")
    for i, field in enumerate(table.schema):
        want = "float" if precision == "f32" and i >= narrow else "double"
        assert str(field.type) == want, field
    ours = tsmc.simulate(tsmc.Scenario.section4().with_overrides(["duration=3", f'precision="{precision}"']),
                         link="ideal").to_pandas()
    df = pa_feather.read_feather(out / "trace.arrow")
    assert list(df.columns) == header and len(df) == len(ours) == 3000
    for name in header:
        np.testing.assert_array_equal(df[name].to_numpy().astype(np.float64), ours[name].to_numpy())
    frame = pl.read_ipc(out / "trace.arrow")
    assert frame.shape == (3000, len(header))
    np.testing.assert_array_equal(frame["a1"].to_numpy().astype(np.float64), ours["a1"].to_numpy())


def test_a_time_triggered_node_answers_a_period_late():
    # the emulated node ticks at the period's start, in phase with the sampling: each
    # command is a period late; dropped, the controller is never in the loop and the run
    # says it failed; applied on arrival, the loop tracks with a period of delay
    s = tsmc.Scenario.section4().with_(duration=1.5, link__node_step="timer")
    with pytest.raises(tsmc.InputError) as e:
        tsmc.simulate(s, link="ideal")
    assert e.value.field == "link.node_step"
    r = tsmc.simulate(s, link="uart")
    assert r.status == "link_failed" and "not in the loop" in r.summary["status_reason"]
    r = tsmc.simulate(s.with_(link__late_policy="apply"), link="uart")
    assert r.ok, r.summary["status_reason"]
    assert r.summary["link_stats"]["late_applied"] == 1499
    with pytest.raises(tsmc.ScenarioError) as e:
        s.with_(link__node_step="sometimes")
    assert "node_step" in e.value.field
