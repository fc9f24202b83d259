//! The arms a scenario can describe, each with the plant that simulates it and the
//! model its controller uses, and the one place that turns a scenario's run-time choice
//! of arm into the compile-time sizes `N` (joints) and `Q` (parameters).

use nalgebra::SVector;
use tsmc_core::{ArmModel, Planar, PlanarLink, PlanarParams, Real, TwoLink, TwoLinkParams};
use tsmc_plant::{Body, Dynamics, PlanarArm, TwoLinkArm};

use crate::scenario::{ArmSpec, PlanarSpec, Scenario, ScenarioError};

/// An arm as the closed loop needs it: plant dynamics, the controller's model, the true
/// parameter vector.
pub trait Arm<const N: usize, const Q: usize>: Dynamics<N> + Clone {
    /// The controller's model in scalar type `T`.
    type Model<T: Real>: ArmModel<T, N, Q> + Clone;
    /// The controller's model (what it knows: kinematics and gravity).
    fn model<T: Real>(&self) -> Self::Model<T>;
    /// The true parameter vector `A`, from the physical parameters.
    fn parameters(&self) -> SVector<f64, Q>;
}

impl Arm<2, 7> for TwoLinkArm {
    type Model<T: Real> = TwoLink<T>;

    fn model<T: Real>(&self) -> TwoLink<T> {
        TwoLink { g: T::of(self.g) }
    }

    fn parameters(&self) -> SVector<f64, 7> {
        TwoLinkParams {
            m1: self.m1,
            m2: self.m2,
            l1: self.l1,
            l2: self.l2,
            lc1: self.lc1,
            lc2: self.lc2,
            i1: self.i1,
            i2: self.i2,
            v1: self.v1,
            v2: self.v2,
            g: self.g,
        }
        .parameters()
    }
}

/// The core's description of the plant's links.
fn core_links<T: Real, const N: usize>(links: &[Body; N]) -> [PlanarLink<T>; N] {
    links.map(|b| PlanarLink {
        mass: T::of(b.mass),
        length: T::of(b.length),
        com: T::of(b.com),
        inertia: T::of(b.inertia),
        friction: T::of(b.friction),
    })
}

impl<const N: usize, const Q: usize> Arm<N, Q> for PlanarArm<N> {
    type Model<T: Real> = Planar<T, N>;

    fn model<T: Real>(&self) -> Planar<T, N> {
        Planar {
            lengths: self.links.map(|b| T::of(b.length)),
            g: T::of(self.g),
        }
    }

    fn parameters(&self) -> SVector<f64, Q> {
        PlanarParams::<f64, N> {
            links: core_links(&self.links),
            g: self.g,
        }
        .parameters::<Q>()
    }
}

/// Something to do with the scenario's arm once its sizes are known.
pub trait Visit {
    /// What it returns.
    type Out;
    /// Does it for `arm`, `N` joints, `Q` parameters.
    fn visit<A: Arm<N, Q>, const N: usize, const Q: usize>(self, s: &Scenario, arm: A)
        -> Self::Out;
}

/// The chain of exactly `N` links.
fn chain<const N: usize>(p: &PlanarSpec) -> Option<PlanarArm<N>> {
    let links: [Body; N] = p.links.clone().try_into().ok()?;
    Some(PlanarArm { links, g: p.g })
}

/// The largest planar chain a scenario can describe (each size is compiled separately).
pub const MAX_PLANAR_LINKS: usize = 6;

/// Calls `v.visit` with the scenario's arm and its sizes: the two-link arm of Section
/// 4 (`N = 2`, `Q = 7`) or a planar chain (`N` = 1 to [`MAX_PLANAR_LINKS`], `Q = 3N`).
pub fn visit<V: Visit>(s: &Scenario, v: V) -> Result<V::Out, ScenarioError> {
    let p = match &s.arm {
        ArmSpec::TwoLink(a) => return Ok(v.visit::<_, 2, 7>(s, *a)),
        ArmSpec::Planar(p) => p,
    };
    let too_many = || {
        ScenarioError(format!(
            "scenario field `arm.links`: 1 to {MAX_PLANAR_LINKS} links supported, {} given",
            p.links.len()
        ))
    };
    match p.links.len() {
        1 => chain::<1>(p).map(|a| v.visit::<_, 1, 3>(s, a)),
        2 => chain::<2>(p).map(|a| v.visit::<_, 2, 6>(s, a)),
        3 => chain::<3>(p).map(|a| v.visit::<_, 3, 9>(s, a)),
        4 => chain::<4>(p).map(|a| v.visit::<_, 4, 12>(s, a)),
        5 => chain::<5>(p).map(|a| v.visit::<_, 5, 15>(s, a)),
        6 => chain::<6>(p).map(|a| v.visit::<_, 6, 18>(s, a)),
        _ => None,
    }
    .ok_or_else(too_many)
}
