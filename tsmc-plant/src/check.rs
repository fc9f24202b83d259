//! The identity checks of [`tsmc_core::identities`], plus the comparisons with an
//! independent model of the arm: a controller model checked against a plant.

use nalgebra::SVector;
use tsmc_core::identities::{check, Residuals, State};
use tsmc_core::ArmModel;

use crate::Dynamics;

/// [`tsmc_core::identities::check`] at `state`, with the three comparisons against
/// `arm` filled in (each relative to `1 +` the size of the terms compared):
///
/// - `torque`: `Y(Θ,Θ̇,Θ̇r,Θ̈r)A = M Θ̈r + C Θ̇r + G + F` with the plant's terms;
/// - `energy`: `HᵀA = E` (kinetic plus potential; a constant offset in the potential,
///   such as a different zero height, shows up here and nowhere else);
/// - `dissipation`: `ΦᵀA = FᵀΘ̇`.
///
/// ```
/// use nalgebra::SVector;
/// use tsmc_core::identities::{State, TOLERANCE};
/// use tsmc_core::{PlanarLink, PlanarParams};
/// use tsmc_plant::{check_model, Body, PlanarArm};
/// let link = PlanarLink { mass: 1.0, length: 0.5, com: 0.25, inertia: 0.02, friction: 0.1 };
/// let params = PlanarParams::<f64, 3> { links: [link; 3], g: 9.81 };
/// let body = Body { mass: 1.0, length: 0.5, com: 0.25, inertia: 0.02, friction: 0.1 };
/// let plant = PlanarArm { links: [body; 3], g: 9.81 };
/// let v = |a: f64| SVector::<f64, 3>::new(a, -0.5 * a, 0.3);
/// let state = State { q: v(0.4), qd: v(1.0), qdd: v(-2.0), qd_r: v(0.7), qdd_r: v(1.2) };
/// let r = check_model(&params.model(), &params.parameters::<9>(), &plant, &state);
/// r.within(TOLERANCE).expect("model and plant agree");
/// ```
pub fn check_model<M, D, const N: usize, const Q: usize>(
    model: &M,
    a: &SVector<f64, Q>,
    arm: &D,
    state: &State<N>,
) -> Residuals
where
    M: ArmModel<f64, N, Q>,
    D: Dynamics<N>,
{
    let mut r = check(model, a, state);
    let State {
        q, qd, qd_r, qdd_r, ..
    } = state;
    let terms = arm.terms(q, qd);
    let (mq, cq, f) = (terms.m * qdd_r, terms.c * qd_r, arm.friction(qd));
    let expect = mq + cq + terms.g + f;
    let got = model.torque_regressor(q, qd, qd_r, qdd_r) * a;
    let size = 1.0 + mq.amax() + cq.amax() + terms.g.amax() + f.amax();
    r.torque = Some((got - expect).amax() / size);
    let (e_model, e_arm) = (model.energy_regressor(q, qd).dot(a), arm.energy(q, qd));
    r.energy = Some((e_model - e_arm).abs() / (1.0 + e_arm.abs()));
    let (p_model, p_arm) = (model.dissipation_regressor(q, qd).dot(a), f.dot(qd));
    r.dissipation = Some((p_model - p_arm).abs() / (1.0 + p_arm.abs()));
    r
}
