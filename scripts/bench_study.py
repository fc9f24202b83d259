"""Runs/s of a study through each path (this process on rayon, Dask and Ray with 1 and 2
workers), and the per-run overhead of each against rayon on one core. Prints the rows of
docs/numbers/bench.json (with --json, as scripts/bench.py reads them) or a line each.
Needs the package with the study extras: pip install "./tsmc-py[study]".

The study: 400 runs of 1 s of the Section 4 arm (ideal link), masses ±20 %.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile

import tsmc
from bench_py import median_time  # scripts/ is on the path when this runs as a script
from tsmc.study import Study, run

RUNS = 400


def timed(f, n=3):
    return median_time(f, n)


def main() -> None:
    scratch = tempfile.mkdtemp(prefix="tsmc-bench-")
    os.environ["TMPDIR"] = scratch
    os.environ["RAY_TMPDIR"] = scratch
    s = tsmc.Scenario.section4().with_(duration=1.0)
    st = Study.monte_carlo(s, sample={"arm.m2": "relative:±20%", "arm.m1": "relative:±20%"}, n=RUNS, seed=1)
    one = timed(lambda: st._s.rows(list(range(RUNS)), False))
    rows = [("sequential", "this process, one core (sequential)", one)]
    rows.append(("rayon", "this process, rayon on all cores", timed(lambda: run(st))))
    from dask.distributed import Client, LocalCluster

    for w in (1, 2):
        with LocalCluster(n_workers=w, threads_per_worker=1, processes=True, dashboard_address=None) as c, Client(c) as client:
            run(st, executor=client)  # warm the workers
            rows.append((f"dask_{w}", f"Dask, {w} worker process{'es' if w > 1 else ''}", timed(lambda: run(st, executor=client))))
    import ray

    for w in (1, 2):
        ray.init(num_cpus=w, include_dashboard=False, log_to_driver=False)
        run(st, executor="ray")
        rows.append((f"ray_{w}", f"Ray, {w} CPU{'s' if w > 1 else ''}", timed(lambda: run(st, executor="ray"))))
        ray.shutdown()
    out = {}
    for key, name, t in rows:
        workers = 1 if key in ("sequential", "dask_1", "ray_1") else 2
        out[f"study/{key}"] = {
            "path": name,
            "seconds": t,
            "runs": RUNS,
            "overhead_ms": (t - one / workers) / RUNS * 1e3,
            "how": f"{RUNS} runs of 1 s of the Section 4 arm (ideal link, masses ±20 %), median of 3; the overhead is "
                   "the wall time beyond the sequential run's share a worker, over the runs",
        }
    if "--json" in sys.argv[1:]:
        json.dump(out, sys.stdout)
    else:
        for v in out.values():
            print(f"{v['path']}: {RUNS / v['seconds']:.0f} runs/s ({v['seconds']:.2f} s; overhead {v['overhead_ms']:+.2f} ms a run)")

if __name__ == "__main__":
    main()
