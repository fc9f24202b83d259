//! The controller node: the firmware's main-loop logic, written once.
//!
//! Feed it the bytes that arrived ([`Node::receive`]) and call [`Node::tick`] once a
//! control period from a timer; it appends the bytes to send to an [`Outbox`]. The
//! firmware adds only the byte pipe and the clock; the host's emulation runs the same
//! code.
//!
//! Rules:
//! - Nothing is controlled before a [`Hello`] is accepted; measurements get a zero
//!   torque with [`status::UNCONFIGURED`].
//! - Sequence numbers compare as serial numbers (RFC 1982, modulo 2³²): a
//!   measurement is newer when `seq − last` (wrapping) is in `1 ..= 2³¹ − 1`. Equal
//!   is a duplicate, anything else out of order; both are dropped and counted. A
//!   newer one after a jump is accepted and the jump counted as a gap. So `seq` may
//!   wrap from `2³² − 1` to `0` in a session (at 1 kHz, after 49.7 days).
//! - The watchdog is armed by the first measurement a session accepts (not by its
//!   `Hello`: however long a host takes from the HelloAck to its first measurement, a
//!   new handshake is never answered by a trip). From then it counts ticks since the
//!   last valid measurement; when more than
//!   `watchdog_periods` ticks pass (that many measurements missed), it latches a fault,
//!   sends a [`Fault`] frame and from then on answers every measurement and every idle
//!   tick with the safe torque (zero) and [`status::WATCHDOG`], until a new `Hello`.
//!   Bad frames never refresh it. Every measurement the node accepts by its sequence
//!   number feeds it, including those the controller then refuses.
//! - Every other condition that would make the node refuse all later measurements
//!   latches a fault too, with its [`FaultCode`] in a [`Fault`] frame, and from then
//!   on every measurement is answered with the safe torque and [`status::FAULT`] until
//!   a new `Hello`: a time more than the controller's longest step (1 s) after the last
//!   accepted one ([`FaultCode::TimeJump`]), a time not after it
//!   ([`FaultCode::TimeReversed`]), or `watchdog_periods` measurements in a row refused
//!   by the controller ([`FaultCode::Refused`]).
//! - With [`options::SAMPLED`] in the `Hello` the node is time-triggered: a measurement
//!   is checked by its sequence number and feeds the watchdog when it arrives, and is
//!   stepped at the next [`Node::tick`] (the newest one, if several arrived: the others
//!   are counted as [`NodeStats::overwritten`]); a tick with none sends nothing and
//!   counts [`NodeStats::stale_ticks`]. Every other rule is the same, applied at the
//!   tick. Without it the node steps as each measurement arrives.
//! - A new `Hello` with the same configuration keeps `Â` and restarts the filters
//!   (after a [`FaultCode::Refused`] fault it starts again from `Â(0)`); one with
//!   another configuration builds a new controller from its `Â(0)`. A `Hello` for
//!   another `N` or `Q`, with an option bit the node does not know, or with
//!   `watchdog_periods = 0` is answered with a [`HelloReject`] naming the reason.

use nalgebra::SVector;
use tsmc_core::{
    ArmModel, Config, Controller, Gains, Measurement as CoreMeasurement, OddRatio, Options,
    ParamBox, Real,
};
use tsmc_core::{Output, PhasedSines, ReferencePoint, SumOfSines};

use crate::frame::{DecodeError, Decoder, MAX_FRAME};
use crate::geometry::WireModel;
use crate::message::{
    options, status, Command, Fault, FaultCode, Hello, HelloReject, Measurement, Message,
    RejectReason, Telemetry, Trajectory, SCALAR_F32, SCALAR_F64, VERSION,
};
use crate::reply::encode_reply_with;

/// Bytes waiting to be sent.
pub type Outbox = heapless::Vec<u8, 1024>;

/// What the node has seen, every counter since power-up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NodeStats {
    /// Frames decoded.
    pub frames_ok: u32,
    /// Frames rejected: over [`MAX_FRAME`].
    pub overlong: u32,
    /// Frames rejected: bad COBS.
    pub cobs: u32,
    /// Frames rejected: too short.
    pub too_short: u32,
    /// Frames rejected: CRC mismatch.
    pub crc: u32,
    /// Frames rejected: protocol version.
    pub version: u32,
    /// Frames rejected: unknown kind.
    pub unknown_kind: u32,
    /// Frames rejected: body (including the wrong `N`/`Q`).
    pub body: u32,
    /// Frames of a kind the node does not accept (its own kinds echoed back).
    pub unexpected: u32,
    /// Measurements dropped as duplicates.
    pub duplicates: u32,
    /// Measurements dropped as out of order.
    pub out_of_order: u32,
    /// Measurements missing between accepted ones.
    pub gaps: u32,
    /// Measurements the controller rejected (non-finite input).
    pub rejected: u32,
    /// Controller steps taken.
    pub steps: u32,
    /// Watchdog trips.
    pub watchdog_trips: u32,
    /// Handshakes refused.
    pub hello_rejected: u32,
    /// Frames that did not fit the outbox.
    pub tx_overflow: u32,
    /// Time-triggered ([`options::SAMPLED`]): ticks without a new measurement to step.
    pub stale_ticks: u32,
    /// Time-triggered: measurements replaced by a newer one before a tick stepped them.
    pub overwritten: u32,
}

impl NodeStats {
    /// All rejected frames.
    pub fn decode_errors(&self) -> u32 {
        self.overlong
            + self.cobs
            + self.too_short
            + self.crc
            + self.version
            + self.unknown_kind
            + self.body
    }

    fn count(&mut self, e: DecodeError) {
        let c = match e {
            DecodeError::Overlong => &mut self.overlong,
            DecodeError::Cobs => &mut self.cobs,
            DecodeError::TooShort => &mut self.too_short,
            DecodeError::Crc => &mut self.crc,
            DecodeError::Version(_) => &mut self.version,
            DecodeError::UnknownKind(_) => &mut self.unknown_kind,
            _ => &mut self.body,
        };
        *c = c.saturating_add(1);
    }
}

/// The reference trajectory as the node evaluates it, from the sample time.
pub trait Reference<T: Real, const N: usize> {
    /// `Θd`, `Θ̇d`, `Θ̈d` at `time_us` after the handshake.
    fn at(&self, time_us: u64) -> ReferencePoint<T, N>;
}

/// A sum of sines as the host's links evaluate it, with its [`PhasedSines`] form worked
/// out once when the run is set up (not at every sample: converting is ≈ 280 host
/// instructions, more than evaluating).
///
/// At the sample time, in `T`: for `f32` through [`PhasedSines`] (integer phase, no `f64`
/// on the target; what the firmware holds as a constant), for `f64` (or a reference too
/// fast for the integer phase, see [`PhasedSines::from_sines`]) with
/// [`SumOfSines::evaluate_reduced`] (arguments reduced in `f64`, where time in whole
/// microseconds is exact). Host and node run this same code, so they see the same
/// reference bits.
///
/// ```
/// use tsmc_core::{ReferencePoint, SumOfSines};
/// use tsmc_proto::node::{Reference, SineReference};
/// let r = SineReference::new(SumOfSines::<f64, 2, 2>::section4());
/// let p: ReferencePoint<f32, 2> = r.at(1_000);
/// let want = SumOfSines::<f64, 2, 2>::section4().evaluate(1e-3);
/// assert!((f64::from(p.q[0]) - want.q[0]).abs() < 1e-6);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineReference<const N: usize, const K: usize> {
    sines: SumOfSines<f64, N, K>,
    phased: Option<PhasedSines<N, K>>,
}

impl<const N: usize, const K: usize> SineReference<N, K> {
    /// The reference `sines`, converted once.
    pub fn new(sines: SumOfSines<f64, N, K>) -> Self {
        SineReference {
            phased: PhasedSines::from_sines(&sines),
            sines,
        }
    }

    /// The sines this reference evaluates.
    pub fn sines(&self) -> &SumOfSines<f64, N, K> {
        &self.sines
    }
}

impl<T: Real, const N: usize, const K: usize> Reference<T, N> for SineReference<N, K> {
    fn at(&self, time_us: u64) -> ReferencePoint<T, N> {
        let single = T::EPSILON.to_f64() >= f64::from(f32::EPSILON);
        match &self.phased {
            Some(p) if single => Reference::<T, N>::at(p, time_us),
            _ => self.sines.evaluate_reduced(micros_to_seconds(time_us)),
        }
    }
}

/// [`PhasedSines::at`], widened to `T` (exactly; the identity for `f32`).
impl<T: Real, const N: usize, const K: usize> Reference<T, N> for PhasedSines<N, K> {
    fn at(&self, time_us: u64) -> ReferencePoint<T, N> {
        let p = PhasedSines::at(self, time_us);
        let to_t = |x: f32| T::of(f64::from(x));
        ReferencePoint {
            q: p.q.map(to_t),
            qd: p.qd.map(to_t),
            qdd: p.qdd.map(to_t),
        }
    }
}

/// `dt_us` microseconds in seconds, in `T`, as the node and the host's ideal link both
/// compute it: correctly rounded. In `f32` it is divided in `f32` (exact below 2²⁴ µs,
/// 16.7 s, longer than any `max_dt` a wire carries), so no soft `f64` runs on the target;
/// in `f64` it is `dt_us · 1e-6`.
///
/// ```
/// use tsmc_proto::node::dt_seconds;
/// assert_eq!(dt_seconds::<f32>(1000), 0.001_f32);
/// assert_eq!(dt_seconds::<f64>(1000), 1000.0 * 1e-6);
/// ```
pub fn dt_seconds<T: Real>(dt_us: u32) -> T {
    if T::EPSILON.to_f64() >= f64::from(f32::EPSILON) {
        T::of(f64::from(dt_us as f32 / 1e6))
    } else {
        T::of(f64::from(dt_us) * 1e-6)
    }
}

/// Whether sequence number `seq` is newer than `last` in serial-number order (RFC
/// 1982, modulo 2³²): `seq − last` (wrapping) in `1 ..= 2³¹ − 1`. The node drops a
/// measurement that is not newer; a host drops a late command that is not.
///
/// ```
/// use tsmc_proto::node::seq_newer;
/// assert!(seq_newer(0, u32::MAX)); // across the wrap
/// assert!(!seq_newer(5, 5) && !seq_newer(4, 5));
/// assert!(!seq_newer(5u32.wrapping_add(1 << 31), 5)); // half the space away: older
/// ```
pub const fn seq_newer(seq: u32, last: u32) -> bool {
    let ahead = seq.wrapping_sub(last);
    ahead != 0 && ahead < 1 << 31
}

/// Every option bit this node knows; a `Hello` with any other is refused.
pub const KNOWN_OPTIONS: u8 =
    options::BOUNDARY_LAYER | options::PROJECTION | options::TORQUE_LIMIT | options::SAMPLED;

/// `time_us` in seconds, as `f64`: exactly `time_us as f64 * 1e-6` below 2⁵³ µs (285
/// years), computed from the two 32-bit halves, so that an MCU without a
/// double-precision unit needs no software `u64 → f64` routine (each half converts
/// exactly and `hi · 2³²` is exact, so the sum is the one rounding of `as f64`).
///
/// ```
/// use tsmc_proto::node::micros_to_seconds;
/// for t in [0u64, 1_000, (1 << 32) + 7, 4_400_000_000, (1 << 53) - 1] {
///     assert_eq!(micros_to_seconds(t), t as f64 * 1e-6);
/// }
/// ```
pub fn micros_to_seconds(time_us: u64) -> f64 {
    let hi = f64::from((time_us >> 32) as u32) * 4_294_967_296.0;
    let lo = f64::from(time_us as u32);
    (hi + lo) * 1e-6
}

/// Whether two handshakes carry the same configuration, bit for bit (`-0.0` and `0.0`
/// differ, which only costs a rebuilt controller). Slice by slice, not the derived
/// `PartialEq` (field by field, unrolled: about 700 bytes more on the target).
fn same_hello<const N: usize, const Q: usize>(a: &Hello<N, Q>, b: &Hello<N, Q>) -> bool {
    #[inline(never)]
    fn bits(a: &[f32], b: &[f32]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    }
    // every field by name (no `..`): a field added to `Hello` must be added here
    let Hello {
        version,
        joints,
        params,
        scalar,
        period_us,
        watchdog_periods,
        telemetry_every,
        lambda,
        k,
        rho,
        adaptation,
        gamma,
        lambda_f,
        p,
        r,
        a_hat0,
        error_floor,
        options,
        boundary_layer,
        projection_lower,
        projection_upper,
        torque_limit,
    } = a;
    [
        *version, *joints, *params, *scalar, p.0, p.1, r.0, r.1, *options,
    ] == [
        b.version, b.joints, b.params, b.scalar, b.p.0, b.p.1, b.r.0, b.r.1, b.options,
    ] && (*period_us, *watchdog_periods, *telemetry_every)
        == (b.period_us, b.watchdog_periods, b.telemetry_every)
        && bits(
            &[*gamma, *lambda_f, *error_floor],
            &[b.gamma, b.lambda_f, b.error_floor],
        )
        && bits(lambda, &b.lambda)
        && bits(k, &b.k)
        && bits(rho, &b.rho)
        && bits(boundary_layer, &b.boundary_layer)
        && bits(torque_limit, &b.torque_limit)
        && bits(adaptation, &b.adaptation)
        && bits(a_hat0, &b.a_hat0)
        && bits(projection_lower, &b.projection_lower)
        && bits(projection_upper, &b.projection_upper)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `same_hello` tells apart two Hellos that differ in any one field, and only then.
    #[test]
    fn same_hello_sees_every_field() {
        let a = hello_of(&Config::<f32, 2, 7>::paper(), 1000, 10, 0);
        assert!(same_hello(&a, &a));
        let mut changed: [Hello<2, 7>; 22] = [a; 22];
        changed[0].version ^= 1;
        changed[1].joints ^= 1;
        changed[2].params ^= 1;
        changed[3].scalar ^= 1;
        changed[4].period_us ^= 1;
        changed[5].watchdog_periods ^= 1;
        changed[6].telemetry_every ^= 1;
        changed[7].lambda[1] += 1.0;
        changed[8].k[1] += 1.0;
        changed[9].rho[1] += 1.0;
        changed[10].adaptation[6] += 1.0;
        changed[11].gamma += 1.0;
        changed[12].lambda_f += 1.0;
        changed[13].p.1 ^= 2;
        changed[14].r.0 ^= 2;
        changed[15].a_hat0[6] += 1.0;
        changed[16].error_floor += 1.0;
        changed[17].options ^= 1;
        changed[18].boundary_layer[1] += 1.0;
        changed[19].projection_lower[6] += 1.0;
        changed[20].projection_upper[6] += 1.0;
        changed[21].torque_limit[1] += 1.0;
        for (i, c) in changed.iter().enumerate() {
            assert!(!same_hello(&a, c), "field {i}");
            assert_ne!(a, *c, "field {i} (the derived equality agrees)");
        }
    }
}

/// The scalar tag of `T` in a [`Hello`].
fn scalar_tag<T: Real>() -> u8 {
    if T::EPSILON.to_f64() > 1e-10 {
        SCALAR_F32
    } else {
        SCALAR_F64
    }
}

/// `v` as `f32`s.
fn to_f32s<T: Real, const D: usize>(v: &SVector<T, D>) -> [f32; D] {
    let mut a = [0.0_f32; D];
    for (d, &x) in a.iter_mut().zip(v.iter()) {
        *d = x.to_f64() as f32;
    }
    a
}

/// The [`Hello`] that describes `config` (the inverse of [`config_of`], up to the
/// rounding of the gains to `f32` on the wire).
///
/// ```
/// use tsmc_core::Config;
/// use tsmc_proto::node::{config_of, hello_of};
/// let h = hello_of(&Config::<f32, 2, 7>::paper(), 1000, 10, 0);
/// assert_eq!(config_of::<f32, 2, 7>(&h), Some(Config::paper()));
/// ```
pub fn hello_of<T: Real, const N: usize, const Q: usize>(
    config: &Config<T, N, Q>,
    period_us: u32,
    watchdog_periods: u16,
    telemetry_every: u16,
) -> Hello<N, Q> {
    let g = &config.gains;
    let o = &config.options;
    let f = |x: T| x.to_f64() as f32;
    let ratio = |r: OddRatio| (r.numerator() as u8, r.denominator() as u8);
    Hello {
        version: VERSION,
        joints: N as u8,
        params: Q as u8,
        scalar: scalar_tag::<T>(),
        period_us,
        watchdog_periods,
        telemetry_every,
        lambda: to_f32s(&g.lambda),
        k: to_f32s(&g.k),
        rho: to_f32s(&g.rho),
        adaptation: to_f32s(&g.adaptation),
        gamma: f(g.gamma),
        lambda_f: f(g.lambda_f),
        p: ratio(g.p),
        r: ratio(g.r),
        a_hat0: to_f32s(&config.a_hat0),
        error_floor: f(o.error_floor),
        options: o.boundary_layer.map_or(0, |_| options::BOUNDARY_LAYER)
            | o.projection.map_or(0, |_| options::PROJECTION)
            | o.torque_limit.map_or(0, |_| options::TORQUE_LIMIT),
        boundary_layer: o.boundary_layer.map_or([0.0; N], |b| to_f32s(&b)),
        projection_lower: o.projection.map_or([0.0; Q], |b| to_f32s(&b.lower)),
        projection_upper: o.projection.map_or([0.0; Q], |b| to_f32s(&b.upper)),
        torque_limit: o.torque_limit.map_or([0.0; N], |t| to_f32s(&t)),
    }
}

/// The controller configuration a [`Hello`] describes.
pub fn config_of<T: Real, const N: usize, const Q: usize>(
    h: &Hello<N, Q>,
) -> Option<Config<T, N, Q>> {
    fn v<T: Real>(a: &[f32]) -> impl Iterator<Item = T> + '_ {
        a.iter().map(|&x| T::of(f64::from(x)))
    }
    // (1, 1) is the linear surface of the baselines, outside (6) but valid
    let ratio = |z: (u8, u8)| match z {
        (1, 1) => Some(OddRatio::ONE),
        _ => OddRatio::new(u32::from(z.0), u32::from(z.1)).ok(),
    };
    Some(Config {
        gains: Gains {
            lambda: SVector::from_iterator(v::<T>(&h.lambda)),
            k: SVector::from_iterator(v::<T>(&h.k)),
            rho: SVector::from_iterator(v::<T>(&h.rho)),
            adaptation: SVector::from_iterator(v::<T>(&h.adaptation)),
            gamma: T::of(f64::from(h.gamma)),
            lambda_f: T::of(f64::from(h.lambda_f)),
            p: ratio(h.p)?,
            r: ratio(h.r)?,
        },
        options: Options {
            error_floor: T::of(f64::from(h.error_floor)),
            boundary_layer: (h.options & options::BOUNDARY_LAYER != 0)
                .then(|| SVector::from_iterator(v::<T>(&h.boundary_layer))),
            projection: (h.options & options::PROJECTION != 0).then(|| ParamBox {
                lower: SVector::from_iterator(v::<T>(&h.projection_lower)),
                upper: SVector::from_iterator(v::<T>(&h.projection_upper)),
            }),
            torque_limit: (h.options & options::TORQUE_LIMIT != 0)
                .then(|| SVector::from_iterator(v::<T>(&h.torque_limit))),
            // not on the wire: the node keeps the paper preset's input limit and max dt
            ..Options::paper()
        },
        a_hat0: SVector::from_iterator(v::<T>(&h.a_hat0)),
    })
}

/// What a session holds: reset whole by an accepted Hello (to `Default`, with the setup
/// the platform requires), so a field added here starts afresh every session.
#[derive(Debug, Clone, Default)]
struct Session<const N: usize> {
    last_seq: Option<u32>,
    last_time_us: Option<u64>,
    idle_ticks: u32,
    fault: Option<FaultCode>,
    refused_in_row: u32,
    since_telemetry: u16,
    /// The reference sent over the wire since the last accepted Hello, if any (it
    /// replaces the one the node was built with).
    trajectory: Option<PhasedSines<N, 2>>,
    /// What this session was given of the setup the platform may require
    /// ([`Node::require_setup`]): (geometry, trajectory).
    setup_given: (bool, bool),
    /// Time-triggered: the newest measurement not yet stepped, with its sequence number.
    pending: Option<(u32, Measurement<N>)>,
}

/// The controller node for an `N`-joint arm with `Q` parameters, scalar `T`.
#[derive(Debug, Clone)]
pub struct Node<T: Real, M, R, const N: usize, const Q: usize> {
    model: M,
    reference: R,
    decoder: Decoder<N, Q>,
    controller: Option<Controller<T, M, N, Q>>,
    hello: Option<Hello<N, Q>>,
    /// The session's state, reset whole by an accepted Hello.
    session: Session<N>,
    /// The controller's longest step in µs (from its `max_dt`, set at the handshake):
    /// a longer gap between measurements is a time jump.
    max_gap_us: u32,
    step_ticks: u32,
    stack_bytes: u32,
    marks: Option<Marks>,
    /// The platform's rule: a session needs a [`Geometry`](crate::Geometry) (or a
    /// spatial one) and a [`Trajectory`] before its first step ([`Node::require_setup`]).
    setup_required: bool,
    prev_period: [u32; 4],
    overruns: u32,
    /// The option bits this node accepts ([`KNOWN_OPTIONS`] unless the platform
    /// withdrew some, see [`Node::without_options`]).
    accepted_options: u8,
    /// The longest period a time-triggered Hello may ask for (µs): the platform's timer
    /// limit, see [`Node::limit_sampled_period`].
    sampled_period_max_us: u32,
    /// Whether each step's whole output is kept ([`Node::keep_outputs`]).
    keep_outputs: bool,
    last_output: Option<(u32, Output<T, N, Q>)>,
    stats: NodeStats,
    /// Encoding buffers, kept so that a reply does not clear two frames' worth of
    /// stack each time.
    scratch: [u8; MAX_FRAME],
    frame: [u8; MAX_FRAME],
}

/// What [`Node::receive_timed`] does with one frame.
enum Handled<const N: usize> {
    /// No whole frame was left.
    NoFrame,
    /// The frame was handled (or counted as an error).
    Done,
    /// A measurement, to be stepped by the caller.
    Measurement(u32, Measurement<N>),
}

/// The names of the four parts of a control period's work in
/// [`Telemetry::period`](crate::Telemetry::period), in order.
pub const PERIOD_PARTS: [&str; 4] = ["receive+decode", "reference", "step", "encode+send"];

/// Clock readings inside the handling of one measurement: decoded, reference
/// evaluated, step done, replies encoded.
#[derive(Debug, Clone, Copy)]
struct Marks {
    decoded: u32,
    reference: u32,
    stepped: u32,
}

impl<T, M, R, const N: usize, const Q: usize> Node<T, M, R, N, Q>
where
    T: Real,
    M: ArmModel<T, N, Q> + WireModel<N> + Clone,
    R: Reference<T, N>,
{
    /// A node for `model`, following `reference`, not yet configured.
    // inlined, so that a firmware writing it into its static builds it there, not in a
    // stack temporary that is then copied (2.7 KB of stack at start-up, measured)
    #[inline(always)]
    pub fn new(model: M, reference: R) -> Self {
        Node {
            model,
            reference,
            decoder: Decoder::new(),
            controller: None,
            hello: None,
            session: Session::default(),
            max_gap_us: 0,
            step_ticks: 0,
            stack_bytes: 0,
            marks: None,
            setup_required: false,
            prev_period: [0; 4],
            overruns: 0,
            accepted_options: KNOWN_OPTIONS,
            sampled_period_max_us: u32::MAX,
            keep_outputs: false,
            last_output: None,
            stats: NodeStats::default(),
            scratch: [0; MAX_FRAME],
            frame: [0; MAX_FRAME],
        }
    }

    /// The node keeps each step's whole controller output for [`Node::last_output`] (an
    /// emulation that looks inside the node asks for it). A firmware does not: the
    /// output holds the `N × Q` regressor, 1.4 KB on a seven-joint base set, whose copy
    /// every period is work the wire never carries.
    pub fn keep_outputs(&mut self) {
        self.keep_outputs = true;
    }

    /// The node refuses a `Hello` with any of the option bits `unsupported`
    /// ([`RejectReason::Options`]): for a platform that cannot honour them, e.g. one
    /// without a periodic timer refusing [`options::SAMPLED`].
    /// In place (a node is kilobytes: a firmware keeps it in a static, not on the stack).
    pub fn withdraw_options(&mut self, unsupported: u8) {
        self.accepted_options &= !unsupported;
    }

    /// The node refuses a time-triggered Hello ([`options::SAMPLED`]) whose period is
    /// longer than `us` ([`RejectReason::Period`]): the longest period the platform's
    /// control timer can make.
    /// In place, as [`Node::withdraw_options`].
    pub fn limit_sampled_period(&mut self, us: u32) {
        self.sampled_period_max_us = us;
    }

    /// Every session must send a [`Geometry`](crate::Geometry) (a
    /// [`crate::SpatialGeometry`] for a spatial chain) and a [`Trajectory`] (in either
    /// order) before the node steps: until both have been accepted, measurements are
    /// answered with the safe torque and [`status::UNCONFIGURED`]. For a firmware built
    /// for a model shape with no arm and no reference to assume (a planar chain of any
    /// lengths, a spatial chain); without it the node's own model and reference are used until a
    /// Geometry or a Trajectory replaces them. In place, as [`Node::withdraw_options`].
    pub fn require_setup(&mut self) {
        self.setup_required = true;
    }

    /// Whether the accepted handshake asked for time-triggered stepping
    /// ([`options::SAMPLED`]): the platform then calls [`Node::tick_timed`] from its
    /// control interrupt, once a period.
    pub fn sampled(&self) -> bool {
        self.hello
            .is_some_and(|h| h.options & options::SAMPLED != 0)
    }

    /// The last controller output with the sequence number of its measurement (for
    /// an emulation that can look inside the node; a real link sees only telemetry).
    /// `None` unless the node was asked to keep them ([`Node::keep_outputs`]).
    pub fn last_output(&self) -> Option<&(u32, Output<T, N, Q>)> {
        self.last_output.as_ref()
    }

    /// The platform tells the node its stack high-water mark, for telemetry.
    pub fn set_stack_bytes(&mut self, bytes: u32) {
        self.stack_bytes = bytes;
    }

    /// The control period of the accepted handshake (µs), if any.
    pub fn period_us(&self) -> Option<u32> {
        self.hello.map(|h| h.period_us)
    }

    /// The counters.
    pub fn stats(&self) -> &NodeStats {
        &self.stats
    }

    /// `true` while a fault (the watchdog's or another) is latched.
    pub fn faulted(&self) -> bool {
        self.session.fault.is_some()
    }

    /// The latched fault, if any.
    pub fn fault(&self) -> Option<FaultCode> {
        self.session.fault
    }

    /// The controller, once configured.
    pub fn controller(&self) -> Option<&Controller<T, M, N, Q>> {
        self.controller.as_ref()
    }

    /// Ticks (of the clock passed to [`Node::receive_timed`]) the last step took.
    pub fn step_ticks(&self) -> u32 {
        self.step_ticks
    }

    /// The platform ends a pass of its loop in which a measurement may have been
    /// handled: `started` and `ended` are its clock at the start of the pass (before the
    /// bytes were taken from the receiver) and after the last reply byte was handed to
    /// the transmitter, `rx_extra` the ticks its receive interrupt spent on this pass's
    /// bytes, `budget` the control period in ticks. If a measurement was handled, its
    /// four parts ([`PERIOD_PARTS`]) go into the next Telemetry and a period longer than
    /// `budget` counts as an overrun. Wrapping differences are taken. Returns whether a
    /// period ended (a measurement had been handled since the last call).
    pub fn end_period(&mut self, started: u32, ended: u32, rx_extra: u32, budget: u32) -> bool {
        let Some(m) = self.marks.take() else {
            return false;
        };
        let parts = [
            m.decoded.wrapping_sub(started).wrapping_add(rx_extra),
            m.reference.wrapping_sub(m.decoded),
            m.stepped.wrapping_sub(m.reference),
            ended.wrapping_sub(m.stepped),
        ];
        let total = parts.iter().fold(0u32, |a, &p| a.saturating_add(p));
        if total > budget {
            self.overruns = self.overruns.saturating_add(1);
        }
        self.prev_period = parts;
        true
    }

    /// The previous period's parts ([`PERIOD_PARTS`]) and the overruns so far, as the
    /// next Telemetry carries them.
    pub fn period_profile(&self) -> ([u32; 4], u32) {
        (self.prev_period, self.overruns)
    }

    fn send(&mut self, seq: u32, msg: &Message<N, Q>, out: &mut Outbox) {
        let (scratch, buf) = (&mut self.scratch, &mut self.frame);
        match encode_reply_with(seq, msg, scratch, buf) {
            Ok(n) => match buf.get(..n) {
                Some(bytes) if out.extend_from_slice(bytes).is_ok() => {}
                _ => self.stats.tx_overflow = self.stats.tx_overflow.saturating_add(1),
            },
            Err(_) => self.stats.tx_overflow = self.stats.tx_overflow.saturating_add(1),
        }
    }

    fn safe(&mut self, seq: u32, flags: u8, out: &mut Outbox) {
        let msg = Message::Command(Command {
            torque: [0.0; N],
            status: flags,
        });
        self.send(seq, &msg, out);
    }

    /// Processes received bytes; appends replies to `out`.
    pub fn receive(&mut self, bytes: &[u8], out: &mut Outbox) {
        self.receive_timed(bytes, out, || 0);
    }

    /// As [`Node::receive`], timing each controller step with `clock` (a free-running
    /// counter; wrapping differences are taken).
    pub fn receive_timed(
        &mut self,
        bytes: &[u8],
        out: &mut Outbox,
        mut clock: impl FnMut() -> u32,
    ) {
        let mut rest = bytes;
        // a frame is decoded and handled out of line, and only a measurement comes back
        // to be stepped here: the decoded message (up to a Hello of `5N + 4Q` floats,
        // 940 bytes for a seven-joint base set) and its copies are off the stack before
        // the controller step's frames go on it (5.9 KB less under the step, measured on
        // the `spatial7` firmware)
        loop {
            match self.next_frame_handled(&mut rest, out) {
                Handled::NoFrame => break,
                Handled::Done => {}
                Handled::Measurement(seq, m) => self.on_measurement(seq, &m, out, &mut clock),
            }
        }
    }

    /// Decodes the next frame of `rest` and handles it, but for a measurement, which it
    /// returns.
    #[inline(never)]
    fn next_frame_handled(&mut self, rest: &mut &[u8], out: &mut Outbox) -> Handled<N> {
        // a model that is not a spatial chain reads no SpatialGeometry (its decoder is
        // then not in the build): refused unread, as its model would refuse it
        let spatial: crate::frame::SpatialBody<N, Q> = if M::SPATIAL {
            Some(crate::frame::spatial_body::<N, Q>)
        } else {
            None
        };
        let Some(r) = self.decoder.next_frame_taking(rest, spatial) else {
            return Handled::NoFrame;
        };
        match r {
            Err(DecodeError::NotTaken { seq }) => {
                self.stats.frames_ok = self.stats.frames_ok.saturating_add(1);
                self.on_geometry(seq, None, out);
            }
            Err(DecodeError::HelloSize {
                seq,
                joints,
                params: _,
            }) => {
                self.stats.count(DecodeError::Body);
                self.stats.hello_rejected = self.stats.hello_rejected.saturating_add(1);
                let reason = if usize::from(joints) != N {
                    RejectReason::Joints
                } else {
                    RejectReason::Params
                };
                self.send(seq, &Message::HelloReject(HelloReject { reason }), out);
            }
            Err(e) => self.stats.count(e),
            Ok((header, msg)) => {
                self.stats.frames_ok = self.stats.frames_ok.saturating_add(1);
                match msg {
                    Message::Hello(h) => self.on_hello(header.seq, &h, out),
                    Message::Measurement(m) => return Handled::Measurement(header.seq, m),
                    Message::Heartbeat => self.send(header.seq, &Message::Heartbeat, out),
                    Message::Trajectory(t) => self.on_trajectory(header.seq, &t, out),
                    Message::Geometry(g) => {
                        let model = self.model.with_geometry(&g);
                        self.on_geometry(header.seq, model, out)
                    }
                    Message::SpatialGeometry(g) => {
                        let model = self.model.with_spatial_geometry(&g);
                        self.on_geometry(header.seq, model, out)
                    }
                    _ => self.stats.unexpected = self.stats.unexpected.saturating_add(1),
                }
            }
        }
        Handled::Done
    }

    /// Once a control period, from the node's timer: advances the watchdog.
    pub fn tick(&mut self, out: &mut Outbox) {
        self.tick_timed(out, || 0);
    }

    /// As [`Node::tick`], timing the step with `clock` as [`Node::receive_timed`] does.
    /// Time-triggered ([`options::SAMPLED`]), this is where the newest measurement is
    /// stepped and answered, before the watchdog advances.
    #[inline(never)] // one copy on a target whose two loops both call it (flash)
    pub fn tick_timed(&mut self, out: &mut Outbox, mut clock: impl FnMut() -> u32) {
        let Some(h) = self.hello else { return };
        if h.options & options::SAMPLED != 0 {
            match self.session.pending.take() {
                Some((seq, m)) => self.control(seq, &m, &h, out, &mut clock),
                None => self.stats.stale_ticks = self.stats.stale_ticks.saturating_add(1),
            }
        }
        if self.session.last_seq.is_none() {
            // armed by the session's first measurement: the ticks between a HelloAck
            // and it count nothing, so a recovery Hello is never answered by a re-trip
            return;
        }
        self.session.idle_ticks = self.session.idle_ticks.saturating_add(1);
        if self.session.idle_ticks > u32::from(h.watchdog_periods) {
            if self.session.fault.is_none() {
                self.stats.watchdog_trips = self.stats.watchdog_trips.saturating_add(1);
                self.latch(FaultCode::Watchdog, out);
            }
            // keep the actuators at the safe torque while nothing arrives
            let seq = self.session.last_seq.unwrap_or(0);
            let flags = self.fault_flags();
            self.safe(seq, flags, out);
        }
    }

    /// Latches `code` and sends its [`Fault`] frame (with the last accepted sequence
    /// number).
    fn latch(&mut self, code: FaultCode, out: &mut Outbox) {
        self.session.fault = Some(code);
        let seq = self.session.last_seq.unwrap_or(0);
        self.send(seq, &Message::Fault(Fault { code }), out);
    }

    /// Latches `code` on measurement `seq` and answers it with the safe torque.
    fn trip(&mut self, code: FaultCode, seq: u32, out: &mut Outbox) {
        self.latch(code, out);
        let flags = self.fault_flags();
        self.safe(seq, flags, out);
    }

    /// The status bit of the latched fault (0 with none).
    fn fault_flags(&self) -> u8 {
        match self.session.fault {
            None => 0,
            Some(FaultCode::Watchdog) => status::WATCHDOG,
            Some(_) => status::FAULT,
        }
    }

    // not inlined: its frame (a controller being built) then sits on the stack only while
    // a Hello is handled, not under every step (1.2 KB of a firmware's stack)
    #[inline(never)]
    fn on_hello(&mut self, seq: u32, h: &Hello<N, Q>, out: &mut Outbox) {
        let reason = if h.version != VERSION {
            Some(RejectReason::Version)
        } else if usize::from(h.joints) != N {
            Some(RejectReason::Joints)
        } else if usize::from(h.params) != Q {
            Some(RejectReason::Params)
        } else if h.scalar != scalar_tag::<T>() {
            Some(RejectReason::Scalar)
        } else if h.period_us == 0
            || (h.options & options::SAMPLED != 0 && h.period_us > self.sampled_period_max_us)
        {
            Some(RejectReason::Period)
        } else if h.options & !self.accepted_options != 0 {
            Some(RejectReason::Options)
        } else if h.watchdog_periods == 0 {
            Some(RejectReason::Watchdog)
        } else {
            None
        };
        let built = match (reason, config_of::<T, N, Q>(h)) {
            (Some(r), _) => Err(r),
            (None, None) => Err(RejectReason::Config),
            (None, Some(cfg)) => match (&mut self.controller, self.hello) {
                (Some(ctl), Some(old)) if same_hello(&old, h) => {
                    // a new session starts from the built-in model, as from the
                    // built-in trajectory, until told otherwise
                    ctl.set_model(self.model.clone());
                    if self.session.fault == Some(FaultCode::Refused) {
                        ctl.reset();
                    } else {
                        ctl.restart();
                    }
                    Ok(())
                }
                _ => match Controller::new(self.model.clone(), cfg) {
                    Ok(ctl) => {
                        self.controller = Some(ctl);
                        Ok(())
                    }
                    Err(_) => Err(RejectReason::Config),
                },
            },
        };
        match built {
            Ok(()) => {
                if let Some(c) = &self.controller {
                    // once a handshake, in integers from then on (no soft f64 a period)
                    // (saturating at 71 minutes: a longer max_dt is no use across a wire)
                    // (in T: for f32 a multiply and a hardware conversion, no soft f64 —
                    // the widening and narrowing of an f32 cancel)
                    let us = (c.config().options.max_dt * T::of(1e6)).to_f64();
                    self.max_gap_us = if T::EPSILON.to_f64() >= f64::from(f32::EPSILON) {
                        (us as f32) as u32
                    } else {
                        us as u32
                    };
                }
                self.hello = Some(*h);
                // a new session: nothing of the last one carries over (the built-in
                // trajectory until told otherwise, no fault, no seq)
                self.session = Session::default();
                self.send(seq, &Message::HelloAck, out);
            }
            Err(reason) => {
                self.stats.hello_rejected = self.stats.hello_rejected.saturating_add(1);
                self.send(seq, &Message::HelloReject(HelloReject { reason }), out);
            }
        }
    }

    /// A reference over the wire: accepted after a handshake, with finite coefficients
    /// (HelloAck), else refused (HelloReject, [`RejectReason::Trajectory`]).
    fn on_trajectory(&mut self, seq: u32, t: &Trajectory<N>, out: &mut Outbox) {
        // bounded at the frame that brings it: a reference beyond the controller's input
        // limit would be accepted here and then refuse every measurement (Fault 3)
        let limit = self
            .controller
            .as_ref()
            .map(|c| c.config().options.input_limit.to_f64() as f32);
        let bounded = limit.is_some_and(|l| t.bounded_by(l));
        match (self.hello, t.sines().filter(|_| bounded)) {
            (Some(_), Some(p)) => {
                self.session.trajectory = Some(p);
                self.session.setup_given.1 = true;
                self.send(seq, &Message::HelloAck, out);
            }
            _ => {
                self.stats.hello_rejected = self.stats.hello_rejected.saturating_add(1);
                let reason = RejectReason::Trajectory;
                self.send(seq, &Message::HelloReject(HelloReject { reason }), out);
            }
        }
    }

    /// The arm's geometry over the wire (a [`Geometry`](crate::Geometry) or a
    /// [`crate::SpatialGeometry`]), `model` what the node's model made of it: accepted
    /// after a handshake if the model takes it ([`WireModel::with_geometry`],
    /// [`WireModel::with_spatial_geometry`]; HelloAck), else refused (HelloReject,
    /// [`RejectReason::Geometry`]). The controller keeps `Â` and restarts its filters.
    fn on_geometry(&mut self, seq: u32, model: Option<M>, out: &mut Outbox) {
        match (self.hello, self.controller.as_mut(), model) {
            (Some(_), Some(ctl), Some(model)) => {
                ctl.set_model(model);
                self.session.setup_given.0 = true;
                self.send(seq, &Message::HelloAck, out);
            }
            _ => {
                self.stats.hello_rejected = self.stats.hello_rejected.saturating_add(1);
                let reason = RejectReason::Geometry;
                self.send(seq, &Message::HelloReject(HelloReject { reason }), out);
            }
        }
    }

    fn on_measurement(
        &mut self,
        seq: u32,
        m: &Measurement<N>,
        out: &mut Outbox,
        clock: &mut dyn FnMut() -> u32,
    ) {
        let Some(h) = self.hello else {
            self.safe(seq, status::UNCONFIGURED, out);
            return;
        };
        if let Some(last) = self.session.last_seq {
            if seq == last {
                self.stats.duplicates = self.stats.duplicates.saturating_add(1);
                return;
            }
            if !seq_newer(seq, last) {
                self.stats.out_of_order = self.stats.out_of_order.saturating_add(1);
                return;
            }
            self.stats.gaps = self.stats.gaps.saturating_add(seq.wrapping_sub(last) - 1);
        }
        self.session.last_seq = Some(seq);
        self.session.idle_ticks = 0; // a valid measurement: the only thing that feeds the watchdog
        if h.options & options::SAMPLED != 0 {
            // time-triggered: stepped at the next tick, the newest one winning
            if self.session.pending.replace((seq, *m)).is_some() {
                self.stats.overwritten = self.stats.overwritten.saturating_add(1);
            }
            return;
        }
        self.control(seq, m, &h, out, clock);
    }

    /// Steps measurement `seq` (accepted by its sequence number) and sends its answer:
    /// the safe torque while a fault is latched, a fault on a time that jumps or goes
    /// back, else the controller's torque (and the Telemetry when due).
    fn control(
        &mut self,
        seq: u32,
        m: &Measurement<N>,
        h: &Hello<N, Q>,
        out: &mut Outbox,
        clock: &mut dyn FnMut() -> u32,
    ) {
        if self.session.fault.is_some() {
            let flags = self.fault_flags();
            self.safe(seq, flags, out);
            return;
        }
        if self.setup_required && self.session.setup_given != (true, true) {
            self.safe(seq, status::UNCONFIGURED, out);
            return;
        }
        let dt_us = match self.session.last_time_us {
            None => u64::from(h.period_us),
            Some(t0) if m.time_us <= t0 => return self.trip(FaultCode::TimeReversed, seq, out),
            Some(t0) => m.time_us - t0,
        };
        if dt_us > u64::from(self.max_gap_us) {
            return self.trip(FaultCode::TimeJump, seq, out);
        }
        // at most max_gap_us now: a u32, converted without the soft u64 routine
        let dt_us = u32::try_from(dt_us).unwrap_or(self.max_gap_us);
        let decoded = clock();
        let meas = CoreMeasurement {
            q: SVector::from_iterator(m.q.iter().map(|&x| T::of(f64::from(x)))),
            qd: SVector::from_iterator(m.qd.iter().map(|&x| T::of(f64::from(x)))),
        };
        let reference = match &self.session.trajectory {
            Some(p) => Reference::<T, N>::at(p, m.time_us),
            None => self.reference.at(m.time_us),
        };
        let Some(ctl) = self.controller.as_mut() else {
            self.safe(seq, status::UNCONFIGURED, out);
            return;
        };
        let t0 = clock();
        let result = ctl.step(&meas, &reference, dt_seconds::<T>(dt_us));
        let t1 = clock();
        self.step_ticks = t1.wrapping_sub(t0);
        self.marks = Some(Marks {
            decoded,
            reference: t0,
            stepped: t1,
        });
        let out_msg = match result {
            Ok(o) => {
                if self.keep_outputs {
                    self.last_output = Some((seq, o));
                }
                self.session.last_time_us = Some(m.time_us);
                self.session.refused_in_row = 0;
                self.stats.steps = self.stats.steps.saturating_add(1);
                let mut torque = [0.0_f32; N];
                for (t, &x) in torque.iter_mut().zip(o.torque.iter()) {
                    *t = x.to_f64() as f32;
                }
                let mut flags = 0;
                if o.flags.guarded {
                    flags |= status::GUARDED;
                }
                if o.flags.saturated {
                    flags |= status::SATURATED;
                }
                let tele = if h.telemetry_every > 0 {
                    self.session.since_telemetry += 1;
                    if self.session.since_telemetry >= h.telemetry_every {
                        self.session.since_telemetry = 0;
                        let mut t = Telemetry {
                            s: [0.0; N],
                            e_f: o.e_f.to_f64() as f32,
                            a_hat: [0.0; Q],
                            step_ticks: self.step_ticks,
                            stack_bytes: self.stack_bytes,
                            period: self.prev_period,
                            overruns: self.overruns,
                        };
                        for (d, &x) in t.s.iter_mut().zip(o.s.iter()) {
                            *d = x.to_f64() as f32;
                        }
                        for (d, &x) in t.a_hat.iter_mut().zip(ctl.a_hat().iter()) {
                            *d = x.to_f64() as f32;
                        }
                        Some(t)
                    } else {
                        None
                    }
                } else {
                    None
                };
                (
                    Command {
                        torque,
                        status: flags,
                    },
                    tele,
                )
            }
            Err(_) => {
                self.stats.rejected = self.stats.rejected.saturating_add(1);
                self.session.refused_in_row = self.session.refused_in_row.saturating_add(1);
                if self.session.refused_in_row >= u32::from(h.watchdog_periods) {
                    return self.trip(FaultCode::Refused, seq, out);
                }
                (
                    Command {
                        torque: [0.0; N],
                        status: status::REJECTED,
                    },
                    None,
                )
            }
        };
        self.send(seq, &Message::Command(out_msg.0), out);
        if let Some(t) = out_msg.1 {
            self.send(seq, &Message::Telemetry(t), out);
        }
    }
}
