//! The arms a scenario can describe, each with the plant that simulates it and the
//! model its controller uses, and the one place that turns a scenario's run-time choice
//! of arm into the compile-time sizes `N` (joints) and `Q` (parameters).

use nalgebra::SVector;
use tsmc_core::{ArmModel, Planar, Real, Spatial, TwoLink, TwoLinkParams};
use tsmc_plant::{Dynamics, PlanarArm, SpatialArm, TwoLinkArm};

use std::sync::Arc;

use tsmc_core::base::BaseModel;

use crate::dynamic::BaseSet;
use crate::scenario::{ArmSpec, ParameterSet, Scenario, ScenarioError};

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
    /// How many of the `Q` slots carry a parameter: `Q`, but for a base-set arm whose
    /// build has more slots than its base parameters (the rest are inert,
    /// `tsmc_core::base`), which reports leave out.
    fn used_parameters(&self) -> usize {
        Q
    }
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

/// A URDF arm whose controller estimates its base parameters: the plant is the
/// [`SpatialArm`]; the model is [`BaseModel`] on the spatial model's `QF` columns, in
/// `Q` slots (at least the base count: [`base_slots`]).
#[derive(Debug, Clone)]
pub struct BaseArm<const N: usize, const QF: usize> {
    /// The plant.
    pub arm: SpatialArm<N>,
    /// The base set of the arm's full parameters.
    pub base: Arc<BaseSet>,
}

/// The slots a base-set build of `n` joints has: `7n` (`9n` with friction). A
/// revolute joint's body leaves at most seven base parameters after its mass and two
/// inertia terms are regrouped into the body before it (Mayeda, Yoshida & Osuka, IEEE
/// T-RA 6(3), 1990), a prismatic one fewer, and the friction columns are all
/// independent: every chain fits, and one build takes every arm of its size.
pub const fn base_slots(n: usize, friction: bool) -> usize {
    if friction {
        9 * n
    } else {
        7 * n
    }
}

impl<const N: usize, const QF: usize> Dynamics<N> for BaseArm<N, QF> {
    fn mass_matrix(&self, q: &SVector<f64, N>) -> nalgebra::SMatrix<f64, N, N> {
        self.arm.mass_matrix(q)
    }
    fn coriolis(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> nalgebra::SMatrix<f64, N, N> {
        self.arm.coriolis(q, qd)
    }
    fn gravity(&self, q: &SVector<f64, N>) -> SVector<f64, N> {
        self.arm.gravity(q)
    }
    fn friction(&self, qd: &SVector<f64, N>) -> SVector<f64, N> {
        self.arm.friction(qd)
    }
    fn potential(&self, q: &SVector<f64, N>) -> f64 {
        self.arm.potential(q)
    }
    fn remove_bias(
        &self,
        tau: &SVector<f64, N>,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        self.arm.remove_bias(tau, q, qd)
    }
    fn kinetic(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> f64 {
        self.arm.kinetic(q, qd)
    }
    fn terms(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> tsmc_plant::Terms<N> {
        self.arm.terms(q, qd)
    }
    fn with_tip_payload(&self, mass: f64) -> Self {
        // the base set depends on the kinematics only: a payload changes the values
        BaseArm {
            arm: self.arm.with_tip_payload(mass),
            base: self.base.clone(),
        }
    }
}

impl<const N: usize, const QF: usize, const Q: usize> Arm<N, Q> for BaseArm<N, QF> {
    type Model<T: Real> = BaseModel<Spatial<T, N>, QF, Q>;

    fn model<T: Real>(&self) -> Self::Model<T> {
        // the base set has at most `Q` entries, in increasing order, below `QF`, by
        // construction (`visit_urdf` checks the count against the slots)
        BaseModel::new(self.arm.chain::<T>(), &self.base.independent)
            .unwrap_or_else(|_| unreachable!("base set checked against the build's slots"))
    }

    fn parameters(&self) -> SVector<f64, Q> {
        let full: SVector<f64, QF> = self.arm.parameters::<QF>();
        let values = self.base.values(full.as_slice());
        SVector::from_fn(|i, _| values.get(i).copied().unwrap_or(0.0))
    }

    fn used_parameters(&self) -> usize {
        self.base.independent.len()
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
    if u.parameter_set == ParameterSet::Base {
        let base = Arc::new(u.base_set(&chain)?);
        let (n, count) = (chain.joints.len(), base.independent.len());
        let slots = base_slots(n, u.friction);
        if count > slots {
            return Err(ScenarioError::field(
                "arm.parameter_set",
                format!(
                    "\"base\": the arm has {count} base parameters, a {n}-joint build has {slots} slots (7 a joint, 9 with friction); use \"full\""
                ),
            ));
        }
        if let Some(out) = with_spatial_size!(n, u.friction, |N, QF| {
            const B: usize = base_slots(N, QF == 12 * N);
            u.arm::<N>(&chain).map(|arm| {
                v.visit::<_, N, B>(
                    s,
                    BaseArm::<N, QF> {
                        arm,
                        base: base.clone(),
                    },
                )
            })
        })
        .flatten()
        {
            return Ok(out);
        }
        return Err(too_many_joints(&chain));
    }
    with_spatial_size!(chain.joints.len(), u.friction, |N, Q| u
        .arm::<N>(&chain)
        .map(|a| v.visit::<_, N, Q>(s, a)))
    .flatten()
    .ok_or_else(|| too_many_joints(&chain))
}

fn too_many_joints(chain: &crate::scenario::urdf::UrdfChain) -> ScenarioError {
    ScenarioError::field(
        "arm.joints",
        format!(
            "1 to {MAX_SPATIAL_JOINTS} controlled joints supported, {} given ({})",
            chain.joints.len(),
            chain.joint_names.join(", ")
        ),
    )
}
