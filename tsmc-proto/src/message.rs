//! The messages, shared by firmware and host.

use serde::{Deserialize, Serialize};

/// Protocol version carried in every frame's tag and in [`Hello`].
pub const VERSION: u8 = 2;

/// What a frame carries; the low four bits of its tag byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Kind {
    /// Host → node: configuration and handshake.
    Hello = 0,
    /// Node → host: handshake accepted.
    HelloAck = 1,
    /// Node → host: handshake refused, with the reason.
    HelloReject = 2,
    /// Host → node: one sample.
    Measurement = 3,
    /// Node → host: the torque answering a measurement.
    Command = 4,
    /// Node → host: diagnostics at a lower rate.
    Telemetry = 5,
    /// Node → host: a fault was latched.
    Fault = 6,
    /// Either way: keep-alive.
    Heartbeat = 7,
    /// Host → node: the reference trajectory (after the handshake; answered with a
    /// HelloAck, or a HelloReject with [`RejectReason::Trajectory`]).
    Trajectory = 8,
    /// Host → node: the arm's geometry, the model's constants that are not adapted
    /// (after the handshake; answered with a HelloAck, or a HelloReject with
    /// [`RejectReason::Geometry`]).
    Geometry = 9,
    /// Host → node: a spatial chain's geometry, the Geometry of a spatial build
    /// (answered as a [`Kind::Geometry`] is).
    SpatialGeometry = 10,
}

impl Kind {
    /// The kind of a tag's low nibble, if known.
    pub const fn from_nibble(n: u8) -> Option<Kind> {
        Some(match n {
            0 => Kind::Hello,
            1 => Kind::HelloAck,
            2 => Kind::HelloReject,
            3 => Kind::Measurement,
            4 => Kind::Command,
            5 => Kind::Telemetry,
            6 => Kind::Fault,
            7 => Kind::Heartbeat,
            8 => Kind::Trajectory,
            9 => Kind::Geometry,
            10 => Kind::SpatialGeometry,
            _ => return None,
        })
    }
}

/// Scalar type of the node's controller.
pub const SCALAR_F32: u8 = 0;
/// See [`SCALAR_F32`].
pub const SCALAR_F64: u8 = 1;

/// The handshake: everything the node needs to build its controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Hello<const N: usize, const Q: usize> {
    /// Protocol version, [`VERSION`].
    pub version: u8,
    /// Joints `N`.
    pub joints: u8,
    /// Parameters `Q`.
    pub params: u8,
    /// [`SCALAR_F32`] or [`SCALAR_F64`].
    pub scalar: u8,
    /// Control period (µs).
    pub period_us: u32,
    /// Watchdog: trip after this many periods without a valid measurement.
    pub watchdog_periods: u16,
    /// Send a [`Telemetry`] every this many measurements (0: never).
    pub telemetry_every: u16,
    /// `Λ`.
    #[serde(with = "crate::array")]
    pub lambda: [f32; N],
    /// `K`.
    #[serde(with = "crate::array")]
    pub k: [f32; N],
    /// `P`.
    #[serde(with = "crate::array")]
    pub rho: [f32; N],
    /// `Γ` diagonal.
    #[serde(with = "crate::array")]
    pub adaptation: [f32; Q],
    /// `γ`.
    pub gamma: f32,
    /// `λf`.
    pub lambda_f: f32,
    /// `p = z1/z2`.
    pub p: (u8, u8),
    /// `r = z1/z2`.
    pub r: (u8, u8),
    /// `Â(0)`.
    #[serde(with = "crate::array")]
    pub a_hat0: [f32; Q],
    /// Singularity guard floor (rad).
    pub error_floor: f32,
    /// Options beyond the paper: [`options`] bits saying which of the next fields apply.
    pub options: u8,
    /// Boundary-layer widths (with [`options::BOUNDARY_LAYER`]).
    #[serde(with = "crate::array")]
    pub boundary_layer: [f32; N],
    /// Projection box, lower bounds (with [`options::PROJECTION`]).
    #[serde(with = "crate::array")]
    pub projection_lower: [f32; Q],
    /// Projection box, upper bounds.
    #[serde(with = "crate::array")]
    pub projection_upper: [f32; Q],
    /// Torque limits (with [`options::TORQUE_LIMIT`]).
    #[serde(with = "crate::array")]
    pub torque_limit: [f32; N],
}

/// The option bits of a [`Hello`].
pub mod options {
    /// `sat(s/φ)` instead of `sgn(s)`.
    pub const BOUNDARY_LAYER: u8 = 1 << 0;
    /// Projection of `Â` onto a box.
    pub const PROJECTION: u8 = 1 << 1;
    /// Torque limits, adaptation frozen while limited.
    pub const TORQUE_LIMIT: u8 = 1 << 2;
    /// Time-triggered stepping: the node steps at its own control tick (once a period
    /// of its timer) with the newest measurement received since the previous tick, as a
    /// motor controller samples its sensors in its control interrupt; a tick without a
    /// new measurement sends nothing (the drive holds its torque). Without this bit the
    /// node steps as each measurement arrives (event-triggered; lock step).
    pub const SAMPLED: u8 = 1 << 3;
}

/// Why a [`Hello`] was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[repr(u8)]
pub enum RejectReason {
    /// Protocol version differs.
    Version = 0,
    /// `joints` is not the node's `N`.
    Joints = 1,
    /// `params` is not the node's `Q`.
    Params = 2,
    /// `scalar` is not the node's scalar type.
    Scalar = 3,
    /// A gain or exponent the controller refuses (the node's `Error`).
    Config = 4,
    /// Period zero.
    Period = 5,
    /// An option bit the node does not know (a newer host): refused rather than
    /// silently ignored.
    Options = 6,
    /// `watchdog_periods = 0`: a watchdog that would trip at the first tick.
    Watchdog = 7,
    /// A [`Trajectory`] with a non-finite coefficient, or sent before a handshake.
    Trajectory = 8,
    /// A [`Geometry`] or [`SpatialGeometry`] the node's model cannot take (a length
    /// that is not finite and positive, lengths sent to the two-link model, a gravity
    /// that is not finite and non-negative, a spatial chain to a planar build or one of
    /// another parameter set, a rotation that is not one), or sent before a handshake.
    Geometry = 9,
}

/// The arm's geometry, host → node: the constants of the controller's model that are
/// not adapted, so that one firmware serves every arm of its model's shape. Sent after
/// each accepted Hello (before the [`Trajectory`]); a node without one uses the model it
/// was built with, or, if its platform requires one ([`crate::Node::require_setup`]),
/// answers every measurement with [`status::UNCONFIGURED`] until it arrives. The node
/// takes these values as they are: the controller's model becomes bit for bit the one
/// the host's `f32` model is ([`crate::WireModel`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Geometry<const N: usize> {
    /// Gravity along the plane's downward axis (m/s², finite, ≥ 0).
    pub g: f32,
    /// The link lengths of a planar chain (m, finite, > 0); all zero for the two-link
    /// model (28), whose parameters carry its lengths.
    #[serde(with = "crate::array")]
    pub lengths: [f32; N],
}

/// One joint of a spatial chain on the wire (see [`SpatialGeometry`]): its kind, the
/// fixed pose of its frame in the parent link's frame (URDF `<origin>`, the rotation as
/// its nine entries rather than roll, pitch and yaw, so that the node takes the host's
/// rounded matrix bit for bit instead of recomputing it), and its unit axis.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SpatialJoint {
    /// [`joint_kind::REVOLUTE`] or [`joint_kind::PRISMATIC`].
    pub kind: u8,
    /// The joint frame's axes in the parent link's frame, row by row (orthonormal,
    /// determinant 1, to 100 `f32` ε an entry).
    pub rotation: [f32; 9],
    /// The joint frame's origin in the parent link's frame (m, each entry finite and at
    /// most [`crate::geometry::MAX_LENGTH`] in magnitude).
    pub translation: [f32; 3],
    /// The unit axis in the joint frame (its squared norm within 100 `f32` ε of 1; taken
    /// as it is, not normalised again).
    pub axis: [f32; 3],
}

/// The values of [`SpatialJoint::kind`].
pub mod joint_kind {
    /// Rotation about the axis (URDF `revolute` and `continuous`).
    pub const REVOLUTE: u8 = 0;
    /// Translation along the axis (URDF `prismatic`).
    pub const PRISMATIC: u8 = 1;
}

/// A spatial chain's geometry, host → node (kind 10): the kinematics of a serial chain
/// of `N` joints ([`tsmc_core::Spatial`]), its gravity vector, and which of the full
/// set's parameters the controller's `Q` slots estimate (the base set of
/// [`tsmc_core::base::BaseModel`], or the full set itself). Sent, answered and required
/// as a [`Geometry`] is (it is the Geometry of a spatial build; refused with
/// [`RejectReason::Geometry`] by a node whose model is not a spatial chain of this
/// shape). The node takes these values as they are ([`crate::WireModel`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpatialGeometry<const N: usize, const Q: usize> {
    /// Gravity in base coordinates (m/s², finite, norm at most
    /// [`crate::geometry::MAX_GRAVITY`]).
    pub gravity: [f32; 3],
    /// The joints, base outwards.
    #[serde(with = "crate::array")]
    pub joints: [SpatialJoint; N],
    /// The size of the full parameter set the columns index: `10N`, or `12N` with
    /// the friction columns; it must be the node's.
    pub full: u8,
    /// How many of the `Q` slots carry a parameter (the rest are inert): `Q` for the
    /// full set.
    pub used: u8,
    /// The full set's column each slot estimates: strictly increasing below `full` for
    /// the first `used` slots, zero after them; `0, 1, …, Q − 1` for the full set.
    #[serde(with = "crate::array")]
    pub columns: [u8; Q],
}

/// The reference trajectory, host → node: a sum of two sines a joint in the
/// integer-phase form the node evaluates ([`tsmc_core::PhasedSines`]), bit for bit. For
/// joint `i` and term `j`: `q_i = offset_i + Σ_j a_j[i]·sin(φ)`, `q̇_i = Σ_j aw_j[i]·cos(φ)`,
/// `q̈_i = −Σ_j aww_j[i]·sin(φ)`, with the phase `φ = ph_j[i] + t_µs·inc_j[i]` in 2⁻⁶⁴
/// turn (wrapping). Sent after each accepted Hello; a node without one follows the
/// trajectory it was built with.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Trajectory<const N: usize> {
    /// `c_i`.
    #[serde(with = "crate::array")]
    pub offset: [f32; N],
    /// `A_i0`.
    #[serde(with = "crate::array")]
    pub a0: [f32; N],
    /// `A_i1`.
    #[serde(with = "crate::array")]
    pub a1: [f32; N],
    /// `A_i0 ω_i0` (rounded in `f32` as the node forms it).
    #[serde(with = "crate::array")]
    pub aw0: [f32; N],
    /// `A_i1 ω_i1`.
    #[serde(with = "crate::array")]
    pub aw1: [f32; N],
    /// `A_i0 ω_i0²`.
    #[serde(with = "crate::array")]
    pub aww0: [f32; N],
    /// `A_i1 ω_i1²`.
    #[serde(with = "crate::array")]
    pub aww1: [f32; N],
    /// Phase increments a microsecond, term 0 (2⁻⁶⁴ turn).
    #[serde(with = "crate::array")]
    pub inc0: [u64; N],
    /// Term 1.
    #[serde(with = "crate::array")]
    pub inc1: [u64; N],
    /// Initial phases, term 0 (2⁻⁶⁴ turn).
    #[serde(with = "crate::array")]
    pub ph0: [u64; N],
    /// Term 1.
    #[serde(with = "crate::array")]
    pub ph1: [u64; N],
}

impl<const N: usize> Trajectory<N> {
    /// The wire form of `s`.
    pub fn of(s: &tsmc_core::PhasedSines<N, 2>) -> Self {
        let (offset, g, inc, ph) = s.to_raw();
        let term = |j: usize, k: usize| {
            g.map(|row| row.get(j).and_then(|t| t.get(k)).copied().unwrap_or(0.0))
        };
        let int = |v: &[[u64; 2]; N], j: usize| v.map(|row| row.get(j).copied().unwrap_or(0));
        Trajectory {
            offset,
            a0: term(0, 0),
            a1: term(1, 0),
            aw0: term(0, 1),
            aw1: term(1, 1),
            aww0: term(0, 2),
            aww1: term(1, 2),
            inc0: int(&inc, 0),
            inc1: int(&inc, 1),
            ph0: int(&ph, 0),
            ph1: int(&ph, 1),
        }
    }

    /// Whether the reference stays within `limit` in position, velocity and
    /// acceleration for all time, by the triangle inequality: `|c| + |A0| + |A1|`,
    /// `|A0 ω0| + |A1 ω1|` and `|A0 ω0²| + |A1 ω1²|` at most `limit` for every joint (in
    /// `f32`: a sum that overflows is `inf`, beyond any limit; a NaN is never within).
    pub fn bounded_by(&self, limit: f32) -> bool {
        let within = |a: f32, b: f32, c: f32| a.abs() + b.abs() + c.abs() <= limit;
        (0..N).all(|i| {
            let at = |v: &[f32; N]| v.get(i).copied().unwrap_or(f32::NAN);
            within(at(&self.offset), at(&self.a0), at(&self.a1))
                && within(0.0, at(&self.aw0), at(&self.aw1))
                && within(0.0, at(&self.aww0), at(&self.aww1))
        })
    }

    /// The trajectory the node evaluates; `None` if a coefficient is not finite.
    pub fn sines(&self) -> Option<tsmc_core::PhasedSines<N, 2>> {
        let mut gains = [[[0.0f32; 3]; 2]; N];
        let mut inc = [[0u64; 2]; N];
        let mut ph = [[0u64; 2]; N];
        for (i, ((g, n), p)) in gains
            .iter_mut()
            .zip(inc.iter_mut())
            .zip(ph.iter_mut())
            .enumerate()
        {
            let at = |v: &[f32; N]| v.get(i).copied().unwrap_or(f32::NAN);
            let at_u = |v: &[u64; N]| v.get(i).copied().unwrap_or(0);
            *g = [
                [at(&self.a0), at(&self.aw0), at(&self.aww0)],
                [at(&self.a1), at(&self.aw1), at(&self.aww1)],
            ];
            *n = [at_u(&self.inc0), at_u(&self.inc1)];
            *p = [at_u(&self.ph0), at_u(&self.ph1)];
        }
        tsmc_core::PhasedSines::from_raw(self.offset, gains, inc, ph)
    }
}

/// Handshake refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct HelloReject {
    /// Why.
    pub reason: RejectReason,
}

/// One sample: the frame's sequence number is the sample's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Measurement<const N: usize> {
    /// Sample time since the handshake (µs). A `u64` varint: the same bytes as a `u32`
    /// below 2³² µs (71.6 minutes), and no wrap in any session (584,000 years).
    pub time_us: u64,
    /// `Θ` (rad).
    #[serde(with = "crate::array")]
    pub q: [f32; N],
    /// `Θ̇` (rad/s).
    #[serde(with = "crate::array")]
    pub qd: [f32; N],
}

/// Status bits of a [`Command`].
pub mod status {
    /// The watchdog tripped: the torque is the safe torque (zero); latched until a new
    /// handshake.
    pub const WATCHDOG: u8 = 1 << 0;
    /// The controller rejected the measurement (non-finite input); safe torque.
    pub const REJECTED: u8 = 1 << 1;
    /// No handshake yet: safe torque.
    pub const UNCONFIGURED: u8 = 1 << 2;
    /// The singularity guard acted.
    pub const GUARDED: u8 = 1 << 3;
    /// The torque was limited.
    pub const SATURATED: u8 = 1 << 4;
    /// A fault other than the watchdog is latched (the [`Fault`](super::Fault) frame
    /// sent when it latched says which): the torque is the safe torque (zero) until a
    /// new handshake. A host recovers from it as from [`WATCHDOG`]: send a `Hello`.
    pub const FAULT: u8 = 1 << 5;
}

/// The torque answering the measurement whose sequence number the frame echoes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Command<const N: usize> {
    /// Torque (N m).
    #[serde(with = "crate::array")]
    pub torque: [f32; N],
    /// [`status`] bits.
    pub status: u8,
}

/// Diagnostics, sent every `telemetry_every` measurements.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Telemetry<const N: usize, const Q: usize> {
    /// `S`.
    #[serde(with = "crate::array")]
    pub s: [f32; N],
    /// `e_f`.
    pub e_f: f32,
    /// `Â`.
    #[serde(with = "crate::array")]
    pub a_hat: [f32; Q],
    /// Instructions (or timer ticks) the last step took, as the node measures them;
    /// 0 where it cannot.
    pub step_ticks: u32,
    /// The platform's stack high-water mark (bytes), as it measures it; 0 where it
    /// cannot.
    pub stack_bytes: u32,
    /// The node's work in the previous control period, in the same ticks as
    /// `step_ticks`: receive and decode, reference, step, encode and send
    /// ([`crate::node::PERIOD_PARTS`]); zeros where the node cannot measure, and before
    /// the first period has ended.
    pub period: [u32; 4],
    /// Control periods so far whose work took longer than the period itself.
    pub overruns: u32,
}

/// Fault codes of a [`Fault`] frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[repr(u8)]
pub enum FaultCode {
    /// No valid measurement for the watchdog's periods.
    Watchdog = 0,
    /// A measurement's time is more than the controller's longest step (1 s) after the
    /// last accepted one: the filters and the adaptation cannot bridge the gap.
    TimeJump = 1,
    /// A measurement with a newer sequence number carries a time that is not after the
    /// last accepted one.
    TimeReversed = 2,
    /// The controller refused `watchdog_periods` measurements in a row (each answered
    /// with [`status::REJECTED`]).
    Refused = 3,
}

/// A fault was latched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Fault {
    /// Which.
    pub code: FaultCode,
}

/// Keep-alive, no body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Heartbeat;

/// Any message, decoded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Message<const N: usize, const Q: usize> {
    /// See [`Hello`].
    Hello(Hello<N, Q>),
    /// Handshake accepted.
    HelloAck,
    /// See [`HelloReject`].
    HelloReject(HelloReject),
    /// See [`Measurement`].
    Measurement(Measurement<N>),
    /// See [`Command`].
    Command(Command<N>),
    /// See [`Telemetry`].
    Telemetry(Telemetry<N, Q>),
    /// See [`Fault`].
    Fault(Fault),
    /// Keep-alive.
    Heartbeat,
    /// See [`Trajectory`].
    Trajectory(Trajectory<N>),
    /// See [`Geometry`].
    Geometry(Geometry<N>),
    /// See [`SpatialGeometry`].
    SpatialGeometry(SpatialGeometry<N, Q>),
}

impl<const N: usize, const Q: usize> Message<N, Q> {
    /// The message's kind.
    pub fn kind(&self) -> Kind {
        match self {
            Message::Hello(_) => Kind::Hello,
            Message::HelloAck => Kind::HelloAck,
            Message::HelloReject(_) => Kind::HelloReject,
            Message::Measurement(_) => Kind::Measurement,
            Message::Command(_) => Kind::Command,
            Message::Telemetry(_) => Kind::Telemetry,
            Message::Fault(_) => Kind::Fault,
            Message::Heartbeat => Kind::Heartbeat,
            Message::Trajectory(_) => Kind::Trajectory,
            Message::Geometry(_) => Kind::Geometry,
            Message::SpatialGeometry(_) => Kind::SpatialGeometry,
        }
    }
}
