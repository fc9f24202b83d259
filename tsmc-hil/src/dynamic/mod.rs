//! The controller and the plant of a scenario with their sizes chosen at run time: for
//! callers that hold slices, not `SVector<_, N>` (the Python package, a simulator of
//! the caller's own). The arm's sizes and the controller's precision are dispatched
//! once, when the value is made; every call after that is the sized code of
//! `tsmc-core` and `tsmc-plant`, through one virtual call.
//!
//! Inputs of the wrong length, non-finite or out of range are refused with
//! [`Error::Input`], naming the argument; the state is then
//! unchanged.

pub(crate) mod base;
pub(crate) mod controller;
pub(crate) mod model;
pub(crate) mod plant;

pub use base::BaseSet;
pub use controller::{Controller, StepOutput};
pub use model::{Model, MAX_SPATIAL_JOINTS};
pub use plant::{Plant, Terms};

use nalgebra::SVector;

use crate::Error;

/// `x` as a vector of `N`, or an error naming `field` (`q`, or `q[1]` for an entry)
/// when its length is not `N` or an entry is not finite: nothing non-finite goes in, so
/// nothing non-finite comes out.
fn vector<const N: usize>(field: &str, x: &[f64]) -> Result<SVector<f64, N>, Error> {
    if x.len() != N {
        return Err(Error::Input {
            field: field.to_owned(),
            message: format!("{} values given, the arm has {N} joints", x.len()),
        });
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(Error::Input {
            field: format!("{field}[{i}]"),
            message: format!("{} given, must be finite", x[i]),
        });
    }
    Ok(SVector::from_column_slice(x))
}

/// `x` refused unless finite, naming `field`.
fn finite(field: &str, x: f64) -> Result<f64, Error> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::Input {
            field: field.to_owned(),
            message: format!("{x} given, must be finite"),
        })
    }
}
