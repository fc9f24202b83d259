//! `Controller::step` and the regressors alone on the URDF arms: the UR5 (6 joints, 60
//! parameters) and the Panda (7 joints, 70), f64 and f32, the full parameter set
//! (`Y` of `10N` columns) and the base set (`tsmc_core::base::BaseModel`: 36 and 43
//! parameters in a build of `7N` slots, as `tsmc-hil` runs it). Inputs: a seeded
//! sweep of states near a sum-of-sines reference about each arm's pose, built outside
//! the timing. (In tsmc-hil, not tsmc-core: the chains come from the shipped URDFs.)

#![allow(missing_docs)] // criterion_group! generates undocumented items

use std::collections::BTreeMap;
use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{SMatrix, SVector, Vector3};
use tsmc_core::base::BaseModel;
use tsmc_core::spatial::Spatial;
use tsmc_core::{ArmModel, Config, Controller, Measurement, Real, ReferencePoint, SumOfSines};
use tsmc_hil::dynamic::Model;
use tsmc_hil::scenario::urdf::Urdf;
use tsmc_plant::SpatialArm;

/// The arm and its base set's independent columns.
fn arm<const N: usize>(file: &str, joints: Option<&[&str]>) -> (SpatialArm<N>, Vec<usize>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../robots")
        .join(file);
    let names: Option<Vec<String>> = joints.map(|j| j.iter().map(|s| s.to_string()).collect());
    let c = Urdf::load(&path)
        .and_then(|u| u.chain(names.as_deref(), &BTreeMap::new()))
        .expect("a shipped URDF");
    let g = [0.0, 0.0, -9.81];
    let base = Model::from_chain(c.clone(), false, g)
        .expect("a shipped URDF")
        .base_parameters();
    let arm = c.spatial_arm::<N>(Vector3::from(g)).expect("N joints");
    (arm, base.independent)
}

fn inputs<T: Real, const N: usize>(
    pose: [f64; N],
) -> Vec<(Measurement<T, N>, ReferencePoint<T, N>)> {
    let r = SumOfSines::<T, N, 2> {
        offset: SVector::from_fn(|i, _| T::of(pose[i])),
        amplitude: SMatrix::repeat(T::of(0.3)),
        omega: SMatrix::from_fn(|i, j| T::of(0.7 + 0.1 * i as f64 + 0.9 * j as f64)),
        phase: SMatrix::zeros(),
    };
    (0..1024)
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

fn bench<T: Real, const N: usize, const Q: usize>(
    c: &mut Criterion,
    name: &str,
    a: &SpatialArm<N>,
    pose: [f64; N],
) {
    let model: Spatial<T, N> = a.chain::<T>();
    let data = inputs::<T, N>(pose);
    let mut i = 0usize;
    c.bench_function(&format!("regressors/{name}"), |b| {
        b.iter(|| {
            let (m, r) = &data[i & 1023];
            i = i.wrapping_add(1);
            black_box(ArmModel::<T, N, Q>::regressors(
                &model,
                black_box(&m.q),
                black_box(&m.qd),
                black_box(&r.qd),
                black_box(&r.qdd),
            ))
        })
    });
    let a0 = a.parameters::<Q>().map(|x| T::of(0.8 * x));
    let mut ctl = Controller::new(model, Config::with_paper_gains(a0)).expect("valid config");
    let dt = T::of(1e-3);
    c.bench_function(&format!("step/{name}"), |b| {
        b.iter(|| {
            let (m, r) = &data[i & 1023];
            i = i.wrapping_add(1);
            black_box(ctl.step(black_box(m), black_box(r), dt))
        })
    });
}

/// `Controller::step` on the base set: `QF` full columns selected into `QB` slots.
fn bench_base<T: Real, const N: usize, const QF: usize, const QB: usize>(
    c: &mut Criterion,
    name: &str,
    a: &SpatialArm<N>,
    columns: &[usize],
    pose: [f64; N],
) {
    let model = BaseModel::<Spatial<T, N>, QF, QB>::new(a.chain::<T>(), columns)
        .expect("the base set fits the build");
    let data = inputs::<T, N>(pose);
    // Â(0): 0.8 of the independent parameters' values (the dependent ones' shares left
    // out: the cost of a step does not depend on the values)
    let full = a.parameters::<QF>();
    let a0 = model.select(&full).map(|x| T::of(0.8 * x));
    let mut ctl = Controller::new(model, Config::with_paper_gains(a0)).expect("valid config");
    let dt = T::of(1e-3);
    let mut i = 0usize;
    c.bench_function(&format!("step-base/{name}"), |b| {
        b.iter(|| {
            let (m, r) = &data[i & 1023];
            i = i.wrapping_add(1);
            black_box(ctl.step(black_box(m), black_box(r), dt))
        })
    });
}

fn spatial(c: &mut Criterion) {
    let (ur5, ur5_base) = arm::<6>("ur5.urdf", None);
    use std::f64::consts::FRAC_PI_2 as H;
    let pose6 = [0.0, -H, H, -H, -H, 0.0];
    bench::<f64, 6, 60>(c, "ur5/f64", &ur5, pose6);
    bench::<f32, 6, 60>(c, "ur5/f32", &ur5, pose6);
    bench_base::<f64, 6, 60, 42>(c, "ur5/f64", &ur5, &ur5_base, pose6);
    bench_base::<f32, 6, 60, 42>(c, "ur5/f32", &ur5, &ur5_base, pose6);
    let (panda, panda_base) = arm::<7>(
        "panda.urdf",
        Some(&[
            "panda_joint1",
            "panda_joint2",
            "panda_joint3",
            "panda_joint4",
            "panda_joint5",
            "panda_joint6",
            "panda_joint7",
        ]),
    );
    use std::f64::consts::FRAC_PI_4 as Q;
    let pose7 = [0.0, -Q, 0.0, -3.0 * Q, 0.0, 2.0 * Q, Q];
    bench::<f64, 7, 70>(c, "panda/f64", &panda, pose7);
    bench::<f32, 7, 70>(c, "panda/f32", &panda, pose7);
    bench_base::<f64, 7, 70, 49>(c, "panda/f64", &panda, &panda_base, pose7);
    bench_base::<f32, 7, 70, 49>(c, "panda/f32", &panda, &panda_base, pose7);
}

criterion_group!(benches, spatial);
criterion_main!(benches);
