//! # tsmc-proto
//!
//! The wire protocol between a host (the arm, or its simulation) and the controller
//! node, and the node itself: the firmware's main-loop logic written once, for the MCU
//! and for the host's emulation alike. `#![no_std]`, no allocation.
//!
//! - [`message`]: the messages ([`Hello`], [`Measurement`], [`Command`], [`Telemetry`],
//!   [`Fault`], [`Heartbeat`]);
//! - [`frame`]: postcard + CRC-32 + COBS framing, [`encode`] and the byte-wise
//!   [`Decoder`];
//! - [`reply`]: the node's own encoder of what it sends, postcard's bytes by hand;
//! - [`node`]: the controller node: decode, sequence checks, watchdog, `tsmc-core`
//!   step, encode;
//! - [`geometry`]: the model's known constants on the wire ([`Geometry`],
//!   [`WireModel`]).
//!
//! The byte layout of every message is specified in `docs/PROTOCOL.md`.
#![no_std]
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

mod array;
pub mod cobs;
pub mod frame;
pub mod geometry;
pub mod message;
pub mod node;
pub mod reply;

pub use frame::{encode, encode_with, parse, DecodeError, Decoder, EncodeError, Header, MAX_FRAME};
pub use geometry::{ModelGeometry, WireModel};
pub use message::{
    joint_kind, options, status, Command, Fault, FaultCode, Geometry, Heartbeat, Hello,
    HelloReject, Kind, Measurement, Message, RejectReason, SpatialGeometry, SpatialJoint,
    Telemetry, Trajectory, VERSION,
};
pub use node::{Node, NodeStats, Outbox};
pub use reply::encode_reply_with;
