//! Scenarios: TOML files describing one experiment, with command-line overrides; the
//! table of their keys and the rule of each ([`keys`]), checked whenever a scenario is
//! made or run ([`Scenario::check`]); the arms they describe ([`Arm`]; a URDF arm in
//! [`urdf`]) and the exciting reference's optimiser ([`exciting`]).

pub(crate) mod arm;
pub mod exciting;
pub mod keys;
pub(crate) mod link;
pub mod urdf;
pub(crate) mod validate;

pub use arm::{base_slots, visit, Arm, BaseArm, Visit, WireModel, MAX_PLANAR_LINKS};
pub use link::{LatePolicy, LinkConfig, NodeStep};

use std::fmt;
use std::path::Path;

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use tsmc_core::{Config, Gains, OddRatio, Options, ParamBox, Real, SumOfSines};
use tsmc_plant::{
    Body, Disturbance, PayloadChange, PlanarArm, PlantConfig, SensorConfig, TwoLinkArm,
};

/// The paper's Section 4 scenario, shipped in the repository and built into the binary.
pub const SECTION4: &str = include_str!("../../../scenarios/section4.toml");

/// Section 4 with the generic planar model in place of (28).
pub const SECTION4_PLANAR: &str = include_str!("../../../scenarios/section4_planar.toml");
/// Section 4 with the optimised exciting reference (`tsmc-hil optimise-reference`).
pub const SECTION4_FOURIER: &str = include_str!("../../../scenarios/section4_fourier.toml");
/// The planar model with the optimised exciting reference.
pub const SECTION4_PLANAR_FOURIER: &str =
    include_str!("../../../scenarios/section4_planar_fourier.toml");
/// The scenarios `tsmc-hil convergence` runs by default: the paper's reference and the
/// optimised one, for the model (28) and the planar model (file, text).
pub const CONVERGENCE_SCENARIOS: [(&str, &str); 4] = [
    ("scenarios/section4.toml", SECTION4),
    ("scenarios/section4_fourier.toml", SECTION4_FOURIER),
    ("scenarios/section4_planar.toml", SECTION4_PLANAR),
    (
        "scenarios/section4_planar_fourier.toml",
        SECTION4_PLANAR_FOURIER,
    ),
];

/// The shipped three-link scenario (planar model, emulated link).
pub const THREE_LINK: &str = include_str!("../../../scenarios/three_link.toml");

/// A per-joint (or per-parameter) value: one number for all, or one each.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "a number, or a list of numbers (one a joint or parameter)"
)]
pub enum Each {
    /// The same value everywhere.
    All(f64),
    /// One value each.
    List(Vec<f64>),
}

impl Each {
    /// The values as a vector of `N`, or an error naming `field`.
    pub fn vector<const N: usize>(&self, field: &str) -> Result<SVector<f64, N>, ScenarioError> {
        match self {
            Each::All(x) => Ok(SVector::repeat(*x)),
            Each::List(v) if v.len() == N => Ok(SVector::from_column_slice(v)),
            Each::List(v) => Err(ScenarioError::field(
                field,
                format!("{N} entries expected, {} given", v.len()),
            )),
        }
    }

    /// The values as `Q` slots of which the first `used` are parameters (a base-set
    /// build's: `tsmc_core::base`): one number fills those, a list has `used` entries,
    /// and the inert slots after them take `pad`.
    pub fn slots<const Q: usize>(
        &self,
        field: &str,
        used: usize,
        pad: f64,
    ) -> Result<SVector<f64, Q>, ScenarioError> {
        match self {
            Each::All(x) if used < Q => {
                Ok(SVector::from_fn(|i, _| if i < used { *x } else { pad }))
            }
            Each::List(v) if used < Q && v.len() == used => {
                Ok(SVector::from_fn(|i, _| v.get(i).copied().unwrap_or(pad)))
            }
            Each::List(v) if used < Q => Err(ScenarioError::field(
                field,
                format!(
                    "{used} entries expected (one a parameter), {} given",
                    v.len()
                ),
            )),
            _ => self.vector::<Q>(field),
        }
    }

    /// The first value (for reports).
    pub fn first(&self) -> f64 {
        match self {
            Each::All(x) => *x,
            Each::List(v) => v.first().copied().unwrap_or(f64::NAN),
        }
    }
}

impl From<Vec<f64>> for Each {
    fn from(v: Vec<f64>) -> Self {
        Each::List(v)
    }
}

/// `rows` as `N` rows of two (one row a joint), or an error naming `field`.
fn pairs<const N: usize>(
    field: &str,
    rows: &[[f64; 2]],
) -> Result<SMatrix<f64, N, 2>, ScenarioError> {
    if rows.len() != N {
        return Err(ScenarioError::field(
            field,
            format!("{N} rows expected (one a joint), {} given", rows.len()),
        ));
    }
    Ok(SMatrix::from_fn(|i, j| rows.get(i).map_or(0.0, |r| r[j])))
}

/// A two-harmonic Fourier series as the node's sines: `a sin(nωt) + b cos(nωt) =
/// √(a²+b²) sin(nωt + atan2(b, a))`, harmonic `n` (of `harmonics`) at `n·omega_f`; `a`
/// the sine and `b` the cosine coefficients, a row a joint.
pub fn fourier_sines<const N: usize>(
    offset: SVector<f64, N>,
    harmonics: &SMatrix<f64, N, 2>,
    a: &SMatrix<f64, N, 2>,
    b: &SMatrix<f64, N, 2>,
    omega_f: f64,
) -> SumOfSines<f64, N, 2> {
    SumOfSines {
        offset,
        amplitude: a.zip_map(b, f64::hypot),
        omega: harmonics.map(|n| n * omega_f),
        phase: b.zip_map(a, f64::atan2),
    }
}

/// The scalar type the controller runs in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// Single precision, as on an MCU with a single-precision FPU.
    F32,
    /// Double precision.
    F64,
}

impl Precision {
    /// Both, single first.
    pub const ALL: [Precision; 2] = [Precision::F32, Precision::F64];

    /// The name as the scenario and the CLI spell it: `f32`, `f64`.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }
}

/// The control law: the paper's, or one of the baselines it argues against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Law {
    /// The paper's law with the scenario's gains.
    Paper,
    /// A linear surface: `p = r = 1` (conventional adaptive sliding control).
    Linear,
    /// Tracking-error adaptation only: `γ = 0` (no energy-based prediction error).
    TrackingOnly,
    /// No adaptation (`Γ = 0`), `Â` stays at `Â(0)`; the switching gain is the
    /// scenario's `rho` (`compare` raises it until it tracks as well as the paper's law).
    NoAdaptation,
}

impl Law {
    /// All laws, the paper's first.
    pub const ALL: [Law; 4] = [
        Law::Paper,
        Law::Linear,
        Law::TrackingOnly,
        Law::NoAdaptation,
    ];

    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Law::Paper => "paper",
            Law::Linear => "linear",
            Law::TrackingOnly => "tracking-only",
            Law::NoAdaptation => "no-adaptation",
        }
    }
}

/// The one of `all` whose name is `text`, or an error naming `field` and the names.
fn by_name<T: Copy>(
    all: &[T],
    name: fn(T) -> &'static str,
    field: &str,
    text: &str,
) -> Result<T, crate::Error> {
    all.iter()
        .copied()
        .find(|x| name(*x) == text)
        .ok_or_else(|| {
            let names: Vec<&str> = all.iter().map(|x| name(*x)).collect();
            crate::Error::Input {
                field: field.into(),
                message: format!("`{text}` given, must be one of {}", names.join(", ")),
            }
        })
}

impl std::str::FromStr for Law {
    type Err = crate::Error;

    /// A name of [`Law::name`]: `paper`, `linear`, `tracking-only`, `no-adaptation`.
    fn from_str(text: &str) -> Result<Law, crate::Error> {
        by_name(&Law::ALL, Law::name, "controller.law", text)
    }
}

impl std::str::FromStr for Precision {
    type Err = crate::Error;

    /// `f32` or `f64`.
    fn from_str(text: &str) -> Result<Precision, crate::Error> {
        by_name(&Precision::ALL, Precision::name, "precision", text)
    }
}

impl fmt::Display for Law {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Controller section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// Which law.
    pub law: Law,
    /// `Λ` diagonal.
    pub lambda: Each,
    /// `K` diagonal.
    pub k: Each,
    /// `P` diagonal (switching gain).
    pub rho: Each,
    /// `Γ` diagonal (one a parameter).
    pub adaptation: Each,
    /// `γ`.
    pub gamma: f64,
    /// `λf`.
    pub lambda_f: f64,
    /// `p` as `[z1, z2]`.
    #[serde(deserialize_with = "exactly_two")]
    pub p: [u32; 2],
    /// `r` as `[z1, z2]`.
    #[serde(deserialize_with = "exactly_two")]
    pub r: [u32; 2],
    /// `Â(0)`, one a parameter (empty with `a_hat0_scale`).
    #[serde(default)]
    pub a_hat0: Vec<f64>,
    /// `Â(0)` as this multiple of the arm's true parameters (instead of `a_hat0`): for
    /// an arm of many parameters (a URDF arm has ten a body), a known perturbation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a_hat0_scale: Option<f64>,
    /// Guard floor on `|e|` (rad).
    pub error_floor: f64,
    /// Boundary-layer widths (option; absent: `sgn`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boundary_layer: Option<Each>,
    /// Projection box lower bounds (option; both bounds or neither).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub projection_lower: Option<Each>,
    /// Projection box upper bounds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub projection_upper: Option<Each>,
    /// Controller torque limit (option).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_limit: Option<Each>,
}

/// Initial state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// `Θ(0)`.
    pub q: Each,
    /// `Θ̇(0)`.
    pub qd: Each,
}

/// The form of the reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ReferenceKind {
    /// `θd_i = offset_i + Σ_j amplitude_ij sin(omega_ij t + phase_ij)`: any two sines a
    /// joint (Section 4's).
    #[default]
    Sines,
    /// A finite Fourier series of period `base_period` `T`, periodic by construction:
    /// `θd_i = offset_i + Σ_j sine_ij sin(n_ij ω_f t) + cosine_ij cos(n_ij ω_f t)` with
    /// `ω_f = 2π/T` and the harmonic numbers `n_ij = harmonics_ij` (two a joint: the
    /// node and the wire carry two terms a joint). The identification engineer's
    /// exciting trajectory (Swevers et al., 1997); `tsmc-hil optimise-reference` chooses
    /// the coefficients.
    Fourier,
}

impl ReferenceKind {
    fn is_sines(&self) -> bool {
        *self == ReferenceKind::Sines
    }
}

/// The reference trajectory: two terms a joint, as sines (`kind = "sines"`, the
/// default) or as a Fourier series (`kind = "fourier"`). The fields of the other kind
/// must be absent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSpec {
    /// Which form; absent: sines.
    #[serde(default, skip_serializing_if = "ReferenceKind::is_sines")]
    pub kind: ReferenceKind,
    /// Offsets.
    pub offset: Each,
    /// Sines: amplitudes, one row of two a joint.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub amplitude: Vec<[f64; 2]>,
    /// Sines: angular frequencies (rad/s).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub omega: Vec<[f64; 2]>,
    /// Sines: phases (rad).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub phase: Vec<[f64; 2]>,
    /// Fourier: the series' period `T` (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_period: Option<f64>,
    /// Fourier: harmonic numbers `n_ij ≥ 1`, one row of two a joint.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub harmonics: Vec<[u32; 2]>,
    /// Fourier: coefficients of `sin(n_ij ω_f t)` (rad), one row of two a joint.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sine: Vec<[f64; 2]>,
    /// Fourier: coefficients of `cos(n_ij ω_f t)` (rad), one row of two a joint.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cosine: Vec<[f64; 2]>,
}

/// Limits of the arm's motion, per joint: what `tsmc-hil optimise-reference` keeps an
/// exciting reference within (inverse-dynamics torque with the true parameters), and
/// what `tsmc-hil excitation` checks the scenario's reference against.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSpec {
    /// Lowest position (rad).
    pub q_min: Each,
    /// Highest position (rad).
    pub q_max: Each,
    /// Largest speed `|θ̇d|` (rad/s).
    pub qd_max: Each,
    /// Largest acceleration `|θ̈d|` (rad/s²).
    pub qdd_max: Each,
    /// Largest torque `|M θ̈d + C θ̇d + G + F|` (N m).
    pub torque_max: Each,
}

/// [`LimitsSpec`] for `N` joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits<const N: usize> {
    /// Lowest positions (rad).
    pub q_min: SVector<f64, N>,
    /// Highest positions (rad).
    pub q_max: SVector<f64, N>,
    /// Largest speeds (rad/s).
    pub qd_max: SVector<f64, N>,
    /// Largest accelerations (rad/s²).
    pub qdd_max: SVector<f64, N>,
    /// Largest torques (N m).
    pub torque_max: SVector<f64, N>,
}

/// A sinusoidal disturbance torque.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSpec {
    /// Amplitudes (N m).
    pub amplitude: Each,
    /// Angular frequencies (rad/s); absent: `2 + i` rad/s on joint `i` (from 0), the
    /// frequencies of the CLI's `--disturbance`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub omega: Option<Each>,
    /// Phases (rad).
    #[serde(default = "zero")]
    pub phase: Each,
}

/// Plant section: everything off unless given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    /// Longest integration substep (s).
    pub max_substep: f64,
    /// Disturbance torque.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disturbance: Option<DisturbanceSpec>,
    /// Coulomb friction levels (N m).
    #[serde(default = "zero")]
    pub coulomb: Each,
    /// Coulomb smoothing velocity (rad/s).
    #[serde(default = "default_coulomb_velocity")]
    pub coulomb_velocity: f64,
    /// Payload added at the tip.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload: Option<PayloadChange>,
    /// Actuator torque limits.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_limit: Option<Each>,
}

/// A pair `[z1, z2]` of exactly two whole numbers: serde's fixed-size array takes the
/// first two of a longer list and drops the rest silently (`[13, 15, 17]` ran as
/// `[13, 15]`), so the list is read whole and its length checked.
fn exactly_two<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[u32; 2], D::Error> {
    let v: Vec<u32> = Vec::deserialize(d)?;
    <[u32; 2]>::try_from(v.as_slice()).map_err(|_| {
        serde::de::Error::custom(format!(
            "2 entries expected (an odd ratio z1/z2), {} given",
            v.len()
        ))
    })
}

fn default_coulomb_velocity() -> f64 {
    1e-2
}

fn zero() -> Each {
    Each::All(0.0)
}

/// A planar chain of links (the controller uses [`tsmc_core::Planar`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanarSpec {
    /// Gravity (m/s²), along the base's −y.
    pub g: f64,
    /// The links from the base out.
    pub links: Vec<Body>,
}

/// The arm: which dynamics the plant simulates and which model the controller uses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case")]
pub enum ArmSpec {
    /// The arm of Section 4; the controller uses the model (28), seven parameters.
    TwoLink(TwoLinkArm),
    /// A planar chain of 1 to 6 links; the controller uses the planar model, `3N`
    /// parameters.
    Planar(PlanarSpec),
    /// A spatial serial chain of 1 to 7 joints read from a URDF; the controller uses
    /// the spatial model (`tsmc_core::spatial`), `10N` parameters (`12N` with friction).
    Urdf(UrdfSpec),
}

/// A URDF arm (`arm.model = "urdf"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfSpec {
    /// The URDF file. A relative path is taken from the scenario file's folder (from the
    /// working directory for a scenario given as text); it is stored resolved.
    pub urdf: std::path::PathBuf,
    /// The controlled joints, base out (default: every movable joint that mimics none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joints: Option<Vec<String>>,
    /// Positions of the other movable joints, which are locked (default 0).
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub locked: std::collections::BTreeMap<String, f64>,
    /// Gravity in the URDF's root link frame (m/s²).
    #[serde(default = "UrdfSpec::default_gravity")]
    pub gravity: [f64; 3],
    /// Whether the controller's model estimates each joint's viscous and Coulomb
    /// friction (`12N` parameters) or none (`10N`).
    #[serde(default)]
    pub friction: bool,
    /// Which parameters the controller estimates: the full set (ten a body) or the
    /// base set (the combinations motion identifies: fewer, `tsmc_core::base`).
    #[serde(default, skip_serializing_if = "ParameterSet::is_full")]
    pub parameter_set: ParameterSet,
}

/// The parameters a URDF arm's controller estimates (`arm.parameter_set`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ParameterSet {
    /// Ten a body (and two a joint with friction), Pinocchio's order.
    #[default]
    Full,
    /// The base set (Gautier 1990): `Y_b = Y_ind`, `A_b = A_ind + β A_dep`, computed
    /// when the scenario loads ([`crate::dynamic::BaseSet`]).
    Base,
}

impl ParameterSet {
    fn is_full(&self) -> bool {
        *self == ParameterSet::Full
    }
}

impl UrdfSpec {
    fn default_gravity() -> [f64; 3] {
        [0.0, 0.0, -9.81]
    }

    /// The chain the URDF describes, with this selection; a refusal names the URDF's
    /// element (file, line, column) or the key.
    pub fn chain(&self) -> Result<crate::scenario::urdf::UrdfChain, ScenarioError> {
        let to_err = |e: crate::scenario::urdf::UrdfError| {
            let field = if e.element.starts_with("arm.") {
                e.element.clone()
            } else {
                "arm.urdf".to_owned()
            };
            ScenarioError::field(&field, e.to_string())
        };
        crate::scenario::urdf::Urdf::load(&self.urdf)
            .and_then(|u| u.chain(self.joints.as_deref(), &self.locked))
            .map_err(to_err)
    }

    /// The number of controlled joints (reads the URDF when `joints` is not given; 0
    /// if it cannot be read, which validation reports).
    pub fn joint_count(&self) -> usize {
        match &self.joints {
            Some(j) => j.len(),
            None => self.chain().map_or(0, |c| c.joints.len()),
        }
    }

    /// The plant of exactly `N` joints, `None` for another number.
    pub fn arm<const N: usize>(
        &self,
        chain: &crate::scenario::urdf::UrdfChain,
    ) -> Option<tsmc_plant::SpatialArm<N>> {
        chain.spatial_arm::<N>(nalgebra::Vector3::from(self.gravity))
    }

    /// The base parameter set of `chain` with this scenario's friction choice and
    /// gravity (the same set every call: the random states are seeded).
    pub fn base_set(
        &self,
        chain: &crate::scenario::urdf::UrdfChain,
    ) -> Result<crate::dynamic::BaseSet, ScenarioError> {
        crate::dynamic::Model::from_chain(chain.clone(), self.friction, self.gravity)
            .map(|m| m.base_parameters())
            .map_err(|e| ScenarioError::field("arm.parameter_set", e.to_string()))
    }

    /// The number of parameters the controller estimates: `10N` (`12N` with
    /// friction), or the base set's count (0 when the URDF cannot be read, which
    /// validation reports).
    pub fn parameter_count(&self) -> usize {
        let full = self.joint_count() * if self.friction { 12 } else { 10 };
        match self.parameter_set {
            ParameterSet::Full => full,
            ParameterSet::Base => self
                .chain()
                .and_then(|c| self.base_set(&c))
                .map_or(0, |b| b.independent.len()),
        }
    }
}

impl PlanarSpec {
    /// The plant of exactly `N` links, `None` for another number.
    pub fn chain<const N: usize>(&self) -> Option<PlanarArm<N>> {
        let links: [Body; N] = self.links.clone().try_into().ok()?;
        Some(PlanarArm { links, g: self.g })
    }
}

impl ArmSpec {
    /// Number of joints.
    pub fn joints(&self) -> usize {
        match self {
            ArmSpec::TwoLink(_) => 2,
            ArmSpec::Planar(p) => p.links.len(),
            ArmSpec::Urdf(u) => u.joint_count(),
        }
    }

    /// Number of parameters the controller estimates.
    pub fn parameters(&self) -> usize {
        match self {
            ArmSpec::TwoLink(_) => 7,
            ArmSpec::Planar(p) => 3 * p.links.len(),
            ArmSpec::Urdf(u) => u.parameter_count(),
        }
    }

    /// Gravity.
    pub fn g(&self) -> f64 {
        match self {
            ArmSpec::TwoLink(a) => a.g,
            ArmSpec::Planar(p) => p.g,
            ArmSpec::Urdf(u) => nalgebra::Vector3::from(u.gravity).norm(),
        }
    }
}

/// One experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name.
    pub name: String,
    /// One line.
    #[serde(default)]
    pub description: String,
    /// Simulated time (s).
    pub duration: f64,
    /// Control period `Ts` (s).
    pub period: f64,
    /// The session clock at the first sample (s): the time the wire carries, at which
    /// the reference is evaluated, the link's outage is scheduled and the trace is
    /// stamped, runs from here; the plant (its disturbance and payload schedule) and
    /// the metrics' windows (`t ≥ 1 s`) count from the run's start. For resuming at a
    /// point of a long session, and for testing long sessions in short runs.
    #[serde(default)]
    pub start_time: f64,
    /// Controller scalar type.
    pub precision: Precision,
    /// Keep one trace row in this many periods.
    pub decimate: u32,
    /// Controller.
    pub controller: ControllerSpec,
    /// Arm (physical parameters, shared by plant and the true `A`).
    pub arm: ArmSpec,
    /// Initial state.
    pub initial: Initial,
    /// Reference.
    pub reference: ReferenceSpec,
    /// Motion limits (optional; needed by `tsmc-hil optimise-reference`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limits: Option<LimitsSpec>,
    /// Plant.
    pub plant: PlantSpec,
    /// Sensor.
    #[serde(default)]
    pub sensor: SensorConfig,
    /// The emulated serial link (used unless the ideal link is asked for).
    #[serde(default)]
    pub link: link::LinkConfig,
}

pub use crate::error::ScenarioError;

/// Whose text a scenario is parsed from: the user's (its errors quote its lines) or
/// this library's (a re-serialised scenario: they quote none).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Source {
    User,
    Ours,
}

/// Sets `path.to.field = value` in a TOML tree; `value` is parsed as TOML (a number, a
/// string in quotes or a bare word, an array `[1, 2]`).
pub fn set_field(root: &mut toml::Table, assignment: &str) -> Result<(), ScenarioError> {
    let (path, raw) = assignment.split_once('=').ok_or_else(|| {
        ScenarioError::new(format!("override `{assignment}`: expected key=value"))
    })?;
    let path = path.trim();
    let raw = raw.trim();
    let value: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(raw.to_owned())),
        Err(_) => toml::Value::String(raw.to_owned()),
    };
    keys::check_override(path, &value)?;
    set_path(root, path, value)
}

/// Sets the value at the dotted `path` of a TOML tree, making the tables on the way.
pub fn set_path(
    root: &mut toml::Table,
    path: &str,
    value: toml::Value,
) -> Result<(), ScenarioError> {
    if path.is_empty() || path.split('.').any(str::is_empty) {
        return Err(ScenarioError::new(format!("override `{path}`: empty key")));
    }
    let mut keys = path.split('.').peekable();
    let mut table = root;
    while let Some(key) = keys.next() {
        if keys.peek().is_none() {
            table.insert(key.to_owned(), value);
            return Ok(());
        }
        let entry = table
            .entry(key.to_owned())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        table = entry
            .as_table_mut()
            .ok_or_else(|| ScenarioError::field(path, format!("`{key}` is not a table")))?;
    }
    Err(ScenarioError::new(format!("override `{path}`: empty key")))
}

/// The reference of a URDF arm's scenario stays within the URDF's position and
/// velocity limits over the whole run (sampled at every control period, at most 10⁵
/// samples spread over the run); a refusal names the joint, the time and the limit.
fn within_urdf_limits<const N: usize>(
    s: &Scenario,
    u: &UrdfSpec,
    reference: &SumOfSines<f64, N, 2>,
) -> Result<(), ScenarioError> {
    let chain = u.chain()?;
    let samples = s.steps().clamp(1, 100_000);
    let dt = s.duration / samples as f64;
    for k in 0..=samples {
        let t = s.start_time + k as f64 * dt;
        let p = reference.evaluate(t);
        for (i, lim) in chain.limits.iter().enumerate().take(N) {
            let name = chain.joint_names.get(i).map_or("", |n| n.as_str());
            let (q, qd) = (p.q[i], p.qd[i]);
            if let (Some(lo), Some(hi)) = (lim.lower, lim.upper) {
                if q < lo || q > hi {
                    return Err(ScenarioError::field(
                        &format!("reference.offset[{i}]"),
                        format!(
                            "the reference of joint {i} ({name}) reaches {q:.4} at t = {t:.3} s, outside the URDF's limits [{lo}, {hi}]"
                        ),
                    ));
                }
            }
            if let Some(v) = lim.velocity {
                if qd.abs() > v {
                    return Err(ScenarioError::field(
                        &format!("reference.amplitude[{i}]"),
                        format!(
                            "the reference of joint {i} ({name}) moves at {qd:.4} at t = {t:.3} s, above the URDF's velocity limit {v}"
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

impl Scenario {
    /// The parameters' names where the arm gives them (a URDF arm's, in URDF terms:
    /// [`crate::scenario::urdf::UrdfChain::parameter_names`]); empty for the others.
    pub fn parameter_names(&self) -> Vec<String> {
        match &self.arm {
            ArmSpec::Urdf(u) => u.chain().map_or(Vec::new(), |c| match u.parameter_set {
                ParameterSet::Full => c.parameter_names(u.friction),
                // each base parameter by the independent one that stands for it
                ParameterSet::Base => u.base_set(&c).map_or(Vec::new(), |b| b.short_names()),
            }),
            _ => Vec::new(),
        }
    }

    /// The shipped Section 4 scenario.
    pub fn section4() -> Self {
        // The shipped file is tested to parse (tests::shipped_scenario_parses).
        Self::parse(SECTION4, &[]).unwrap_or_else(|e| unreachable!("shipped scenario: {e}"))
    }

    /// Parses TOML text, applies `key=value` overrides, and validates.
    pub fn parse(text: &str, overrides: &[String]) -> Result<Self, ScenarioError> {
        Self::parse_in(text, overrides, None, Source::User)
    }

    /// [`Scenario::parse`] of text this library wrote (a scenario re-serialised with
    /// values set, a JSON tree as TOML): its errors quote no line, which would be of a
    /// document the user never saw, only the key and the rule.
    fn parse_ours(text: &str, overrides: &[String]) -> Result<Self, ScenarioError> {
        Self::parse_in(text, overrides, None, Source::Ours)
    }

    /// [`Scenario::parse`] of a file's text: relative paths in it (`arm.urdf`) are
    /// taken from `dir`, the file's folder (from the working directory without one).
    fn parse_in(
        text: &str,
        overrides: &[String],
        dir: Option<&Path>,
        source: Source,
    ) -> Result<Self, ScenarioError> {
        let mut table: toml::Table =
            toml::from_str(text).map_err(|e| ScenarioError::new(format!("scenario: {e}")))?;
        // the file's own values, each by its row of the key table, before an override
        // can hide a bad one (`duration = "60"` under `--duration 2`), and where in the
        // user's own file the bad one is
        keys::check_tree(&table).map_err(|mut e| {
            let line = e
                .field
                .as_deref()
                .filter(|_| source == Source::User)
                .and_then(|f| keys::line_of(text, f));
            e.message = match (line, overrides.is_empty()) {
                (Some(n), true) => format!("{} (line {n} of the scenario)", e.message),
                (Some(n), false) => format!(
                    "{} (line {n} of the scenario file, checked before the overrides)",
                    e.message
                ),
                (None, false) => {
                    format!("{} (in the scenario file, before the overrides)", e.message)
                }
                (None, true) => e.message,
            };
            e
        })?;
        for o in overrides {
            set_field(&mut table, o)?;
        }
        // through text, so that toml's error shows the offending line in its table
        // (`[arm]`, `foo = 1`): a bare "unknown field `foo`" does not say where. The
        // user's own text where nothing was overridden (its line numbers are theirs).
        // Text the user did not write (overrides applied, or ours) is quoted by no line:
        // its errors give the key and the rule only.
        let users_lines = overrides.is_empty() && source == Source::User;
        let text = if overrides.is_empty() {
            text.to_owned()
        } else {
            toml::to_string(&table).map_err(|e| ScenarioError::new(format!("scenario: {e}")))?
        };
        let said = |e: &toml::de::Error| {
            if users_lines {
                format!("scenario: {e}")
            } else {
                format!("scenario: {}", e.message())
            }
        };
        // serde_path_to_error: a value of the wrong type names its key (`duration`,
        // `controller.k[1]`), as the validation of a value of the right type does
        let de = toml::Deserializer::parse(&text).map_err(|e| ScenarioError::new(said(&e)))?;
        let s: Scenario = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let message = match keys::find(&path) {
                // a key of the table: its rule, in the user's words (and where, when
                // the text is the user's own)
                Some(_) => {
                    let why = keys::explain(&path, e.inner().message());
                    match e.inner().span().filter(|_| users_lines) {
                        Some(span) => {
                            let before = &text[..span.start.min(text.len())];
                            let line = before.matches('\n').count() + 1;
                            format!("{why} (line {line} of the scenario)")
                        }
                        None => why,
                    }
                }
                None => said(e.inner()),
            };
            if path.is_empty() || path == "." {
                ScenarioError::new(message)
            } else {
                ScenarioError::field(&path, message)
            }
        })?;
        let mut s = s;
        if let ArmSpec::Urdf(u) = &mut s.arm {
            let joined = match dir {
                Some(d) if u.urdf.is_relative() => d.join(&u.urdf),
                _ => u.urdf.clone(),
            };
            u.urdf = std::path::absolute(&joined).unwrap_or(joined);
        }
        s.check()?;
        Ok(s)
    }

    /// A copy with `overrides` applied (`key=value`, the CLI's `--set`), validated.
    ///
    /// ```
    /// use tsmc_hil::Scenario;
    ///
    /// let s = Scenario::section4().with(&["controller.rho = 2.0", "duration = 1"])?;
    /// assert_eq!(s.duration, 1.0);
    /// let bad = Scenario::section4().with(&["arm.m1 = -2"]).unwrap_err();
    /// assert_eq!(bad.field.as_deref(), Some("arm.m1"));
    /// # Ok::<(), tsmc_hil::ScenarioError>(())
    /// ```
    pub fn with<S: AsRef<str>>(&self, overrides: &[S]) -> Result<Self, ScenarioError> {
        let o: Vec<String> = overrides.iter().map(|x| x.as_ref().to_owned()).collect();
        Self::parse_ours(&self.to_toml()?, &o)
    }

    /// A copy with each `(key, value)` set (the value as JSON: a number, a string, a
    /// list, a table), validated: [`Scenario::with`] for callers that hold values
    /// rather than TOML text (the Python package).
    pub fn with_values(
        &self,
        values: &[(String, serde_json::Value)],
    ) -> Result<Self, ScenarioError> {
        let mut table = self.to_table()?;
        for (key, value) in values {
            let v = toml::Value::try_from(value).map_err(|e| {
                ScenarioError::field(key, format!("{value} is not a TOML value ({e})"))
            })?;
            keys::check_override(key, &v)?;
            set_path(&mut table, key.trim(), v)?;
        }
        let text =
            toml::to_string(&table).map_err(|e| ScenarioError::new(format!("scenario: {e}")))?;
        Self::parse_ours(&text, &[])
    }

    /// The scenario as a TOML tree (what [`Scenario::to_toml`] prints).
    pub fn to_table(&self) -> Result<toml::Table, ScenarioError> {
        toml::Table::try_from(self).map_err(|e| ScenarioError::new(format!("scenario: {e}")))
    }

    /// The scenario as TOML text; [`Scenario::parse`] of it gives the same scenario.
    pub fn to_toml(&self) -> Result<String, ScenarioError> {
        toml::to_string(self).map_err(|e| ScenarioError::new(format!("scenario: {e}")))
    }

    /// The scenario as JSON text (the same tree as the TOML).
    pub fn to_json(&self) -> Result<String, ScenarioError> {
        serde_json::to_string(self).map_err(|e| ScenarioError::new(format!("scenario: {e}")))
    }

    /// Parses JSON text of the same tree as the TOML (a Python `dict`, say), applies
    /// `overrides` and validates, as [`Scenario::parse`] does.
    pub fn from_json(text: &str, overrides: &[String]) -> Result<Self, ScenarioError> {
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| ScenarioError::new(format!("scenario (JSON): {e}")))?;
        let table = toml::Table::try_from(value).map_err(|e| {
            ScenarioError::new(format!(
                "scenario (JSON): not a table of TOML values (null is not one): {e}"
            ))
        })?;
        // every key named as the caller wrote it, before the re-serialised text is parsed
        crate::scenario::keys::check_tree(&table)?;
        let text =
            toml::to_string(&table).map_err(|e| ScenarioError::new(format!("scenario: {e}")))?;
        Self::parse_ours(&text, overrides)
    }

    /// Reads a file (or the shipped scenario when `path` is `None`).
    pub fn load(path: Option<&Path>, overrides: &[String]) -> Result<Self, ScenarioError> {
        match path {
            None => Self::parse(SECTION4, overrides),
            Some(p) => {
                let text =
                    std::fs::read_to_string(p).map_err(|e| ScenarioError::unreadable(p, &e))?;
                Self::parse_in(&text, overrides, p.parent(), Source::User)
            }
        }
    }

    /// Checks the scenario as loading it does: every key's rule, the cross-field rules,
    /// the arm's and the controller's own validation. Every run of the library
    /// ([`crate::run::Experiment::new`], [`crate::run::pil::run`]; [`crate::run::run`]
    /// against the arm it is given, [`Scenario::check_with`]) calls it before it
    /// starts, so a scenario changed field by field after it was made is checked again,
    /// not run as it is.
    ///
    /// ```
    /// use tsmc_hil::Scenario;
    ///
    /// let mut s = Scenario::section4();
    /// s.decimate = 0;
    /// let e = s.check().unwrap_err();
    /// assert_eq!(e.field.as_deref(), Some("decimate"));
    /// ```
    pub fn check(&self) -> Result<(), ScenarioError> {
        on_arm!(self, {}, |s, arm: A, N, Q| -> Result<(), ScenarioError> {
            s.check_with(arm)
        })?
    }

    /// [`Scenario::check`] against `arm` instead of the arm the scenario describes: for
    /// a run on an arm of the caller's own ([`crate::run::run`]), whose sizes `N` and
    /// `Q` the per-joint and per-parameter fields must have.
    pub fn check_with<A: Arm<N, Q>, const N: usize, const Q: usize>(
        &self,
        arm: A,
    ) -> Result<(), ScenarioError> {
        crate::scenario::validate::fields(self)?;
        self.check_ratios()?;
        // every per-joint field has the arm's length, and the controller's own
        // validation names the core field
        let reference = self.reference::<N>()?;
        if let ArmSpec::Urdf(u) = &self.arm {
            within_urdf_limits(self, u, &reference)?;
        }
        self.limits::<N>()?;
        self.plant_config::<A, N>(arm)?;
        self.config::<f64, N, Q>()?.validate().map_err(|e| match e {
            tsmc_core::Error::InvalidConfig {
                field,
                index,
                expected,
            } => {
                let f = crate::scenario::validate::scenario_field(field);
                let f = index.map_or(f.to_owned(), |i| format!("{f}[{i}]"));
                ScenarioError::field(&f, format!("must be {expected}"))
            }
            other => ScenarioError::new(format!("scenario controller: {other}")),
        })
    }

    /// What is allowed but will not do what the user likely means, each naming its key.
    pub fn warnings(&self) -> Vec<String> {
        crate::scenario::validate::warnings(self)
    }

    /// Number of control periods.
    pub fn steps(&self) -> usize {
        (self.duration / self.period).round() as usize
    }

    /// The controller configuration in scalar type `T` for `N` joints and `Q`
    /// parameters, with the law applied; an error names a field of the wrong length.
    pub fn config<T: Real, const N: usize, const Q: usize>(
        &self,
    ) -> Result<Config<T, N, Q>, ScenarioError> {
        let c = &self.controller;
        let vn = |e: &Each, f: &str| e.vector::<N>(f).map(|v| v.map(T::of));
        // a base-set arm's build may have more slots than parameters: the inert ones
        // take 0 (estimate, gain, projection box), which keeps them at 0
        let used = self.arm.parameters().min(Q);
        let vq = |e: &Each, f: &str| e.slots::<Q>(f, used, 0.0).map(|v| v.map(T::of));
        let ratio = |z: [u32; 2]| OddRatio::new(z[0], z[1]);
        // An invalid ratio is reported by check() through check_ratios.
        let (mut p, mut r) = (
            ratio(c.p).unwrap_or(OddRatio::ONE),
            ratio(c.r).unwrap_or(OddRatio::ONE),
        );
        let mut adaptation = vq(&c.adaptation, "controller.adaptation")?;
        let mut gamma = T::of(c.gamma);
        match c.law {
            Law::Paper => {}
            Law::Linear => {
                p = OddRatio::ONE;
                r = OddRatio::ONE;
            }
            Law::TrackingOnly => gamma = T::zero(),
            Law::NoAdaptation => {
                adaptation = SVector::<T, Q>::zeros();
                gamma = T::zero();
            }
        }
        let a_hat0 = match c.a_hat0_scale {
            None => Each::List(c.a_hat0.clone()),
            Some(scale) => {
                let a = on_arm!(self, {}, |_s, arm: A, N, Q| -> Vec<f64> {
                    let used = arm.used_parameters();
                    arm.parameters().iter().take(used).copied().collect()
                })?;
                Each::List(a.iter().map(|x| x * scale).collect())
            }
        };
        Ok(Config {
            gains: Gains {
                lambda: vn(&c.lambda, "controller.lambda")?,
                k: vn(&c.k, "controller.k")?,
                rho: vn(&c.rho, "controller.rho")?,
                adaptation,
                gamma,
                lambda_f: T::of(c.lambda_f),
                p,
                r,
            },
            options: Options {
                boundary_layer: c
                    .boundary_layer
                    .as_ref()
                    .map(|b| vn(b, "controller.boundary_layer"))
                    .transpose()?,
                projection: match (&c.projection_lower, &c.projection_upper) {
                    (Some(l), Some(u)) => Some(ParamBox {
                        lower: vq(l, "controller.projection_lower")?,
                        upper: vq(u, "controller.projection_upper")?,
                    }),
                    _ => None,
                },
                torque_limit: c
                    .torque_limit
                    .as_ref()
                    .map(|t| vn(t, "controller.torque_limit"))
                    .transpose()?,
                error_floor: T::of(c.error_floor),
                ..Options::paper()
            },
            a_hat0: vq(&a_hat0, "controller.a_hat0")?,
        })
    }

    /// Checks the exponents of the scenario (the fallback above hides a bad one).
    pub fn check_ratios(&self) -> Result<(), ScenarioError> {
        for (name, z) in [
            ("controller.p", self.controller.p),
            ("controller.r", self.controller.r),
        ] {
            OddRatio::new(z[0], z[1]).map_err(|e| ScenarioError::field(name, e.to_string()))?;
        }
        Ok(())
    }

    /// The reference trajectory for `N` joints (a Fourier series as its sines:
    /// `a sin x + b cos x = √(a²+b²) sin(x + atan2(b, a))`).
    pub fn reference<const N: usize>(&self) -> Result<SumOfSines<f64, N, 2>, ScenarioError> {
        let r = &self.reference;
        let offset = r.offset.vector::<N>("reference.offset")?;
        let absent = |kind: &str, fields: &[(&str, bool)]| {
            fields
                .iter()
                .find(|(_, given)| *given)
                .map_or(Ok(()), |(f, _)| {
                    Err(ScenarioError::field(
                        &format!("reference.{f}"),
                        format!("not a field of kind = \"{kind}\" (remove it or change the kind)"),
                    ))
                })
        };
        match r.kind {
            ReferenceKind::Sines => {
                absent(
                    "sines",
                    &[
                        ("base_period", r.base_period.is_some()),
                        ("harmonics", !r.harmonics.is_empty()),
                        ("sine", !r.sine.is_empty()),
                        ("cosine", !r.cosine.is_empty()),
                    ],
                )?;
                Ok(SumOfSines {
                    offset,
                    amplitude: pairs::<N>("reference.amplitude", &r.amplitude)?,
                    omega: pairs::<N>("reference.omega", &r.omega)?,
                    phase: pairs::<N>("reference.phase", &r.phase)?,
                })
            }
            ReferenceKind::Fourier => {
                absent(
                    "fourier",
                    &[
                        ("amplitude", !r.amplitude.is_empty()),
                        ("omega", !r.omega.is_empty()),
                        ("phase", !r.phase.is_empty()),
                    ],
                )?;
                let period = r.base_period.ok_or_else(|| {
                    ScenarioError::field(
                        "reference.base_period",
                        "required with kind = \"fourier\" (the series' period, s)",
                    )
                })?;
                let harmonics: Vec<[f64; 2]> =
                    r.harmonics.iter().map(|h| h.map(f64::from)).collect();
                let n = pairs::<N>("reference.harmonics", &harmonics)?;
                let a = pairs::<N>("reference.sine", &r.sine)?;
                let b = pairs::<N>("reference.cosine", &r.cosine)?;
                Ok(fourier_sines(
                    offset,
                    &n,
                    &a,
                    &b,
                    2.0 * core::f64::consts::PI / period,
                ))
            }
        }
    }

    /// The scenario's motion limits for `N` joints; `None` when it gives none.
    pub fn limits<const N: usize>(&self) -> Result<Option<Limits<N>>, ScenarioError> {
        let Some(l) = &self.limits else {
            return Ok(None);
        };
        let limits = Limits {
            q_min: l.q_min.vector::<N>("limits.q_min")?,
            q_max: l.q_max.vector::<N>("limits.q_max")?,
            qd_max: l.qd_max.vector::<N>("limits.qd_max")?,
            qdd_max: l.qdd_max.vector::<N>("limits.qdd_max")?,
            torque_max: l.torque_max.vector::<N>("limits.torque_max")?,
        };
        if let Some(i) = (0..N).find(|&i| limits.q_min[i] >= limits.q_max[i]) {
            return Err(ScenarioError::field(
                &format!("limits.q_max[{i}]"),
                format!(
                    "must be above limits.q_min[{i}] = {} ({} given)",
                    limits.q_min[i], limits.q_max[i]
                ),
            ));
        }
        Ok(Some(limits))
    }

    /// The plant configuration around `arm`.
    pub fn plant_config<A, const N: usize>(
        &self,
        arm: A,
    ) -> Result<PlantConfig<A, N>, ScenarioError> {
        let p = &self.plant;
        Ok(PlantConfig {
            arm,
            q0: self.initial.q.vector::<N>("initial.q")?,
            qd0: self.initial.qd.vector::<N>("initial.qd")?,
            max_substep: p.max_substep,
            disturbance: match &p.disturbance {
                None => None,
                Some(d) => Some(Disturbance {
                    amplitude: d.amplitude.vector::<N>("plant.disturbance.amplitude")?,
                    omega: match &d.omega {
                        Some(w) => w.vector::<N>("plant.disturbance.omega")?,
                        None => SVector::from_fn(|i, _| 2.0 + i as f64),
                    },
                    phase: d.phase.vector::<N>("plant.disturbance.phase")?,
                }),
            },
            coulomb: p.coulomb.vector::<N>("plant.coulomb")?,
            coulomb_velocity: p.coulomb_velocity,
            payload: p.payload,
            torque_limit: p
                .torque_limit
                .as_ref()
                .map(|t| t.vector::<N>("plant.torque_limit"))
                .transpose()?,
            sensor: self.sensor,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_scenario_parses() {
        let s = Scenario::parse(SECTION4, &[]).unwrap();
        assert_eq!(s.steps(), 60_000);
        assert_eq!(s.config::<f64, 2, 7>(), Ok(Config::<f64, 2, 7>::paper()));
        assert_eq!(s.reference::<2>(), Ok(SumOfSines::<f64, 2, 2>::section4()));
        let t = Scenario::parse(THREE_LINK, &[]).unwrap();
        assert_eq!((t.arm.joints(), t.arm.parameters()), (3, 9));
        // a per-joint field of the wrong length names the field
        let e = Scenario::parse(THREE_LINK, &["controller.lambda=[1.0, 2.0]".into()]).unwrap_err();
        assert!(
            e.to_string()
                .contains("`controller.lambda`: 3 entries expected, 2 given"),
            "{e}"
        );
    }

    #[test]
    fn overrides_and_errors() {
        let s = Scenario::parse(
            SECTION4,
            &[
                "duration=2".into(),
                "controller.law=linear".into(),
                "controller.rho=[0.2, 0.3]".into(),
            ],
        )
        .unwrap();
        assert_eq!(
            (s.duration, s.controller.law, s.controller.rho),
            (2.0, Law::Linear, Each::List(vec![0.2, 0.3]))
        );
        let e = Scenario::parse(SECTION4, &["controller.lambda=[1.0, -1.0]".into()]).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("controller.lambda[1]"), "{e}");
        let e = Scenario::parse(SECTION4, &["period=0".into()]).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("period"), "{e}");
        let e = Scenario::parse(SECTION4, &["controller.lamda=[1.0, 1.0]".into()]).unwrap_err();
        assert!(e.to_string().contains("lamda"), "{e}");
    }
}
