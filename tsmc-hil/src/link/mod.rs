//! The path from the plant's sensors to the controller and back, as a trait.
//!
//! The runner does not know what stands between the measurement and the torque: the
//! [`IdealLink`] steps the controller in place (no delay, no loss); the serial links
//! put framing, a baud rate and faults in between. Each returns the commands that
//! reach the plant, with the instant they arrive.

pub(crate) mod emulated;
pub(crate) mod ideal;
pub(crate) mod port;
pub mod qemu;
pub(crate) mod realtime;
pub mod record;
pub mod scene;
pub(crate) mod serial;
pub(crate) mod stats;
pub(crate) mod time;

pub use crate::scenario::link::{LatePolicy, LinkConfig, NodeStep};
pub use emulated::{hello_of, required_baud, EmulatedLink};
pub use ideal::{step_controller, IdealLink};
pub use port::{Port, MIN_WAIT};
pub use realtime::{Pace, RealtimeStats};
pub use serial::{node_summary, open_port, serve, SerialLink, DEFAULT_BAUD, HELLO_RETRY};
pub use stats::{LinkStats, PeriodProfile, Spread, StepProfile};
pub use time::Micros;

use nalgebra::{SMatrix, SVector};
use tsmc_proto::{encode, Hello, Message, MAX_FRAME};

use crate::Error;

/// What the plant side sends each period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample<const N: usize> {
    /// Sequence number (the period index).
    pub seq: u32,
    /// Sample time (s).
    pub t: f64,
    /// Measured positions.
    pub q: SVector<f64, N>,
    /// Measured velocities.
    pub qd: SVector<f64, N>,
}

impl<const N: usize> Sample<N> {
    /// The Measurement frame's body for this sample: time in whole µs, f32 values.
    pub fn to_wire(&self) -> tsmc_proto::Measurement<N> {
        tsmc_proto::Measurement {
            time_us: time_us(self.t),
            q: self.q.map(|x| x as f32).into(),
            qd: self.qd.map(|x| x as f32).into(),
        }
    }
}

/// What the controller reports besides the torque (the ideal link has it every period;
/// a serial link only what its telemetry carries).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Diagnostics<const N: usize, const Q: usize> {
    /// Sliding variable.
    pub s: SVector<f64, N>,
    /// Filtered prediction error.
    pub e_f: f64,
    /// The estimate `Â` after the step.
    pub a_hat: SVector<f64, Q>,
    /// `Y Â`.
    pub equivalent: SVector<f64, N>,
    /// `Θ̈r`.
    pub qdd_r: SVector<f64, N>,
    /// Filtered regressor `W`.
    pub w: SVector<f64, Q>,
    /// Torque regressor `Y`.
    pub regressor: SMatrix<f64, N, Q>,
    /// The guard acted.
    pub guarded: bool,
}

/// A command as it reaches the plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reply<const N: usize, const Q: usize> {
    /// The sample it answers.
    pub seq: u32,
    /// When it reaches the plant (s).
    pub arrival: f64,
    /// The torque.
    pub torque: SVector<f64, N>,
    /// Diagnostics, where the link carries them (the ideal link, every period).
    pub diagnostics: Option<Diagnostics<N, Q>>,
    /// Telemetry, where a serial link carried it this period: `S`, `e_f`, `Â`.
    pub telemetry: Option<Telemetry<N, Q>>,
    /// The command's status bits (`tsmc_proto::status`): `REJECTED` when the
    /// controller refused the measurement, `WATCHDOG`/`FAULT` when a fault is latched.
    pub status: u8,
}

impl<const N: usize, const Q: usize> Reply<N, Q> {
    /// Zero torque at `sample`'s instant, with `status` bits (a refused measurement,
    /// the drive's own timeout).
    pub fn zero_torque(sample: &Sample<N>, status: u8) -> Self {
        Reply {
            seq: sample.seq,
            arrival: sample.t,
            torque: SVector::zeros(),
            diagnostics: None,
            telemetry: None,
            status,
        }
    }
}

impl<const N: usize, const Q: usize> From<&tsmc_proto::Telemetry<N, Q>> for Telemetry<N, Q> {
    fn from(t: &tsmc_proto::Telemetry<N, Q>) -> Self {
        Telemetry {
            s: SVector::<f64, N>::from(t.s.map(f64::from)),
            e_f: f64::from(t.e_f),
            a_hat: SVector::<f64, Q>::from(t.a_hat.map(f64::from)),
        }
    }
}

/// The value at quantile `p` (0–1) of `sorted` (nearest rank), or `T::default()` when
/// empty.
pub fn quantile<T: Copy + Default>(sorted: &[T], p: f64) -> T {
    if sorted.is_empty() {
        return T::default();
    }
    let i = ((sorted.len() as f64 - 1.0) * p.clamp(0.0, 1.0)).round() as usize;
    sorted.get(i).copied().unwrap_or_default()
}

/// The median, 99th percentile (nearest rank, as [`quantile`]) and maximum of
/// `values`; zeros when empty.
pub fn p50_p99_max(values: &[f64]) -> (f64, f64, f64) {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    (
        quantile(&v, 0.5),
        quantile(&v, 0.99),
        v.last().copied().unwrap_or(0.0),
    )
}

/// The part of the diagnostics a serial link's telemetry frame carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Telemetry<const N: usize, const Q: usize> {
    /// Sliding variable.
    pub s: SVector<f64, N>,
    /// Filtered prediction error.
    pub e_f: f64,
    /// `Â`.
    pub a_hat: SVector<f64, Q>,
}

/// Bytes of a frame on the wire; empty when the message does not fit [`MAX_FRAME`].
pub fn frame_bytes<const N: usize, const Q: usize>(seq: u32, msg: &Message<N, Q>) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME];
    match encode(seq, msg, &mut buf) {
        Ok(n) => buf[..n].to_vec(),
        Err(_) => Vec::new(),
    }
}

/// The bytes of the opening `Hello`, or why it cannot be framed.
pub fn hello_bytes<const N: usize, const Q: usize>(hello: Hello<N, Q>) -> Result<Vec<u8>, Error> {
    let bytes = frame_bytes(0, &Message::Hello(hello));
    if bytes.is_empty() {
        return Err(Error::Link(format!(
            "the Hello for {N} joints and {Q} parameters does not fit a {MAX_FRAME}-byte frame"
        )));
    }
    Ok(bytes)
}

/// The path measurement → controller → torque, for an `N`-joint arm with `Q`
/// parameters.
pub trait Link<const N: usize, const Q: usize> {
    /// Sends `sample`; pushes onto `replies` every command that reaches the plant in
    /// `[sample.t, next_t)`, in order of arrival.
    fn exchange(
        &mut self,
        sample: &Sample<N>,
        next_t: f64,
        replies: &mut Vec<Reply<N, Q>>,
    ) -> Result<(), Error>;

    /// A short name for reports.
    fn name(&self) -> &'static str;

    /// Whether the link's times are the wall clock's (a port or a QEMU socket), not the
    /// simulation's (the recording's `clock`).
    fn wall_clock(&self) -> bool {
        false
    }

    /// Records every frame from now on (and the handshake made while the link was
    /// built) into `recorder`; `None`: no recording, the link stops keeping its
    /// handshake. The runner calls it once, before the first exchange.
    fn record(&mut self, recorder: Option<std::sync::Arc<record::Recorder>>);

    /// Link statistics for the report, where the link has any.
    fn stats(&self) -> Option<LinkStats> {
        None
    }

    /// Why the controller refused its last refused measurement, where the link can
    /// see it (the ideal link; a wire carries only the `REJECTED` bit).
    fn refusal(&self) -> Option<String> {
        None
    }
}

/// A sample time in whole microseconds, as the wire carries it ([`Micros`]). The
/// runner's times come from a validated scenario (start time ≤ 1e9 s, at most 1e10
/// integration substeps of ≤ 1 s), far inside [`Micros::MAX`]; a time outside it (only
/// a caller of its own could make one) is pinned to the nearest end, and callers that
/// take times from users check them with [`Micros::checked`] first.
pub fn time_us(t: f64) -> u64 {
    Micros::from_seconds(t).map_or(if t > 0.0 { Micros::MAX.get() } else { 0 }, Micros::get)
}

/// A control period in whole microseconds, as the `Hello` carries it. The scenario
/// refuses periods outside (0, 1 s], so [`Micros::period`] always has one; the
/// fallback of 1 µs is never taken.
pub fn period_us(period: f64) -> u32 {
    Micros::period(period).unwrap_or(1)
}
