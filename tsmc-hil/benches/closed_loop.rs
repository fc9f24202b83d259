//! Closed-loop throughput: the paper's Section 4 run through the ideal link.
//!
//! One iteration is 10 simulated seconds (10,000 control periods); criterion's median
//! time gives the simulated-seconds-per-wall-second figure of the README
//! (`10 s / median`). The full 60 s run's wall time is also in every `summary.json`.

#![allow(missing_docs)] // criterion_group! generates undocumented items

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tsmc_hil::scenario::{Precision, Scenario};
use tsmc_hil::{simulate, LinkKind};

fn closed_loop(c: &mut Criterion) {
    let mut g = c.benchmark_group("closed_loop_10s");
    g.sample_size(20);
    for precision in [Precision::F32, Precision::F64] {
        let mut s = Scenario::section4();
        s.duration = 10.0;
        s.decimate = 1000;
        s.precision = precision;
        g.bench_function(format!("{precision:?}").to_lowercase(), |b| {
            b.iter(|| black_box(simulate(&s, LinkKind::Ideal).map(|r| r.summary.steps)))
        });
    }
    g.finish();
}

/// The 60 s paper run with its whole trace by column: what the Python package's
/// `tsmc.simulate` calls (scripts/bench_py.py compares the two).
fn paper_run_with_trace(c: &mut Criterion) {
    let mut g = c.benchmark_group("paper_60s");
    g.sample_size(10);
    let s = Scenario::section4();
    g.bench_function("simulate_and_trace", |b| {
        b.iter(|| black_box(simulate(&s, LinkKind::Ideal).map(|r| r.trace().rows)))
    });
    g.finish();
}

criterion_group!(benches, closed_loop, paper_run_with_trace);
criterion_main!(benches);
