//! The transcendental calls a step makes, each alone, to explain the step's cost:
//! `libm::pow` against the `exp(y ln x)` that [`tsmc_core::Real::m_pow`] uses, and `sincos`.

#![allow(missing_docs)] // criterion_group! generates undocumented items

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn math(c: &mut Criterion) {
    let xs: Vec<f64> = (0..1024).map(|k| 1e-4 + (k as f64) * 1e-3).collect();
    let mut i = 0usize;
    let mut next = || {
        i = i.wrapping_add(1);
        xs[i & 1023]
    };
    c.bench_function("math/libm_pow", |b| {
        b.iter(|| libm::pow(black_box(next()), 13.0 / 15.0))
    });
    c.bench_function("math/m_pow", |b| {
        b.iter(|| <f64 as tsmc_core::Real>::m_pow(black_box(next()), 13.0 / 15.0))
    });
    c.bench_function("math/sincos", |b| {
        b.iter(|| libm::sincos(black_box(next())))
    });
    c.bench_function("math/m_pow_f32", |b| {
        b.iter(|| <f32 as tsmc_core::Real>::m_pow(black_box(next() as f32), 13.0 / 15.0))
    });
    c.bench_function("math/libm_powf", |b| {
        b.iter(|| libm::powf(black_box(next() as f32), 13.0 / 15.0))
    });
}

criterion_group!(benches, math);
criterion_main!(benches);
