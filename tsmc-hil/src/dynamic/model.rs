//! [`Model`]: a URDF arm's model with its size chosen at run time: the controller's
//! regressors (`tsmc_core::spatial`), the plant's dynamics (`tsmc_plant::SpatialArm`),
//! its parameters and their base set.

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::{DMatrix, SMatrix, SVector, Vector3};
use rand::{Rng, SeedableRng};
use tsmc_core::spatial::Spatial;
use tsmc_core::ArmModel;
use tsmc_plant::{Dynamics, SpatialArm};

use super::base::BaseSet;
use super::vector;
use crate::scenario::urdf::{Urdf, UrdfChain};
use crate::Error;

/// The most joints a spatial chain can have (each size is compiled separately).
pub const MAX_SPATIAL_JOINTS: usize = 7;

/// The sized model behind [`Model`].
trait Erased: Send + Sync {
    fn regressor(&self, x: [&[f64]; 4]) -> Result<DMatrix<f64>, Error>;
    fn energy_regressor(&self, q: &[f64], qd: &[f64]) -> Result<Vec<f64>, Error>;
    fn mass_matrix(&self, q: &[f64]) -> Result<DMatrix<f64>, Error>;
    fn coriolis(&self, q: &[f64], qd: &[f64]) -> Result<DMatrix<f64>, Error>;
    fn gravity(&self, q: &[f64]) -> Result<Vec<f64>, Error>;
    fn forward_dynamics(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Result<Vec<f64>, Error>;
    fn parameters(&self) -> Vec<f64>;
    fn random_stack(&self, seed: u64, states: usize) -> DMatrix<f64>;
}

struct Sized<const N: usize, const Q: usize> {
    chain: Spatial<f64, N>,
    arm: SpatialArm<N>,
    coulomb: [f64; N],
}

fn dmatrix<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_column_slice(R, C, m.as_slice())
}

impl<const N: usize, const Q: usize> Erased for Sized<N, Q> {
    fn regressor(&self, x: [&[f64]; 4]) -> Result<DMatrix<f64>, Error> {
        let q = vector::<N>("q", x[0])?;
        let qd = vector::<N>("qd", x[1])?;
        let qd_r = vector::<N>("qd_r", x[2])?;
        let qdd_r = vector::<N>("qdd_r", x[3])?;
        let y: SMatrix<f64, N, Q> = self.chain.torque_regressor(&q, &qd, &qd_r, &qdd_r);
        Ok(dmatrix(&y))
    }

    fn energy_regressor(&self, q: &[f64], qd: &[f64]) -> Result<Vec<f64>, Error> {
        let h: SVector<f64, Q> = self
            .chain
            .energy_regressor(&vector::<N>("q", q)?, &vector::<N>("qd", qd)?);
        Ok(h.iter().copied().collect())
    }

    fn mass_matrix(&self, q: &[f64]) -> Result<DMatrix<f64>, Error> {
        Ok(dmatrix(&self.arm.mass_matrix(&vector::<N>("q", q)?)))
    }

    fn coriolis(&self, q: &[f64], qd: &[f64]) -> Result<DMatrix<f64>, Error> {
        Ok(dmatrix(
            &self
                .arm
                .coriolis(&vector::<N>("q", q)?, &vector::<N>("qd", qd)?),
        ))
    }

    fn gravity(&self, q: &[f64]) -> Result<Vec<f64>, Error> {
        Ok(self
            .arm
            .gravity(&vector::<N>("q", q)?)
            .iter()
            .copied()
            .collect())
    }

    fn forward_dynamics(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Result<Vec<f64>, Error> {
        let (q, qd, tau) = (
            vector::<N>("q", q)?,
            vector::<N>("qd", qd)?,
            vector::<N>("tau", tau)?,
        );
        let rhs = self.arm.remove_bias(&tau, &q, &qd) - self.arm.friction(&qd);
        let m = self.arm.mass_matrix(&q);
        let qdd = m
            .cholesky()
            .map(|c| c.solve(&rhs))
            .ok_or_else(|| Error::Input {
                field: "q".into(),
                message: "the mass matrix is not positive definite here".into(),
            })?;
        Ok(qdd.iter().copied().collect())
    }

    fn parameters(&self) -> Vec<f64> {
        let p = tsmc_core::spatial::SpatialParams {
            bodies: self.arm.bodies,
            viscous: self.arm.viscous,
            coulomb: self.coulomb,
        }
        .parameters::<Q>();
        p.iter().copied().collect()
    }

    fn random_stack(&self, seed: u64, states: usize) -> DMatrix<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut w = DMatrix::zeros(states * N, Q);
        for k in 0..states {
            let mut draw = |r: f64| SVector::<f64, N>::from_fn(|_, _| rng.random_range(-r..r));
            let (q, qd, qd_r, qdd_r) = (draw(3.2), draw(2.0), draw(2.0), draw(4.0));
            let y: SMatrix<f64, N, Q> = self.chain.torque_regressor(&q, &qd, &qd_r, &qdd_r);
            w.view_mut((k * N, 0), (N, Q)).copy_from(&y);
        }
        w
    }
}

/// A URDF arm's model: the controller's regressors and the plant's dynamics, in the
/// order of its controlled joints, with Pinocchio's ten parameters a body
/// (`[m, m·cx, m·cy, m·cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`, about the body frame's
/// origin) and, with `friction`, each joint's viscous then Coulomb coefficient.
///
/// ```
/// use std::collections::BTreeMap;
/// use tsmc_hil::dynamic::Model;
/// let panda = ["panda_joint1", "panda_joint2", "panda_joint3", "panda_joint4",
///              "panda_joint5", "panda_joint6", "panda_joint7"].map(String::from);
/// let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/panda.urdf");
/// let m = Model::from_urdf(root.as_ref(), Some(&panda), &BTreeMap::new(), false, [0.0, 0.0, -9.81])?;
/// assert_eq!((m.joints(), m.parameter_count()), (7, 70));
/// // Y A = M q̈r + C q̇r + G
/// let (q, qd, qdr, qddr) = ([0.1; 7], [0.2; 7], [-0.3; 7], [0.4; 7]);
/// let ya = m.regressor([&q, &qd, &qdr, &qddr])? * nalgebra::DVector::from_vec(m.parameters());
/// let want = m.mass_matrix(&q)? * nalgebra::DVector::from_row_slice(&qddr)
///     + m.coriolis(&q, &qd)? * nalgebra::DVector::from_row_slice(&qdr)
///     + nalgebra::DVector::from_vec(m.gravity(&q)?);
/// assert!((ya - want).amax() < 1e-10);
/// # Ok::<(), tsmc_hil::Error>(())
/// ```
pub struct Model {
    inner: Box<dyn Erased>,
    chain: UrdfChain,
    friction: bool,
}

impl Model {
    /// The model of `path`'s chain: `joints` controlled (default every movable joint
    /// that mimics none), the others locked at `locked[name]` or 0, gravity in the
    /// root link's frame.
    pub fn from_urdf(
        path: &Path,
        joints: Option<&[String]>,
        locked: &BTreeMap<String, f64>,
        friction: bool,
        gravity: [f64; 3],
    ) -> Result<Model, Error> {
        let chain = Urdf::load(path)?.chain(joints, locked)?;
        Model::from_chain(chain, friction, gravity)
    }

    /// The model of a chain read from a URDF.
    pub fn from_chain(chain: UrdfChain, friction: bool, gravity: [f64; 3]) -> Result<Model, Error> {
        if let Some(i) = gravity.iter().position(|g| !g.is_finite()) {
            return Err(Error::Input {
                field: format!("gravity[{i}]"),
                message: format!("{} given, must be finite", gravity[i]),
            });
        }
        let g = Vector3::from(gravity);
        let n = chain.joints.len();
        let inner = with_spatial_size!(n, friction, |N, Q| sized::<N, Q>(&chain, g)).ok_or_else(
            || Error::Input {
                field: "joints".into(),
                message: format!("{n} controlled joints, at most {MAX_SPATIAL_JOINTS} supported"),
            },
        )??;
        Ok(Model {
            inner,
            chain,
            friction,
        })
    }

    /// The number of controlled joints.
    pub fn joints(&self) -> usize {
        self.chain.joints.len()
    }

    /// The number of parameters (`10n`, or `12n` with friction).
    pub fn parameter_count(&self) -> usize {
        self.joints() * if self.friction { 12 } else { 10 }
    }

    /// The chain as read from the URDF (names, bodies, limits, the tool point).
    pub fn chain(&self) -> &UrdfChain {
        &self.chain
    }

    /// Each parameter's name in URDF terms: `<link>.m`, `<link>.mcx` … `<link>.Izz` for
    /// the body of each joint (named by the joint's child link), then
    /// `<joint>.viscous` and `<joint>.coulomb`.
    pub fn parameter_names(&self) -> Vec<String> {
        self.chain.parameter_names(self.friction)
    }

    /// The URDF's parameter vector `A`.
    pub fn parameters(&self) -> Vec<f64> {
        self.inner.parameters()
    }

    /// `Y(q, q̇, q̇r, q̈r)` (`n × Q`): `Y A = M q̈r + C q̇r + G (+ F)`.
    pub fn regressor(&self, x: [&[f64]; 4]) -> Result<DMatrix<f64>, Error> {
        self.inner.regressor(x)
    }

    /// `H(q, q̇)` (length `Q`): `Hᵀ A` is the kinetic plus potential energy (zero at the
    /// base frame's origin).
    pub fn energy_regressor(&self, q: &[f64], qd: &[f64]) -> Result<Vec<f64>, Error> {
        self.inner.energy_regressor(q, qd)
    }

    /// `M(q)` of the plant (CRBA).
    pub fn mass_matrix(&self, q: &[f64]) -> Result<DMatrix<f64>, Error> {
        self.inner.mass_matrix(q)
    }

    /// `C(q, q̇)` of the plant (the Christoffel one).
    pub fn coriolis(&self, q: &[f64], qd: &[f64]) -> Result<DMatrix<f64>, Error> {
        self.inner.coriolis(q, qd)
    }

    /// `G(q)` of the plant.
    pub fn gravity(&self, q: &[f64]) -> Result<Vec<f64>, Error> {
        self.inner.gravity(q)
    }

    /// `q̈ = M⁻¹(τ − C q̇ − G − F_viscous)` of the plant.
    pub fn forward_dynamics(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Result<Vec<f64>, Error> {
        self.inner.forward_dynamics(q, qd, tau)
    }

    /// The base parameter set from the regressor at 40·Q/n random states (seeded: the
    /// same set every call).
    pub fn base_parameters(&self) -> BaseSet {
        let states = (40 * self.parameter_count()).div_ceil(self.joints());
        let w = self.inner.random_stack(0x7A5C, states);
        BaseSet::from_stacked(&w, self.parameter_names())
    }
}

fn sized<const N: usize, const Q: usize>(
    chain: &UrdfChain,
    g: Vector3<f64>,
) -> Result<Box<dyn Erased>, Error> {
    let size = || Error::Input {
        field: "joints".into(),
        message: format!("{} joints, {N} expected", chain.joints.len()),
    };
    let arm = chain.spatial_arm::<N>(g).ok_or_else(size)?;
    let spatial = Spatial::new(arm.joints, g).map_err(|e| Error::Input {
        field: "gravity".into(),
        message: e.to_string(),
    })?;
    let coulomb = chain.coulomb.clone().try_into().map_err(|_| size())?;
    Ok(Box::new(Sized::<N, Q> {
        chain: spatial,
        arm,
        coulomb,
    }))
}
