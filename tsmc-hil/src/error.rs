//! The library's one error type, and the structured error of a scenario value.
//!
//! Every fallible call of the library returns [`Error`]: a scenario value refused (with
//! the field, as the user wrote it, in [`ScenarioError`]), a link that failed to open or
//! to hand-shake, a firmware that could not be built or started, an output that could
//! not be written. The enum is `#[non_exhaustive]`, as `tsmc_core::Error` and
//! postcard's are: a later kind of failure is not a breaking change.

use std::fmt;

/// What stops a run before it starts (or a report from being written). A run that
/// starts and then fails (diverges, loses its link, is interrupted) is not an `Err`:
/// it returns what it has, with its [`crate::Status`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A scenario value, an override or a flag is refused; names the field.
    Scenario(ScenarioError),
    /// The link to the controller could not be set up: a port that does not open, a
    /// handshake the node refused, a combination the path cannot run (`--link serial`
    /// in `f64`, say).
    Link(String),
    /// The firmware could not be built, or QEMU could not be started or reached.
    Firmware(String),
    /// An output (trace, summary, figure, sweep file) could not be written or read.
    Output(String),
    /// A URDF refused: the file, line and column, the element and the rule
    /// ([`crate::scenario::urdf::UrdfError`]).
    Urdf(crate::scenario::urdf::UrdfError),
    /// An argument of a call refused (a step's measurement that is not finite, of the
    /// wrong length, beyond the input limit; a `dt` out of range); nothing changed.
    Input {
        /// The argument (`q[1]`, `dt`, `tau`).
        field: String,
        /// The value and the rule.
        message: String,
    },
}

impl Error {
    /// The field at fault, as the user wrote it, where there is one.
    pub fn field(&self) -> Option<&str> {
        match self {
            Error::Scenario(e) => e.field.as_deref(),
            Error::Input { field, .. } if !field.is_empty() => Some(field),
            Error::Urdf(e) if e.element.starts_with("arm.") => Some(&e.element),
            _ => None,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Scenario(e) => e.fmt(f),
            Error::Link(m) | Error::Firmware(m) | Error::Output(m) => f.write_str(m),
            Error::Urdf(e) => e.fmt(f),
            // a message that names its field already (the core's) is not prefixed again
            Error::Input { field, message }
                if field.is_empty() || message.contains(field.as_str()) =>
            {
                f.write_str(message)
            }
            Error::Input { field, message } => write!(f, "`{field}`: {message}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Scenario(e) => Some(e),
            Error::Urdf(e) => Some(e),
            _ => None,
        }
    }
}

impl From<crate::scenario::urdf::UrdfError> for Error {
    fn from(e: crate::scenario::urdf::UrdfError) -> Self {
        Error::Urdf(e)
    }
}

impl From<ScenarioError> for Error {
    fn from(e: ScenarioError) -> Self {
        Error::Scenario(e)
    }
}

/// A scenario that cannot be used, with the field at fault where there is one.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// The field as the user wrote it (`arm.m1`, `controller.k[1]`,
    /// `arm.links[2].mass`), where one is at fault.
    pub field: Option<String>,
    /// What is wrong: the value given and the rule it breaks.
    pub message: String,
}

impl ScenarioError {
    /// An error not tied to one field (a TOML syntax error, say).
    pub fn new(message: impl Into<String>) -> Self {
        ScenarioError {
            field: None,
            message: message.into(),
        }
    }

    /// An error at `field`.
    pub fn field(field: &str, message: impl Into<String>) -> Self {
        ScenarioError {
            field: Some(field.to_owned()),
            message: message.into(),
        }
    }

    /// `value` (in `unit`) at `field` breaks `rule`.
    pub fn value(field: &str, value: f64, unit: &str, rule: impl fmt::Display) -> Self {
        let unit = if unit == "-" {
            String::new()
        } else {
            format!(" {unit}")
        };
        let value = crate::scenario::keys::number(value);
        Self::field(field, format!("{value}{unit} given, {rule}"))
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.field {
            Some(field) => write!(f, "scenario field `{field}`: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

impl std::error::Error for ScenarioError {}
