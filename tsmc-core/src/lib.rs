//! # tsmc-core
//!
//! The adaptive terminal sliding-mode controller of *A new adaptive terminal sliding
//! mode control scheme for robotic manipulators designed following an energy-based
//! approach*, for `no_std` firmware: no heap, fixed sizes, generic over `f32`/`f64`
//! ([`Real`]) and over the arm ([`ArmModel`]).
//!
//! The law, with the paper's equation numbers:
//!
//! - error `E = Θ − Θd`, surface `S = Ė + Λ E^p` ([`Surface`]),
//!   `Θ̇r = Θ̇d − Λ E^p`, `Θ̈r = Θ̈d − p Λ diag(|e_i|^(p−1)) Ė`;
//! - torque (5), (7): `T = Y(Θ, Θ̇, Θ̇r, Θ̈r) Â − K S^r − P sgn(S)`;
//! - composite adaptation (8): `dÂ/dt = −Γ [Yᵀ S + γ W e_f^r]`, with the filtered
//!   prediction error `e_f = Wᵀ Â − y`, `y` the filtered power `1/(s+λf)[TᵀΘ̇]` and
//!   `W = H + 1/(s+λf)[Φ − λf H]` ([`adaptation_rate`], [`LowPass`]).
//!
//! `x^p` is the real odd root `sign(x)|x|^p` ([`signed_pow`], [`OddRatio`]);
//! `sgn(0) = 0` ([`sgn`]). Where the paper is misprinted this crate follows
//! the corrections listed in the repository's `docs/PAPER_CORRECTIONS.md`, each stated where
//! it acts:
//! `Γ` has seven entries ([`Config::paper`]), `H` is half the printed kinetic terms and
//! `Φ` is the friction power ([`TwoLink`]), `A` is computed from the physical parameters
//! ([`TwoLinkParams::parameters`]), the `W` filter starts at `−H(0)` ([`Controller`]),
//! `Θ̈r` has a documented guard ([`Options::error_floor`]).
//!
//! Arms: [`TwoLink`] is the paper's model (28); [`Planar`] is any planar chain of `N`
//! revolute joints, `Q = 3N` parameters, by one algorithm ([`planar`]); another arm
//! implements [`ArmModel`] and is checked with [`identities`]; [`base::BaseModel`] runs
//! any of them on its base parameters (the repository's
//! `docs/BRING_YOUR_OWN_ARM.md` walks through it).
//!
//! ```
//! use tsmc_core::{Config, Controller, Measurement, SumOfSines, TwoLinkParams};
//!
//! let mut ctl = Controller::new(TwoLinkParams::<f64>::section4().model(), Config::paper())?;
//! let reference = SumOfSines::<f64, 2, 2>::section4();
//! let m = Measurement { q: nalgebra::zero(), qd: nalgebra::zero() };
//! let out = ctl.step(&m, &reference.evaluate(0.0), 1e-3)?;
//! // the three parts of (5) add up to the torque
//! assert_eq!(out.torque, out.equivalent + out.sliding + out.switching);
//! # Ok::<(), tsmc_core::Error>(())
//! ```
//!
//! ## Panics
//! None reachable from the public API. How that is checked: outside tests the crate
//! denies `clippy::unwrap_used`, `expect_used`, `panic` and `indexing_slicing`, so CI's
//! clippy run fails on any of them; vectors are walked with iterators, never indexed;
//! the only `panic!`s sit in `const` items and are evaluated by the compiler; there is
//! no integer arithmetic on inputs. Every input is checked for finiteness and range
//! ([`Options::input_limit`], [`Options::max_dt`]) and every result is checked before it
//! is committed. (nalgebra's own code paths for the fixed sizes used here are not proven
//! panic-free by this; a link-time check on the firmware binary would be the stronger
//! test, and the firmware still links panic paths from its protocol dependencies.)
//!
//! ## Cost of a step
//! For the two-link arm: two `sincos` (the angle-sum identities give `θ1 + θ2`), one
//! `pow` a joint for `E^p` (`|e|^(p−1)` is `|e|^p/|e|`), one a joint for `S^r`, one for
//! `e_f^r`; one `expm1` only when `dt` changes. In `f32` these are the FPU-only
//! functions of [`f32math`]; in `f64`, `libm`'s. What a step costs (instructions on a
//! Cortex-M4F, nanoseconds on a host) is measured, not written here: `scripts/bench.py`
//! writes `docs/numbers/bench.json`, and the README and the book render it with the machine.
#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing
    )
)]

mod adaptation;
pub mod base;
mod bounds;
mod config;
mod controller;
mod error;
pub mod f32math;
pub mod f64math;
mod filter;
pub mod identities;
mod model;
mod phase;
pub mod planar;
mod power;
mod reference;
mod scalar;
pub mod spatial;
mod surface;
mod two_link;

/// The README's examples, run as doctests so that they stay true.
#[cfg(doctest)]
#[doc = include_str!("../../README.md")]
pub struct ReadmeDoctests;

/// The book's Rust examples (`docs/src`), run as doctests so that they stay true.
#[cfg(doctest)]
#[doc = include_str!("../../docs/src/embedded.md")]
pub struct BookDoctests;

pub use adaptation::adaptation_rate;
pub use bounds::{mass_matrix, reaching_time_bound, sliding_phase_bound, sliding_time};
pub use config::{Config, Gains, Options, ParamBox, INPUT_LIMIT};
pub use controller::{Controller, Flags, Measurement, Output};
pub use error::Error;
pub use filter::LowPass;
pub use model::{ArmModel, Regressors};
pub use phase::{PhasedSines, MAX_OMEGA};
pub use planar::{two_link_map, Planar, PlanarLink, PlanarParams};
pub use power::{sgn, signed_pow, OddRatio};
pub use reference::{ReferencePoint, SumOfSines};
pub use scalar::Real;
pub use spatial::Spatial;
pub use surface::Surface;
pub use two_link::{TwoLink, TwoLinkParams};
