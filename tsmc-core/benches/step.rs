//! One `Controller::step` of the paper controller (Section 4 gains), f32 and f64.
//!
//! Inputs are a precomputed, seeded sweep of states near the reference, so the branch
//! pattern is that of a tracking controller; the controller is built outside the timing.

#![allow(missing_docs)] // criterion_group! generates undocumented items

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tsmc_core::{Config, Controller, Measurement, Real, ReferencePoint, SumOfSines, TwoLinkParams};

fn inputs<T: Real>(n: usize) -> Vec<(Measurement<T, 2>, ReferencePoint<T, 2>)> {
    let r = SumOfSines::<T, 2, 2>::section4();
    (0..n)
        .map(|k| {
            let t = T::of(k as f64 * 1e-3);
            let p = r.evaluate(t);
            // small deterministic offsets: the error crosses zero now and then
            let off = T::of(1e-3 * ((k as f64) * 0.37).sin());
            (
                Measurement {
                    q: p.q.add_scalar(off),
                    qd: p.qd.add_scalar(off * T::of(3.0)),
                },
                p,
            )
        })
        .collect()
}

fn bench_type<T: Real>(c: &mut Criterion, name: &str) {
    let data = inputs::<T>(1024);
    let mut ctl = Controller::new(TwoLinkParams::<T>::section4().model(), Config::paper())
        .expect("paper config");
    let dt = T::of(1e-3);
    let mut i = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (m, r) = &data[i & 1023];
            i = i.wrapping_add(1);
            black_box(ctl.step(black_box(m), black_box(r), dt))
        })
    });
}

fn step(c: &mut Criterion) {
    bench_type::<f32>(c, "step/f32");
    bench_type::<f64>(c, "step/f64");
}

criterion_group!(benches, step);
criterion_main!(benches);
