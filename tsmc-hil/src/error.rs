//! The library's one error type, and the structured error of a scenario value.
//!
//! Every fallible call of the library returns [`Error`]: a scenario value refused (with
//! the field, as the user wrote it, in [`ScenarioError`]), a link that failed to open or
//! to hand-shake, a firmware that could not be built or started, an output that could
//! not be written. The enum is `#[non_exhaustive]`, as `tsmc_core::Error` and
//! postcard's are: a later kind of failure is not a breaking change.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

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
    /// An output (trace, summary, figure, sweep file) could not be made, or a file
    /// read back is not what it should be (a sweep part of another study, say).
    Output(String),
    /// A file or folder could not be read or written: its path and the operating
    /// system's error (the [`std::error::Error::source`]), with a note on what was
    /// left as it was, if any.
    Io {
        /// The file or folder.
        path: PathBuf,
        /// Why.
        source: IoSource,
        /// What the failure left as it was ("the earlier files in out are left
        /// untouched: …"), if anything is worth saying.
        note: Option<String>,
    },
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
    /// `path` could not be read or written because of `source`.
    pub fn io(path: &Path, source: std::io::Error) -> Error {
        Error::Io {
            path: path.to_owned(),
            source: IoSource(Arc::new(source)),
            note: None,
        }
    }

    /// The operating system's reason, for an [`Error::Io`] (so that a caller can tell
    /// a missing file from a refused one, as Python's `FileNotFoundError` and
    /// `PermissionError` do).
    pub fn io_kind(&self) -> Option<std::io::ErrorKind> {
        match self {
            Error::Io { source, .. } => Some(source.0.kind()),
            Error::Urdf(e) => e.io,
            Error::Scenario(e) => e.io,
            _ => None,
        }
    }

    /// The same error with `note` added (what the failure left as it was).
    pub fn context(self, note: &str) -> Error {
        match self {
            Error::Io { path, source, .. } => Error::Io {
                path,
                source,
                note: Some(note.to_owned()),
            },
            Error::Output(m) => Error::Output(format!("{m}; {note}")),
            other => Error::Output(format!("{other}; {note}")),
        }
    }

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
            Error::Io { path, source, note } => {
                write!(f, "{}: {}", path.display(), source.0)?;
                match note {
                    Some(n) => write!(f, "; {n}"),
                    None => Ok(()),
                }
            }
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
            Error::Io { source, .. } => Some(source.0.as_ref()),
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

/// The operating system's error behind an [`Error::Io`], shared so that the error
/// stays `Clone`; two are equal when their kind and text are.
#[derive(Debug, Clone)]
pub struct IoSource(Arc<std::io::Error>);

impl IoSource {
    /// The error itself.
    pub fn get(&self) -> &std::io::Error {
        &self.0
    }
}

impl PartialEq for IoSource {
    fn eq(&self, other: &Self) -> bool {
        self.0.kind() == other.0.kind() && self.0.to_string() == other.0.to_string()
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
    /// For a file that could not be read (the scenario, a study file): why
    /// (`NotFound`, `PermissionDenied`, …).
    pub io: Option<std::io::ErrorKind>,
}

impl ScenarioError {
    /// An error not tied to one field (a TOML syntax error, say).
    pub fn new(message: impl Into<String>) -> Self {
        ScenarioError {
            field: None,
            message: message.into(),
            io: None,
        }
    }

    /// An error at `field`.
    pub fn field(field: &str, message: impl Into<String>) -> Self {
        ScenarioError {
            field: Some(field.to_owned()),
            message: message.into(),
            io: None,
        }
    }

    /// The file at `path` could not be read.
    pub fn unreadable(path: &std::path::Path, e: &std::io::Error) -> Self {
        ScenarioError {
            field: None,
            message: format!("{}: {e}", path.display()),
            io: Some(e.kind()),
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
