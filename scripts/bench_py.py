"""Benchmarks of the Python package (run by scripts/bench.sh; needs the package
installed: pip install ./tsmc-py). Prints Markdown table rows.

- tsmc.simulate of the 60 s paper run (full trace, ideal link), median of 15;
- Controller.step from Python, median over 20 batches of 10,000 calls; reading
  `ctl.last` and `ctl.last.s` likewise;
- two threads each running simulate against one thread: throughput ratio (the GIL is
  released, so on 2 cores it approaches 2).
"""

from __future__ import annotations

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
    s = tsmc.Scenario.section4()
    tsmc.simulate(s)  # warm
    sim = median_time(lambda: tsmc.simulate(s), 15)
    print(f"| tsmc.simulate, 60 s paper run, full trace as numpy (Python, median of 15) | {sim * 1e3:.1f} ms |")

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
    print(f"| tsmc.Controller.step from Python (f32, lists in, numpy out; median of 20 × 10,000) | {statistics.median(per) * 1e6:.2f} µs |")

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
    print(f"| `ctl.last` / `ctl.last.s` from Python (median of 20 × 10,000) | {statistics.median(per_last) * 1e6:.2f} µs / {statistics.median(per_s) * 1e6:.2f} µs |")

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
    print(f"| simulate throughput, two threads / one ({runs} runs of 20 s; median of 3) | {one / both:.2f}× |")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
