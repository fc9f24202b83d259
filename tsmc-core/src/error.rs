//! The crate's one error type.

use core::fmt;

/// Everything that can go wrong in `tsmc-core`, as a value: nothing in the public API
/// panics.
///
/// Configuration errors name the field (and the entry, for vectors). A rejected
/// [`Controller::step`](crate::Controller::step) leaves the controller's state exactly as
/// it was before the call.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Error {
    /// An odd ratio `z1/z2` that breaks (6): both must be odd and positive, `z1 < z2`.
    InvalidRatio {
        /// Numerator as given.
        z1: u32,
        /// Denominator as given.
        z2: u32,
        /// Which condition failed.
        reason: &'static str,
    },
    /// A configuration value outside its domain.
    InvalidConfig {
        /// The field, as spelled in the config struct (`"gains.lambda"`, ...).
        field: &'static str,
        /// The entry of a vector field, when the field is a vector.
        index: Option<usize>,
        /// What the value must be.
        expected: &'static str,
    },
    /// A non-finite measurement or reference value was passed to `step`.
    NonFiniteInput {
        /// `"q"`, `"qd"`, `"q_des"`, `"qd_des"` or `"qdd_des"`.
        field: &'static str,
        /// The joint.
        index: usize,
    },
    /// A finite but absurd measurement or reference value: beyond
    /// [`Options::input_limit`](crate::Options::input_limit) in magnitude.
    InputOutOfRange {
        /// `"q"`, `"qd"`, `"q_des"`, `"qd_des"` or `"qdd_des"`.
        field: &'static str,
        /// The joint.
        index: usize,
    },
    /// The step's `dt` was not a positive finite number no longer than
    /// [`Options::max_dt`](crate::Options::max_dt).
    InvalidTimeStep,
    /// The step's arithmetic produced a non-finite value (for instance through overflow
    /// with absurd inputs); nothing was committed.
    NonFiniteResult {
        /// The quantity that was not finite.
        quantity: &'static str,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::InvalidRatio { z1, z2, reason } => {
                write!(f, "invalid odd ratio {z1}/{z2}: {reason}")
            }
            Error::InvalidConfig {
                field,
                index: Some(i),
                expected,
            } => write!(f, "invalid config field `{field}[{i}]`: must be {expected}"),
            Error::InvalidConfig {
                field,
                index: None,
                expected,
            } => write!(f, "invalid config field `{field}`: must be {expected}"),
            Error::NonFiniteInput { field, index } => {
                write!(f, "non-finite input `{field}[{index}]`")
            }
            Error::InputOutOfRange { field, index } => {
                write!(
                    f,
                    "input `{field}[{index}]` beyond the configured input limit"
                )
            }
            Error::InvalidTimeStep => write!(
                f,
                "time step must be positive, finite and at most the configured maximum"
            ),
            Error::NonFiniteResult { quantity } => {
                write!(
                    f,
                    "step produced a non-finite {quantity}; state left unchanged"
                )
            }
        }
    }
}

impl core::error::Error for Error {}
