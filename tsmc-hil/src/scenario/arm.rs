//! The arms a scenario can describe, each with the plant that simulates it and the
//! model its controller uses, and the one place that turns a scenario's run-time choice
//! of arm into the compile-time sizes `N` (joints) and `Q` (parameters).

use nalgebra::SVector;
use tsmc_core::{ArmModel, Planar, Real, Spatial, TwoLink, TwoLinkParams};
use tsmc_plant::{Dynamics, PlanarArm, SpatialArm, TwoLinkArm};

use crate::scenario::{ArmSpec, Scenario, ScenarioError};

/// What a model sends over a wire of its constants (the [`Arm::Model`] bound): for a
/// model of one's own arm, whose constants are compiled in, `impl WireModel<N> for
/// MyModel {}` (it sends none and takes none).
pub use tsmc_proto::WireModel;

/// An arm as the closed loop needs it: plant dynamics, the controller's model, the true
/// parameter vector.
pub trait Arm<const N: usize, const Q: usize>: Dynamics<N> + Clone + Send + Sync + 'static {
    /// The controller's model in scalar type `T`.
    type Model<T: Real>: ArmModel<T, N, Q> + WireModel<N> + Clone + Send + Sync + 'static;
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

impl<const N: usize, const Q: usize> Arm<N, Q> for PlanarArm<N> {
    type Model<T: Real> = Planar<T, N>;

    fn model<T: Real>(&self) -> Planar<T, N> {
        self.params::<T>().model()
    }

    fn parameters(&self) -> SVector<f64, Q> {
        self.params::<f64>().parameters::<Q>()
    }
}

impl<const N: usize, const Q: usize> Arm<N, Q> for SpatialArm<N> {
    type Model<T: Real> = Spatial<T, N>;

    fn model<T: Real>(&self) -> Spatial<T, N> {
        self.chain::<T>()
    }

    fn parameters(&self) -> SVector<f64, Q> {
        SpatialArm::parameters::<Q>(self)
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

/// The largest planar chain a scenario can describe (each size is compiled separately).
pub const MAX_PLANAR_LINKS: usize = 6;

/// The largest spatial chain a scenario can describe.
pub use crate::dynamic::MAX_SPATIAL_JOINTS;

/// Calls `v.visit` with the scenario's arm and its sizes: the two-link arm of Section
/// 4 (`N = 2`, `Q = 7`), a planar chain (`N` = 1 to [`MAX_PLANAR_LINKS`], `Q = 3N`) or
/// a URDF chain (`N` = 1 to [`MAX_SPATIAL_JOINTS`], `Q = 10N`, or `12N` with friction).
pub fn visit<V: Visit>(s: &Scenario, v: V) -> Result<V::Out, ScenarioError> {
    let p = match &s.arm {
        ArmSpec::TwoLink(a) => return Ok(v.visit::<_, 2, 7>(s, *a)),
        ArmSpec::Planar(p) => p,
        ArmSpec::Urdf(u) => return visit_urdf(s, u, v),
    };
    let too_many = || {
        ScenarioError::field(
            "arm.links",
            format!(
                "1 to {MAX_PLANAR_LINKS} links supported, {} given",
                p.links.len()
            ),
        )
    };
    match p.links.len() {
        1 => p.chain::<1>().map(|a| v.visit::<_, 1, 3>(s, a)),
        2 => p.chain::<2>().map(|a| v.visit::<_, 2, 6>(s, a)),
        3 => p.chain::<3>().map(|a| v.visit::<_, 3, 9>(s, a)),
        4 => p.chain::<4>().map(|a| v.visit::<_, 4, 12>(s, a)),
        5 => p.chain::<5>().map(|a| v.visit::<_, 5, 15>(s, a)),
        6 => p.chain::<6>().map(|a| v.visit::<_, 6, 18>(s, a)),
        _ => None,
    }
    .ok_or_else(too_many)
}

fn visit_urdf<V: Visit>(
    s: &Scenario,
    u: &crate::scenario::UrdfSpec,
    v: V,
) -> Result<V::Out, ScenarioError> {
    let chain = u.chain()?;
    with_spatial_size!(chain.joints.len(), u.friction, |N, Q| u
        .arm::<N>(&chain)
        .map(|a| v.visit::<_, N, Q>(s, a)))
    .flatten()
    .ok_or_else(|| {
        ScenarioError::field(
            "arm.joints",
            format!(
                "1 to {MAX_SPATIAL_JOINTS} controlled joints supported, {} given ({})",
                chain.joints.len(),
                chain.joint_names.join(", ")
            ),
        )
    })
}
