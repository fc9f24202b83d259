"""Studies through every path give the same rows: the CLI on rayon, CLI shards merged,
this process, a process pool, a Dask LocalCluster (also with a worker killed mid-study),
Ray with 2 CPUs."""

from __future__ import annotations

import concurrent.futures
import os
import pathlib
import signal
import subprocess
import threading
import time

import pandas as pd
import pytest

import tsmc
from tsmc.study import Study, run

# the studies here are short on purpose (0.05 s runs: a thousand of them in seconds),
# so every one ends before the 5 s RMS window and says so; that warning is tested in
# test_first_contact.py
pytestmark = pytest.mark.filterwarnings("ignore:the study's runs end at:UserWarning")

# 1,000 short runs (0.05 s of the paper's arm each, 50 periods), three sampled keys
RUNS = 1000
SAMPLE = {
    "arm.m2": "relative:±20%",
    "plant.coulomb": "uniform:0:0.2",
    "controller.gamma": "normal:0.1:0.01",
}
CLI_FLAGS = ["--duration=0.05", "--link=ideal", f"--runs={RUNS}", "--sample-seed=9", "--no-plots", "--quiet"]
for k, v in SAMPLE.items():
    CLI_FLAGS += ["--sample", f"{k}={v}"]


def study() -> Study:
    s = tsmc.Scenario.section4().with_(duration=0.05)
    return Study.monte_carlo(s, sample=SAMPLE, n=RUNS, seed=9)


@pytest.fixture(scope="module")
def reference(cli, tmp_path_factory):
    """The CLI's sweep.csv for the study, on rayon."""
    out = tmp_path_factory.mktemp("cli")
    subprocess.run([str(cli), "sweep", "--out", str(out), *CLI_FLAGS], check=True)
    return out / "sweep.csv"


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    """Dask's and Ray's scratch space inside the test's folder, removed with it."""
    d = tmp_path_factory.mktemp("scratch")
    old = {k: os.environ.get(k) for k in ("TMPDIR", "RAY_TMPDIR")}
    os.environ["TMPDIR"] = str(d)
    os.environ["RAY_TMPDIR"] = str(d)
    yield d
    for k, v in old.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def test_the_python_rows_equal_the_cli(reference):
    df = run(study())
    cli = pd.read_csv(reference)
    assert list(df.columns) == list(cli.columns)
    assert list(df["index"]) == list(range(RUNS))
    pd.testing.assert_frame_equal(df, cli)
    assert (df["status"] == "ok").all()


def test_cli_shards_merged_equal_the_cli(cli, reference, tmp_path):
    for k in range(3):
        subprocess.run([str(cli), "sweep", "--out", str(tmp_path), *CLI_FLAGS, "--shard", f"{k}/3"], check=True)
    subprocess.run([str(cli), "sweep", "merge", str(tmp_path), "--no-plots"], check=True, capture_output=True)
    assert (tmp_path / "sweep.csv").read_bytes() == reference.read_bytes()


def test_sweep_into_writes_the_cli_s_files(reference, tmp_path):
    """The CLI's sweep and Python's sweep_into are one library call: the same bytes, the
    same sidecar state, the same exit status; a share of three, resumed, the same rows."""
    done = study().sweep_into(tmp_path / "all", plots=False)
    assert done.exit_code == 0, done.report
    assert (tmp_path / "all" / "sweep.csv").read_bytes() == reference.read_bytes()
    assert '"state": "complete"' in (tmp_path / "all" / "sweep.json").read_text()
    assert (tmp_path / "all" / "sweep_stats.json").exists()
    part = study().sweep_into(tmp_path / "part", shard="1/3", plots=False)
    again = study().sweep_into(tmp_path / "part", shard="1/3", resume=True, plots=False)
    assert (part.exit_code, again.exit_code) == (0, 0)
    assert "333 resumed" in again.report
    with pytest.raises(tsmc.InputError) as e:
        study().sweep_into(tmp_path / "bad", laws=["fast"])
    assert e.value.field == "controller.law"
    # a refused limit (an option, as the shard is: ScenarioError) names Python's
    # argument, not the command line's flag
    for bad in (-1.0, 0.0, float("nan"), 1e6):
        with pytest.raises(tsmc.ScenarioError) as e:
            study().sweep_into(tmp_path / "bad", cell_limit=bad)
        assert e.value.field == "cell_limit", e.value
        assert "--cell-limit" not in str(e.value)


def test_a_process_pool_gives_the_same_rows(reference):
    with concurrent.futures.ProcessPoolExecutor(2) as pool:
        df = run(study(), executor=pool, batch_size=100)
    pd.testing.assert_frame_equal(df, pd.read_csv(reference))


def test_dask_gives_the_same_rows_even_with_a_worker_killed(reference, scratch):
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, Client(cluster) as client:
        df = run(study(), executor=client, batch_size=50)
        pd.testing.assert_frame_equal(df, pd.read_csv(reference))
        # kill one worker's process while a study runs: its batches are re-run
        pids = list(client.run(os.getpid).values())
        killed = {}

        def kill():
            time.sleep(0.2)
            os.kill(pids[0], signal.SIGKILL)
            killed["at"] = time.perf_counter()

        # about 3 s of runs on 2 workers (2,000 runs of 1 s, ~2–3 ms each): the kill at
        # 0.2 s lands mid-study even on a machine several times faster (asserted below)
        slow = Study.monte_carlo(tsmc.Scenario.section4().with_(duration=1.0), sample=SAMPLE, n=2000, seed=9)
        killer = threading.Thread(target=kill)
        killer.start()
        df2 = run(slow, executor=client, batch_size=20)
        done = time.perf_counter()
        killer.join()
        assert killed["at"] < done, "the worker was killed after the study ended: nothing tested"
        assert list(df2["index"]) == list(range(2000))
        pd.testing.assert_frame_equal(df2, run(slow))


def test_ray_gives_the_same_rows(reference, scratch):
    import ray

    import shutil
    import tempfile

    # Ray's sockets live under its temp folder, and a Unix socket's path is at most 107
    # bytes: pytest's own temp paths (deep, with the test's name) can pass that, so Ray
    # gets a short folder of its own, whatever pytest's basetemp is
    short = tempfile.mkdtemp(prefix="ray-", dir="/tmp")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, _temp_dir=short)
    try:
        df = run(study(), executor="ray", batch_size=100)
    finally:
        ray.shutdown()
        shutil.rmtree(short, ignore_errors=True)
    pd.testing.assert_frame_equal(df, pd.read_csv(reference))


def test_grid_and_file_studies(tmp_path, cli):
    s = tsmc.Scenario.section4().with_(duration=0.1)
    g = Study.grid(s, vary={"controller.rho": [0.05, 0.1], "controller.gamma": [0.1, 0.2, 0.3]})
    assert g.runs == 6 and g.keys == ["controller.rho", "controller.gamma"]
    assert g.point(1) == [0.05, 0.2]  # first key slowest
    df = run(g)
    out = tmp_path / "grid"
    subprocess.run([str(cli), "sweep", "--quiet", "--no-plots", "--out", str(out), "--link=ideal", "--duration=0.1",
                    "--vary", "controller.rho=0.05,0.1", "--vary", "controller.gamma=0.1,0.2,0.3"], check=True)
    pd.testing.assert_frame_equal(df, pd.read_csv(out / "sweep.csv"))
    f = tmp_path / "study.toml"
    f.write_text('set = ["duration = 0.1"]\n[monte_carlo]\nruns = 5\nseed = 3\nsample = ["arm.m2=relative:±10%"]\n')
    mc = Study.load(f)
    assert mc.runs == 5 and mc.keys == ["arm.m2"]
    import pickle
    assert pickle.loads(pickle.dumps(mc)).to_json() == mc.to_json()


def test_bad_studies_name_the_field():
    s = tsmc.Scenario.section4()
    with pytest.raises(tsmc.ScenarioError) as e:
        Study.monte_carlo(s, sample={"arm.m2": "relative:150%"}, n=3)
    assert e.value.field == "arm.m2"
    with pytest.raises(tsmc.ScenarioError) as e:
        Study.grid(s, vary={"controller.rhoo": [1.0]})
    assert e.value.field == "controller.rhoo"
    with pytest.raises(tsmc.ScenarioError):
        Study.monte_carlo(s, sample={"arm.m2": "uniform:1:2"}, n=0)
    with pytest.raises(tsmc.InputError):
        run(Study.grid(s.with_(duration=0.01), vary={"controller.rho": [0.1]}), batch_size=0)
    with pytest.raises(TypeError):
        run(Study.grid(s.with_(duration=0.01), vary={"controller.rho": [0.1]}), executor=42)
