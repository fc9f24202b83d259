"""Benchmarks of the Python package (run by scripts/bench.py; needs the package
installed: pip install ./tsmc-py). Prints the rows of docs/numbers/bench.json (with
--json, as scripts/bench.py reads them) or a line each.

- tsmc.simulate of the 60 s paper run (full trace, ideal link), median of 15;
- Controller.step from Python, median over 20 batches of 10,000 calls; reading
  `ctl.last` and `ctl.last.s` likewise;
- two threads each running simulate against one thread: throughput ratio (the GIL is
  released, so on 2 cores it approaches 2).
"""

from __future__ import annotations

import json
import statistics
import sys
import threading
import time

import tsmc


def median_time(f, n):
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main() -> None:
    rows = {}
    s = tsmc.Scenario.section4()
    tsmc.simulate(s)  # warm
    sim = median_time(lambda: tsmc.simulate(s), 15)
    rows["python/simulate_60s"] = {"seconds": sim, "how": "tsmc.simulate of the 60 s paper run, full trace as numpy, median of 15"}

    c = tsmc.Controller(s)
    q, qd = [0.6, 1.1], [0.0, 0.0]
    batch = 10_000
    per = []
    k = 0
    for _ in range(20):
        t0 = time.perf_counter()
        for _ in range(batch):
            c.step(q, qd, k * 1e-3, 1e-3)
            k += 1
        per.append((time.perf_counter() - t0) / batch)
    rows["python/controller_step"] = {
        "seconds": statistics.median(per),
        "how": "tsmc.Controller.step from Python (f32, lists in, numpy out), median of 20 batches of 10,000",
    }

    # reading the last step's parts: one small object, its arrays made when read
    per_last, per_s = [], []
    for _ in range(20):
        t0 = time.perf_counter()
        for _ in range(batch):
            c.last
        t1 = time.perf_counter()
        for _ in range(batch):
            c.last.s
        t2 = time.perf_counter()
        per_last.append((t1 - t0) / batch)
        per_s.append((t2 - t1) / batch)
    rows["python/last"] = {"seconds": statistics.median(per_last), "how": "reading ctl.last, median of 20 batches of 10,000"}
    rows["python/last_s"] = {"seconds": statistics.median(per_s), "how": "reading ctl.last.s, median of 20 batches of 10,000"}

    short = s.with_(duration=20.0, decimate=1000)
    runs = 6

    def work(n):
        for _ in range(n):
            tsmc.simulate(short)

    one = median_time(lambda: work(runs), 3)
    def two():
        ts = [threading.Thread(target=work, args=(runs // 2,)) for _ in range(2)]
        for t in ts:
            t.start()
        for t in ts:
            t.join()
    both = median_time(two, 3)
    rows["python/two_threads"] = {
        "ratio": one / both,
        "how": f"simulate throughput, two threads against one ({runs} runs of 20 s, median of 3)",
    }
    if "--json" in sys.argv[1:]:
        json.dump(rows, sys.stdout)
    else:
        for k, v in rows.items():
            print(k, {x: y for x, y in v.items() if x != "how"}, "—", v["how"])


if __name__ == "__main__":
    main()
