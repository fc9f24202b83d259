//! One `Controller::step`, and the regressors alone: the paper controller with the
//! hand-written two-link model of Section 4 (paper gains, f32 and f64), the generic
//! planar model of the same arm, and the planar model's growth with N (1–6) in f32 (the
//! firmware's type).
//!
//! Inputs are a precomputed, seeded sweep of states near a sum-of-sines reference, so
//! the branch pattern is that of a tracking controller (the error crosses zero now and
//! then); everything is built outside the timing.

#![allow(missing_docs)] // criterion_group! generates undocumented items

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{SMatrix, SVector};
use std::hint::black_box;
use tsmc_core::{
    ArmModel, Config, Controller, Measurement, Planar, PlanarLink, PlanarParams, Real,
    ReferencePoint, SumOfSines, TwoLinkParams,
};

/// A reference for `N` joints: joint `i` at offset `0.3 i`, two sines.
fn reference<T: Real, const N: usize>() -> SumOfSines<T, N, 2> {
    SumOfSines {
        offset: SVector::from_fn(|i, _| T::of(0.3 * i as f64)),
        amplitude: SMatrix::repeat(T::of(0.3)),
        omega: SMatrix::from_fn(|i, j| T::of(0.7 + 0.2 * i as f64 - 0.6 * j as f64)),
        phase: SMatrix::repeat(T::of(-std::f64::consts::FRAC_PI_2)),
    }
}

fn inputs<T: Real, const N: usize>(n: usize) -> Vec<(Measurement<T, N>, ReferencePoint<T, N>)> {
    let r = reference::<T, N>();
    (0..n)
        .map(|k| {
            let p = r.evaluate(T::of(k as f64 * 1e-3));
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

fn chain<T: Real, const N: usize>() -> PlanarParams<T, N> {
    let link = PlanarLink {
        mass: T::of(1.0),
        length: T::of(0.5),
        com: T::of(0.25),
        inertia: T::of(0.02),
        friction: T::of(0.1),
    };
    PlanarParams {
        links: [link; N],
        g: T::of(9.81),
    }
}

fn bench_step<T: Real, M: ArmModel<T, N, Q>, const N: usize, const Q: usize>(
    c: &mut Criterion,
    name: &str,
    model: M,
    config: Config<T, N, Q>,
) {
    let data = inputs::<T, N>(1024);
    let mut ctl = Controller::new(model, config).expect("valid config");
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

fn bench_regressors<T: Real, M: ArmModel<T, N, Q>, const N: usize, const Q: usize>(
    c: &mut Criterion,
    name: &str,
    model: M,
) {
    let data = inputs::<T, N>(1024);
    let mut i = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (m, r) = &data[i & 1023];
            i = i.wrapping_add(1);
            black_box(model.regressors(
                black_box(&m.q),
                black_box(&m.qd),
                black_box(&r.qd),
                black_box(&r.qdd),
            ))
        })
    });
}

fn two_links<T: Real>(c: &mut Criterion, ty: &str) {
    let p = TwoLinkParams::<T>::section4();
    let planar = PlanarParams::from_two_link(&p);
    bench_regressors(c, &format!("regressors/two-link/{ty}"), p.model());
    bench_regressors::<T, Planar<T, 2>, 2, 6>(
        c,
        &format!("regressors/planar2/{ty}"),
        planar.model(),
    );
    bench_step(
        c,
        &format!("step/two-link/{ty}"),
        p.model(),
        Config::paper(),
    );
    let a0 = planar.parameters::<6>() * T::of(0.75);
    bench_step(
        c,
        &format!("step/planar2/{ty}"),
        planar.model(),
        Config::with_paper_gains(a0),
    );
}

fn growth<const N: usize, const Q: usize>(c: &mut Criterion) {
    let p = chain::<f32, N>();
    bench_regressors::<f32, Planar<f32, N>, N, Q>(
        c,
        &format!("regressors/planar{N}/f32"),
        p.model(),
    );
    let a0 = p.parameters::<Q>() * 0.75;
    bench_step(
        c,
        &format!("step/planar{N}/f32"),
        p.model(),
        Config::with_paper_gains(a0),
    );
}

fn step(c: &mut Criterion) {
    two_links::<f32>(c, "f32");
    two_links::<f64>(c, "f64");
    growth::<1, 3>(c);
    growth::<3, 9>(c);
    growth::<4, 12>(c);
    growth::<5, 15>(c);
    growth::<6, 18>(c);
}

criterion_group!(benches, step);
criterion_main!(benches);
