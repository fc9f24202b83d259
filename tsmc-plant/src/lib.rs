//! # tsmc-plant
//!
//! A host simulation of the planar two-link arm of the paper's Section 4, written from
//! the physical parameters (the mass matrix, Coriolis matrix, gravity and friction of
//! (27), with the missing `g` of `g1` restored: correction 4), independently of the
//! controller's regressor so that the two can be checked against each other.
//!
//! - [`TwoLinkArm`]: `M`, `C`, `G`, `F`, energy ([`Dynamics`]).
//! - [`PlanarArm`]: the same for a planar chain of `N` links ([`Body`] each), from the
//!   link Jacobians.
//! - [`check_model`]: a controller model's regressors against an arm's dynamics, the
//!   identity checks of `tsmc_core::identities` plus `YA = MΘ̈r + CΘ̇r + G + F`,
//!   `HᵀA = E`, `ΦᵀA = FᵀΘ̇` (the guide `docs/BRING_YOUR_OWN_ARM.md` shows how).
//! - [`Plant`]: the arm in time: RK4 with substeps between control samples, a torque
//!   held (zero-order hold) and changed exactly at the instant it arrives, the work
//!   done by the motors, friction and disturbance integrated alongside for energy
//!   checks, and the imperfections a real arm has, each off by default: bounded
//!   disturbance `D(t)`, Coulomb friction, a payload change, torque limits, encoder
//!   quantisation and seeded measurement noise.
//!
//! ```
//! use tsmc_plant::{Plant, PlantConfig};
//! let mut plant = Plant::new(PlantConfig::section4());
//! plant.set_torque(nalgebra::Vector2::new(0.0, 0.0));
//! plant.advance_to(0.1);
//! // released at rest from Θ = 0 (horizontal), the arm falls: θ1 decreases
//! assert!(plant.state().q[0] < 0.0);
//! ```
#![forbid(unsafe_code)]
#![deny(missing_docs)]

/// The bring-your-own-arm guide's examples, run as doctests so that they stay true.
#[cfg(doctest)]
#[doc = include_str!("../../docs/BRING_YOUR_OWN_ARM.md")]
pub struct GuideDoctests;

mod arm;
mod check;
mod integrator;
mod planar;
mod plant;
mod sensor;
mod spatial;

pub use arm::{Dynamics, Terms, TwoLinkArm};
pub use check::check_model;
pub use integrator::{rk4_step, Axpy};
pub use planar::{Body, PlanarArm};
pub use plant::{Disturbance, PayloadChange, Plant, PlantConfig, State, Work};
pub use sensor::{Sensor, SensorConfig};
pub use spatial::SpatialArm;
