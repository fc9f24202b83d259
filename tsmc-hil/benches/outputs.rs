//! The output path of a run, on the 60 s paper run's 60,000 rows (f32 controller, the
//! default): `trace.csv`, `trace.arrow`, and the three figures. Throughput is in bytes
//! of the file written (criterion's `thrpt`, MB/s), so the CSV and Arrow rows compare
//! the formats as a user's disk sees them.

#![allow(missing_docs)] // criterion_group! generates undocumented items

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use tsmc_hil::report::arrow::write_trace_arrow;
use tsmc_hil::report::figures::paper_figures;
use tsmc_hil::report::write_trace;
use tsmc_hil::scenario::Scenario;
use tsmc_hil::{simulate, LinkKind};

fn outputs(c: &mut Criterion) {
    let s = Scenario::section4();
    let run = simulate(&s, LinkKind::Ideal).expect("the paper run");
    let dir = tempfile::tempdir().expect("a temporary folder");
    let (csv, arrow) = (dir.path().join("trace.csv"), dir.path().join("trace.arrow"));
    write_trace(&csv, &run.rows, s.precision).expect("trace.csv");
    write_trace_arrow(&arrow, &run.rows, s.precision).expect("trace.arrow");
    let size = |p: &std::path::Path| std::fs::metadata(p).map_or(0, |m| m.len());
    let mut g = c.benchmark_group("outputs_60s");
    g.sample_size(10);
    g.throughput(Throughput::Bytes(size(&csv)));
    g.bench_function("trace_csv", |b| {
        b.iter(|| write_trace(&csv, &run.rows, s.precision).expect("trace.csv"))
    });
    g.throughput(Throughput::Bytes(size(&arrow)));
    g.bench_function("trace_arrow", |b| {
        b.iter(|| write_trace_arrow(&arrow, &run.rows, s.precision).expect("trace.arrow"))
    });
    g.finish();
    let mut g = c.benchmark_group("outputs_60s");
    g.sample_size(10);
    g.bench_function("figures", |b| {
        b.iter(|| {
            paper_figures(dir.path(), &run.rows, &run.summary.true_parameters).expect("figures")
        })
    });
    g.finish();
}

criterion_group!(benches, outputs);
criterion_main!(benches);
