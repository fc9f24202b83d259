//! Helpers shared by the cross-crate tests: a minimal closed loop of the controller
//! around the plant, in either scalar type, and conversions.
#![forbid(unsafe_code)]

use nalgebra::SVector;
use tsmc_core::{ArmModel, Config, Controller, Measurement, Output, Real, SumOfSines, TwoLink};
use tsmc_plant::{Dynamics, Plant, PlantConfig, TwoLinkArm};

/// `f64` vector to `T`.
pub fn to_t<T: Real, const N: usize>(v: &SVector<f64, N>) -> SVector<T, N> {
    v.map(T::of)
}

/// `T` vector to `f64`.
pub fn to_f64<T: Real, const N: usize>(v: &SVector<T, N>) -> SVector<f64, N> {
    v.map(|x| x.to_f64())
}

/// One sample of a closed-loop run of an `N`-joint arm with `Q` parameters.
#[derive(Debug, Clone, Copy)]
pub struct SampleOf<T: Real, const N: usize, const Q: usize> {
    /// Sample time.
    pub t: f64,
    /// True positions.
    pub q: SVector<f64, N>,
    /// True velocities.
    pub qd: SVector<f64, N>,
    /// The controller's output.
    pub out: Output<T, N, Q>,
    /// `Â` after the step.
    pub a_hat: SVector<f64, Q>,
    /// The mass matrix at the sample.
    pub m: nalgebra::SMatrix<f64, N, N>,
}

/// Runs a controller (scalar `T`, `model`) around the plant of `plant_config` with
/// period `dt` for `steps` samples, the reference evaluated in `f64` and rounded to
/// `T`; calls `f` with each sample.
pub fn run_arm<T, M, D, const N: usize, const Q: usize, const K: usize>(
    model: M,
    config: Config<T, N, Q>,
    plant_config: PlantConfig<D, N>,
    reference: &SumOfSines<f64, N, K>,
    dt: f64,
    steps: usize,
    mut f: impl FnMut(&SampleOf<T, N, Q>),
) where
    T: Real,
    M: ArmModel<T, N, Q>,
    D: Dynamics<N> + Clone,
{
    let mut ctl = Controller::new(model, config).expect("valid config");
    let mut plant = Plant::new(plant_config);
    for k in 0..steps {
        let t = k as f64 * dt;
        plant.advance_to(t);
        let (q, qd) = plant.measure();
        let r = reference.evaluate(t);
        let r_t = tsmc_core::ReferencePoint {
            q: to_t(&r.q),
            qd: to_t(&r.qd),
            qdd: to_t(&r.qdd),
        };
        let m = Measurement {
            q: to_t(&q),
            qd: to_t(&qd),
        };
        let out = ctl.step(&m, &r_t, T::of(dt)).expect("step");
        plant.set_torque(to_f64(&out.torque));
        let st = plant.state();
        f(&SampleOf {
            t,
            q: st.q,
            qd: st.qd,
            out,
            a_hat: to_f64(&ctl.a_hat()),
            m: plant.arm().mass_matrix(&st.q),
        });
    }
}

/// One sample of a closed-loop run of the Section 4 arm.
pub type Sample<T> = SampleOf<T, 2, 7>;

/// Runs the controller (scalar `T`) around the Section 4 plant with period `dt` for
/// `steps` samples, the reference evaluated in `f64` and rounded to `T`; calls `f` with
/// each sample.
pub fn run<T: Real>(
    config: Config<T, 2, 7>,
    plant_config: PlantConfig<TwoLinkArm, 2>,
    reference: &SumOfSines<f64, 2, 2>,
    dt: f64,
    steps: usize,
    f: impl FnMut(&Sample<T>),
) where
    TwoLink<T>: ArmModel<T, 2, 7>,
{
    let model = TwoLink {
        g: T::of(plant_config.arm.g),
    };
    run_arm(model, config, plant_config, reference, dt, steps, f);
}
