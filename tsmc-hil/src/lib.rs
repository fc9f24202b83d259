//! # tsmc-hil
//!
//! Runs the `tsmc-core` controller against the `tsmc-plant` arm: the paper's Section 4
//! experiment end to end ([`runner`]), the baselines the paper argues against
//! ([`compare`]), with reports ([`report`]) and the paper's figures ([`figures`]).
//! Scenarios are TOML files ([`scenario`]) for the two-link arm of Section 4 or a planar
//! chain of 1–6 links ([`arm`] turns the choice into the compile-time sizes); the path
//! between sensor and controller is a [`link::Link`].
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod arm;
pub mod compare;
pub mod emulated;
pub mod figures;
pub mod keys;
pub mod link;
pub mod metrics;
pub mod plots;
pub mod qemu;
pub mod report;
pub mod runner;
pub mod scenario;
pub mod serial;
pub mod status;
pub mod sweep;
pub mod validate;
