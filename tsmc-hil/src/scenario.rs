//! Scenarios: TOML files describing one experiment, with command-line overrides.

use std::fmt;
use std::path::Path;

use nalgebra::{SMatrix, SVector, Vector2};
use serde::{Deserialize, Serialize};
use tsmc_core::{Config, Gains, OddRatio, Options, ParamBox, Real, SumOfSines};
use tsmc_plant::{Disturbance, PayloadChange, PlantConfig, SensorConfig, TwoLinkArm};

/// The paper's Section 4 scenario, shipped in the repository and built into the binary.
pub const SECTION4: &str = include_str!("../../scenarios/section4.toml");

/// The scalar type the controller runs in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// Single precision, as on an MCU with a single-precision FPU.
    F32,
    /// Double precision.
    F64,
}

/// The control law: the paper's, or one of the baselines it argues against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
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
    pub lambda: [f64; 2],
    /// `K` diagonal.
    pub k: [f64; 2],
    /// `P` diagonal (switching gain).
    pub rho: [f64; 2],
    /// `Γ` diagonal.
    pub adaptation: [f64; 7],
    /// `γ`.
    pub gamma: f64,
    /// `λf`.
    pub lambda_f: f64,
    /// `p` as `[z1, z2]`.
    pub p: [u32; 2],
    /// `r` as `[z1, z2]`.
    pub r: [u32; 2],
    /// `Â(0)`.
    pub a_hat0: [f64; 7],
    /// Guard floor on `|e|` (rad).
    pub error_floor: f64,
    /// Boundary-layer widths (option; absent: `sgn`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boundary_layer: Option<[f64; 2]>,
    /// Projection box lower bounds (option; both bounds or neither).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub projection_lower: Option<[f64; 7]>,
    /// Projection box upper bounds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub projection_upper: Option<[f64; 7]>,
    /// Controller torque limit (option).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_limit: Option<[f64; 2]>,
}

/// Initial state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// `Θ(0)`.
    pub q: [f64; 2],
    /// `Θ̇(0)`.
    pub qd: [f64; 2],
}

/// Reference: a sum of two sines a joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSpec {
    /// Offsets.
    pub offset: [f64; 2],
    /// Amplitudes, one row a joint.
    pub amplitude: [[f64; 2]; 2],
    /// Angular frequencies (rad/s).
    pub omega: [[f64; 2]; 2],
    /// Phases (rad).
    pub phase: [[f64; 2]; 2],
}

/// A sinusoidal disturbance torque.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSpec {
    /// Amplitudes (N m).
    pub amplitude: [f64; 2],
    /// Angular frequencies (rad/s).
    pub omega: [f64; 2],
    /// Phases (rad).
    #[serde(default)]
    pub phase: [f64; 2],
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
    #[serde(default)]
    pub coulomb: [f64; 2],
    /// Coulomb smoothing velocity (rad/s).
    #[serde(default = "default_coulomb_velocity")]
    pub coulomb_velocity: f64,
    /// Payload added at the tip.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload: Option<PayloadChange>,
    /// Actuator torque limits.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_limit: Option<[f64; 2]>,
}

fn default_coulomb_velocity() -> f64 {
    1e-2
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
    /// Controller scalar type.
    pub precision: Precision,
    /// Keep one trace row in this many periods.
    pub decimate: u32,
    /// Controller.
    pub controller: ControllerSpec,
    /// Arm (physical parameters, shared by plant and the true `A`).
    pub arm: TwoLinkArm,
    /// Initial state.
    pub initial: Initial,
    /// Reference.
    pub reference: ReferenceSpec,
    /// Plant.
    pub plant: PlantSpec,
    /// Sensor.
    #[serde(default)]
    pub sensor: SensorConfig,
    /// The emulated serial link (used unless the ideal link is asked for).
    #[serde(default)]
    pub link: crate::emulated::LinkConfig,
}

/// A scenario that cannot be used, with the field at fault.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError(pub String);

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ScenarioError {}

/// Sets `path.to.field = value` in a TOML tree; `value` is parsed as TOML (a number, a
/// string in quotes or a bare word, an array `[1, 2]`).
pub fn set_field(root: &mut toml::Table, assignment: &str) -> Result<(), ScenarioError> {
    let (path, raw) = assignment
        .split_once('=')
        .ok_or_else(|| ScenarioError(format!("override `{assignment}`: expected key=value")))?;
    let path = path.trim();
    let raw = raw.trim();
    let value: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(raw.to_owned())),
        Err(_) => toml::Value::String(raw.to_owned()),
    };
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
            .ok_or_else(|| ScenarioError(format!("override `{path}`: `{key}` is not a table")))?;
    }
    Err(ScenarioError(format!("override `{assignment}`: empty key")))
}

impl Scenario {
    /// The shipped Section 4 scenario.
    pub fn section4() -> Self {
        // The shipped file is tested to parse (tests::shipped_scenario_parses).
        Self::parse(SECTION4, &[]).unwrap_or_else(|e| unreachable!("shipped scenario: {e}"))
    }

    /// Parses TOML text, applies `key=value` overrides, and validates.
    pub fn parse(text: &str, overrides: &[String]) -> Result<Self, ScenarioError> {
        let mut table: toml::Table =
            toml::from_str(text).map_err(|e| ScenarioError(format!("scenario: {e}")))?;
        for o in overrides {
            set_field(&mut table, o)?;
        }
        let s: Scenario = table
            .try_into()
            .map_err(|e: toml::de::Error| ScenarioError(format!("scenario: {}", e.message())))?;
        s.validate()?;
        Ok(s)
    }

    /// Reads a file (or the shipped scenario when `path` is `None`).
    pub fn load(path: Option<&Path>, overrides: &[String]) -> Result<Self, ScenarioError> {
        match path {
            None => Self::parse(SECTION4, overrides),
            Some(p) => {
                let text = std::fs::read_to_string(p)
                    .map_err(|e| ScenarioError(format!("{}: {e}", p.display())))?;
                Self::parse(&text, overrides)
            }
        }
    }

    fn validate(&self) -> Result<(), ScenarioError> {
        let bad = |f: &str, why: &str| Err(ScenarioError(format!("scenario field `{f}`: {why}")));
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return bad("duration", "must be positive");
        }
        if !(self.period.is_finite() && self.period > 0.0 && self.period <= self.duration) {
            return bad("period", "must be positive and at most the duration");
        }
        if self.decimate == 0 {
            return bad("decimate", "must be at least 1");
        }
        if !(self.plant.max_substep.is_finite() && self.plant.max_substep > 0.0) {
            return bad("plant.max_substep", "must be positive");
        }
        if self.controller.projection_lower.is_some() != self.controller.projection_upper.is_some()
        {
            return bad(
                "controller.projection_lower",
                "give both projection bounds or neither",
            );
        }
        self.check_ratios()?;
        // the controller's own validation names the core field
        self.config::<f64>()
            .validate()
            .map_err(|e| ScenarioError(format!("scenario controller: {e}")))?;
        Ok(())
    }

    /// Number of control periods.
    pub fn steps(&self) -> usize {
        (self.duration / self.period).round() as usize
    }

    /// The true parameter vector of the arm (correction 5: computed, not the printed one).
    pub fn true_parameters(&self) -> SVector<f64, 7> {
        let a = self.arm;
        tsmc_core::TwoLinkParams {
            m1: a.m1,
            m2: a.m2,
            l1: a.l1,
            l2: a.l2,
            lc1: a.lc1,
            lc2: a.lc2,
            i1: a.i1,
            i2: a.i2,
            v1: a.v1,
            v2: a.v2,
            g: a.g,
        }
        .parameters()
    }

    /// The controller configuration in scalar type `T`, with the law applied.
    pub fn config<T: Real>(&self) -> Config<T, 2, 7> {
        let c = &self.controller;
        let v2 = |a: [f64; 2]| SVector::<T, 2>::from(a.map(T::of));
        let v7 = |a: [f64; 7]| SVector::<T, 7>::from(a.map(T::of));
        let ratio = |z: [u32; 2]| OddRatio::new(z[0], z[1]);
        // An invalid ratio is reported by validate() through this fallback's field check.
        let (mut p, mut r) = (
            ratio(c.p).unwrap_or(OddRatio::ONE),
            ratio(c.r).unwrap_or(OddRatio::ONE),
        );
        let mut adaptation = v7(c.adaptation);
        let mut gamma = T::of(c.gamma);
        match c.law {
            Law::Paper => {}
            Law::Linear => {
                p = OddRatio::ONE;
                r = OddRatio::ONE;
            }
            Law::TrackingOnly => gamma = T::zero(),
            Law::NoAdaptation => {
                adaptation = SVector::<T, 7>::zeros();
                gamma = T::zero();
            }
        }
        Config {
            gains: Gains {
                lambda: v2(c.lambda),
                k: v2(c.k),
                rho: v2(c.rho),
                adaptation,
                gamma,
                lambda_f: T::of(c.lambda_f),
                p,
                r,
            },
            options: Options {
                boundary_layer: c.boundary_layer.map(v2),
                projection: match (c.projection_lower, c.projection_upper) {
                    (Some(l), Some(u)) => Some(ParamBox {
                        lower: v7(l),
                        upper: v7(u),
                    }),
                    _ => None,
                },
                torque_limit: c.torque_limit.map(v2),
                error_floor: T::of(c.error_floor),
                ..Options::paper()
            },
            a_hat0: v7(c.a_hat0),
        }
    }

    /// Checks the exponents of the scenario (the fallback above hides a bad one).
    pub fn check_ratios(&self) -> Result<(), ScenarioError> {
        for (name, z) in [
            ("controller.p", self.controller.p),
            ("controller.r", self.controller.r),
        ] {
            OddRatio::new(z[0], z[1])
                .map_err(|e| ScenarioError(format!("scenario field `{name}`: {e}")))?;
        }
        Ok(())
    }

    /// The reference trajectory.
    pub fn reference(&self) -> SumOfSines<f64, 2, 2> {
        let r = &self.reference;
        let m = |a: [[f64; 2]; 2]| SMatrix::<f64, 2, 2>::new(a[0][0], a[0][1], a[1][0], a[1][1]);
        SumOfSines {
            offset: Vector2::from(r.offset),
            amplitude: m(r.amplitude),
            omega: m(r.omega),
            phase: m(r.phase),
        }
    }

    /// The plant configuration.
    pub fn plant_config(&self) -> PlantConfig<TwoLinkArm, 2> {
        let p = &self.plant;
        PlantConfig {
            arm: self.arm,
            q0: Vector2::from(self.initial.q),
            qd0: Vector2::from(self.initial.qd),
            max_substep: p.max_substep,
            disturbance: p.disturbance.as_ref().map(|d| Disturbance {
                amplitude: Vector2::from(d.amplitude),
                omega: Vector2::from(d.omega),
                phase: Vector2::from(d.phase),
            }),
            coulomb: Vector2::from(p.coulomb),
            coulomb_velocity: p.coulomb_velocity,
            payload: p.payload,
            torque_limit: p.torque_limit.map(Vector2::from),
            sensor: self.sensor,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_scenario_parses() {
        let s = Scenario::parse(SECTION4, &[]).unwrap();
        assert_eq!(s.steps(), 60_000);
        assert_eq!(s.config::<f64>(), Config::<f64, 2, 7>::paper());
        assert_eq!(s.reference(), SumOfSines::<f64, 2, 2>::section4());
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
            (2.0, Law::Linear, [0.2, 0.3])
        );
        let e = Scenario::parse(SECTION4, &["controller.lambda=[1.0, -1.0]".into()]).unwrap_err();
        assert!(e.0.contains("gains.lambda[1]"), "{e}");
        let e = Scenario::parse(SECTION4, &["period=0".into()]).unwrap_err();
        assert!(e.0.contains("`period`"), "{e}");
        let e = Scenario::parse(SECTION4, &["controller.lamda=[1.0, 1.0]".into()]).unwrap_err();
        assert!(e.0.contains("lamda"), "{e}");
    }
}
