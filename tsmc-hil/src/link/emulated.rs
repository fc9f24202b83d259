//! The emulated serial link, in virtual time: a UART at a baud rate, latency and
//! jitter, the controller node (tsmc-proto, the firmware's code) at the far end, and
//! seeded faults.
//!
//! Timing of one frame: it starts when the UART is free (frames queue behind each
//! other), takes `bytes · bits_per_byte / baud`, and arrives `latency + U(0, jitter)`
//! after its last bit. The node answers `compute` after a measurement arrives. A command
//! that reaches the plant after the next sample instant has missed its deadline: it is
//! counted and dropped, and the previous torque is held. `baud = 0` means an
//! instantaneous wire (for the bit-exactness test against the ideal link).

use std::collections::VecDeque;

use nalgebra::SVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tsmc_core::{ArmModel, Config, Real, SumOfSines};
use tsmc_proto::node::SineReference;
use tsmc_proto::{status, Decoder, Hello, Measurement, Message, Node, Outbox, WireModel};

use crate::link::record::Direction;

use super::ideal::diagnostics_of;
use super::{
    frame_bytes, hello_bytes, period_us, LatePolicy, Link, LinkConfig, LinkStats, Reply, Sample,
    Telemetry,
};
use crate::Error;

/// A frame in flight.
#[derive(Debug, Clone)]
struct InFlight {
    arrival: f64,
    bytes: Vec<u8>,
    corrupted: bool,
}

/// One direction of the UART.
#[derive(Debug, Clone, Default)]
struct Wire {
    free_at: f64,
    busy: f64,
    queue: VecDeque<InFlight>,
}

/// The emulated link with the node at its far end.
pub struct EmulatedLink<T: Real, M, const N: usize, const Q: usize> {
    cfg: LinkConfig,
    period: f64,
    hello: Hello<N, Q>,
    node: Node<T, M, SineReference<N, 2>, N, Q>,
    rng: ChaCha8Rng,
    up: Wire,
    down: Wire,
    host_rx: Decoder<N, Q>,
    stats: LinkStats,
    /// Send time of the last 64 measurements, by `seq % 64` (a command older than that
    /// is long past its deadline).
    sent_at: [(u32, f64); 64],
    latencies: Vec<f64>,
    last_command_period: u64,
    period_index: u64,
    need_hello: bool,
    hello_seq: u32,
    end: f64,
    telemetry: Option<Telemetry<N, Q>>,
    inside: Option<(u32, crate::link::Diagnostics<N, Q>)>,
    /// The measurement whose command the plant holds.
    last_applied: Option<u32>,
    /// Session time of the first sample.
    start: Option<f64>,
    /// Frame buffers that have arrived, kept for the next frames (no allocation a
    /// frame once the wires are full).
    spare: Vec<Vec<u8>>,
    /// What the host's decoder made of the last bytes, reused.
    decoded: Vec<Result<(tsmc_proto::Header, Message<N, Q>), tsmc_proto::DecodeError>>,
    /// Every frame the node receives and sends, for a recording.
    tap: crate::link::record::Tap,
}

/// The `Hello` describing `config` for period `period`, with the node options of `cfg`
/// (watchdog, telemetry rate, and the sampled bit for `node_step = "timer"`).
pub fn hello_of<T: Real, const N: usize, const Q: usize>(
    config: &Config<T, N, Q>,
    period: f64,
    cfg: &LinkConfig,
) -> Hello<N, Q> {
    let mut h = tsmc_proto::node::hello_of(
        config,
        period_us(period),
        cfg.watchdog_periods,
        cfg.telemetry_every,
    );
    if cfg.node_step == crate::link::NodeStep::Timer {
        h.options |= tsmc_proto::options::SAMPLED;
    }
    h
}

/// A seeded coin with probability `p`; draws nothing when `p ≤ 0`, so a fault that is
/// off costs no random numbers.
fn chance(rng: &mut ChaCha8Rng, p: f64) -> bool {
    p > 0.0 && rng.random_bool(p.min(1.0))
}

/// The longest frames of a session, in bytes: a Measurement (its time a 6-byte varint,
/// 2⁴⁰ µs = 12.7 days, longer than any session needs), a Command and a Telemetry (its
/// counters at their longest), each with the longest sequence number.
fn longest_frames<const N: usize, const Q: usize>() -> (usize, usize, usize) {
    let bytes = |m: &Message<N, Q>| frame_bytes(u32::MAX, m).len();
    let measurement = bytes(&Message::Measurement(Measurement {
        time_us: 1 << 40,
        q: [0.0; N],
        qd: [0.0; N],
    }));
    let command = bytes(&Message::Command(tsmc_proto::Command {
        torque: [0.0; N],
        status: u8::MAX,
    }));
    let telemetry = bytes(&Message::Telemetry(tsmc_proto::Telemetry {
        s: [0.0; N],
        e_f: 0.0,
        a_hat: [0.0; Q],
        step_ticks: u32::MAX,
        stack_bytes: u32::MAX,
        period: [u32::MAX; 4],
        overruns: u32::MAX,
    }));
    (measurement, command, telemetry)
}

/// The least baud rate at which the wire carries one period's frames in each
/// direction within the period: up a Measurement, down a Command and, every
/// `telemetry_every` periods, a Telemetry (each at its longest); `bits_per_byte` bits a
/// byte. A link slower than this can never keep up — frames queue without bound —
/// whatever the latency; one faster may still be late (see
/// [`EmulatedLink::feasibility`]).
pub fn required_baud<const N: usize, const Q: usize>(cfg: &LinkConfig, period: f64) -> f64 {
    let (meas, cmd, telemetry) = longest_frames::<N, Q>();
    let down = cmd as f64
        + match cfg.telemetry_every {
            0 => 0.0,
            k => telemetry as f64 / f64::from(k),
        };
    (meas as f64).max(down) * f64::from(cfg.bits_per_byte) / period
}

/// Refuses a wire of `baud` (0: instantaneous) that cannot carry a period's frames
/// ([`required_baud`]), naming `field` (`link.baud` for the emulated link, `--baud`
/// for a real port paced in real time), the rate needed and why.
pub(crate) fn capacity<const N: usize, const Q: usize>(
    cfg: &LinkConfig,
    baud: u32,
    period: f64,
    field: &str,
) -> Result<(), Error> {
    let need = required_baud::<N, Q>(cfg, period);
    if baud == 0 || f64::from(baud) >= need {
        return Ok(());
    }
    Err(Error::Input {
        field: field.into(),
        message: format!(
            "{} given; a period of {} µs needs at least {} baud to carry its frames \
             ({N} joints: a Measurement up; a Command{} down; {} bits a byte): raise \
             {field} or the period{}",
            baud,
            crate::scenario::keys::number(period * 1e6),
            need.ceil() as u64,
            match cfg.telemetry_every {
                0 => String::new(),
                k => format!(" and a Telemetry every {k}"),
            },
            cfg.bits_per_byte,
            if cfg.telemetry_every > 0 {
                ", or link.telemetry_every"
            } else {
                ""
            }
        ),
    })
}

impl<T: Real, M: ArmModel<T, N, Q> + WireModel<N> + Clone, const N: usize, const Q: usize>
    EmulatedLink<T, M, N, Q>
{
    /// A link around a new node for `model`; the handshake is done before `t = 0`.
    pub fn new(
        model: M,
        config: &Config<T, N, Q>,
        reference: SumOfSines<f64, N, 2>,
        period: f64,
        duration: f64,
        cfg: LinkConfig,
    ) -> Result<Self, Error> {
        let hello = hello_of(config, period, &cfg);
        capacity::<N, Q>(&cfg, cfg.baud, period, "link.baud")?;
        let mut node = Node::new(model, SineReference::new(reference));
        // the emulation looks inside the node: each step's diagnostics ride along
        node.keep_outputs();
        let mut link = EmulatedLink {
            rng: ChaCha8Rng::seed_from_u64(cfg.seed),
            cfg,
            period,
            hello,
            node,
            up: Wire::default(),
            down: Wire::default(),
            host_rx: Decoder::new(),
            stats: LinkStats::default(),
            sent_at: [(u32::MAX, 0.0); 64],
            latencies: Vec::new(),
            last_command_period: 0,
            period_index: 0,
            need_hello: false,
            hello_seq: 0,
            end: duration,
            start: None,
            telemetry: None,
            inside: None,
            last_applied: None,
            spare: Vec::new(),
            decoded: Vec::with_capacity(2),
            tap: crate::link::record::Tap::default(),
        };
        let mut out = Outbox::new();
        let bytes = hello_bytes(hello)?;
        link.stats.frames_up += 1;
        link.stats.bytes_up += bytes.len() as u64;
        link.stats.handshakes += 1;
        link.node.receive(&bytes, &mut out);
        link.tap.frame(Direction::ToNode, 0.0, &bytes);
        for chunk in out.split_inclusive(|&b| b == 0) {
            link.tap.frame(Direction::ToHost, 0.0, chunk);
        }
        let mut acked = false;
        for r in out.iter().filter_map(|&b| link.host_rx.feed(b)) {
            match r {
                Ok((_, Message::HelloAck)) => acked = true,
                Ok((_, Message::HelloReject(why))) => {
                    return Err(Error::Link(format!(
                        "node refused the handshake: {:?}",
                        why.reason
                    )));
                }
                _ => {}
            }
        }
        if !acked {
            return Err(Error::Link("node did not acknowledge the handshake".into()));
        }
        Ok(link)
    }

    /// The node.
    pub fn node(&self) -> &Node<T, M, SineReference<N, 2>, N, Q> {
        &self.node
    }

    /// Why the configured period cannot fit the round trip, if it cannot: measurement
    /// and command frames at their largest (seq and time at their longest varints).
    /// The warning when a period's round trip does not fit it (the wire time of the
    /// measurement and the command, latency, jitter and compute): the commands will be
    /// late. (A period whose frames alone overfill the wire is refused before the link
    /// is made: [`required_baud`].)
    pub fn feasibility(&self) -> Option<String> {
        if self.cfg.baud == 0 {
            return None;
        }
        let (meas, cmd, _) = longest_frames::<N, Q>();
        let wire =
            |n: usize| n as f64 * f64::from(self.cfg.bits_per_byte) / f64::from(self.cfg.baud);
        let rtt =
            wire(meas) + wire(cmd) + 2.0 * (self.cfg.latency + self.cfg.jitter) + self.cfg.compute;
        (rtt > self.period).then(|| {
            format!(
                "warning: the round trip ({:.0} µs: {} + {} bytes at {} baud, 2 × {:.0} µs latency+jitter, {:.0} µs compute) exceeds the period ({:.0} µs); commands will miss their deadlines",
                rtt * 1e6,
                meas,
                cmd,
                self.cfg.baud,
                (self.cfg.latency + self.cfg.jitter) * 1e6,
                self.cfg.compute * 1e6,
                self.period * 1e6
            )
        })
    }

    fn in_outage(&self, t0: f64, t1: f64) -> bool {
        let (a, b) = (
            self.cfg.outage_start,
            self.cfg.outage_start + self.cfg.outage_length,
        );
        self.cfg.outage_length > 0.0 && t0 < b && t1 >= a
    }

    /// A buffer for a frame (an arrived one, cleared, when there is one).
    fn buffer(&mut self) -> Vec<u8> {
        let mut b = self.spare.pop().unwrap_or_default();
        b.clear();
        b
    }

    /// The bytes of `msg` as frame `seq`, in a reused buffer (empty if it cannot be
    /// encoded, as [`frame_bytes`]).
    fn frame(&mut self, seq: u32, msg: &Message<N, Q>) -> Vec<u8> {
        let mut b = self.buffer();
        b.resize(tsmc_proto::MAX_FRAME, 0);
        match tsmc_proto::encode(seq, msg, &mut b) {
            Ok(n) => b.truncate(n),
            Err(_) => b.clear(),
        }
        b
    }

    /// Puts a frame on a wire at `t`, with the faults; returns nothing (queued).
    fn transmit(&mut self, up: bool, t: f64, mut bytes: Vec<u8>) {
        if bytes.is_empty() {
            self.spare.push(bytes);
            return;
        }
        let copies = if chance(&mut self.rng, self.cfg.duplicate) {
            self.stats.duplicated += 1;
            2
        } else {
            1
        };
        for copy in 0..copies {
            let tx = if self.cfg.baud == 0 {
                0.0
            } else {
                bytes.len() as f64 * f64::from(self.cfg.bits_per_byte) / f64::from(self.cfg.baud)
            };
            let wire = if up { &mut self.up } else { &mut self.down };
            let start = t.max(wire.free_at);
            wire.free_at = start + tx;
            wire.busy += tx;
            let end = start + tx;
            if up {
                self.stats.frames_up += 1;
                self.stats.bytes_up += bytes.len() as u64;
            } else {
                self.stats.frames_down += 1;
                self.stats.bytes_down += bytes.len() as u64;
            }
            if self.in_outage(start, end) {
                self.stats.lost_in_outage += 1;
                continue;
            }
            if chance(&mut self.rng, self.cfg.drop) {
                self.stats.dropped += 1;
                continue;
            }
            // the last copy takes the frame's own buffer, a first of two a copy
            let mut b = if copy + 1 == copies {
                std::mem::take(&mut bytes)
            } else {
                let mut c = self.buffer();
                c.extend_from_slice(&bytes);
                c
            };
            let mut corrupted = false;
            if chance(&mut self.rng, self.cfg.corrupt) {
                self.stats.corrupted += 1;
                let original = b.clone(); // rare: only a corrupted frame pays for it
                let hits = self.rng.random_range(1..=3);
                for _ in 0..hits {
                    let i = self.rng.random_range(0..b.len());
                    b[i] ^= self.rng.random_range(1..=255u8);
                }
                // two hits on one byte can cancel: then the frame is intact
                corrupted = b != original;
            }
            let mut arrival = end + self.cfg.latency;
            if self.cfg.jitter > 0.0 {
                arrival += self.rng.random_range(0.0..self.cfg.jitter);
            }
            if chance(&mut self.rng, self.cfg.delay) {
                self.stats.delayed += 1;
                arrival += self.cfg.delay_time;
            }
            let wire = if up { &mut self.up } else { &mut self.down };
            // keep each direction in order of arrival (a delayed frame is overtaken)
            let pos = wire
                .queue
                .iter()
                .position(|f| f.arrival > arrival)
                .unwrap_or(wire.queue.len());
            wire.queue.insert(
                pos,
                InFlight {
                    arrival,
                    bytes: b,
                    corrupted,
                },
            );
        }
    }

    fn node_output(&mut self, t: f64, out: &Outbox) {
        // the node writes its frames back to back; split at delimiters
        for chunk in out.split_inclusive(|&b| b == 0) {
            self.tap.frame(Direction::ToHost, t, chunk);
            let mut b = self.buffer();
            b.extend_from_slice(chunk);
            self.transmit(false, t, b);
        }
    }

    /// Runs every event before `until`; commands for the current period go to
    /// `replies`.
    fn run_until(&mut self, until: f64, deadline_seq: u32, replies: &mut Vec<Reply<N, Q>>) {
        loop {
            let next_up = self.up.queue.front().map(|f| f.arrival);
            let next_down = self.down.queue.front().map(|f| f.arrival);
            let (is_up, at) = match (next_up, next_down) {
                (Some(u), Some(d)) if u <= d => (true, u),
                (Some(u), None) => (true, u),
                (_, Some(d)) => (false, d),
                (None, None) => return,
            };
            if at >= until {
                return;
            }
            if is_up {
                let Some(f) = self.up.queue.pop_front() else {
                    return;
                };
                let mut out = Outbox::new();
                let ok_before = self.node.stats().frames_ok;
                self.tap.frame(Direction::ToNode, at, &f.bytes);
                self.node.receive(&f.bytes, &mut out);
                if f.corrupted && self.node.stats().frames_ok > ok_before {
                    self.stats.corrupted_accepted += 1;
                }
                // the emulation may look inside the node: the full diagnostics of its
                // step ride along with the command (a real link has only telemetry)
                if let Some((seq, o)) = self.node.last_output() {
                    if let Some(ctl) = self.node.controller() {
                        self.inside = Some((*seq, diagnostics_of(o, &ctl.a_hat())));
                    }
                }
                self.node_output(at + self.cfg.compute, &out);
                self.spare.push(f.bytes);
            } else {
                let Some(f) = self.down.queue.pop_front() else {
                    return;
                };
                let accepted = self.host_receive(at, &f.bytes, deadline_seq, replies);
                if f.corrupted && accepted > 0 {
                    // a corrupted frame the host's decoder took for a good one
                    self.stats.corrupted_accepted += 1;
                }
                self.spare.push(f.bytes);
            }
        }
    }

    /// Decodes what reached the host; returns how many frames were accepted.
    fn host_receive(
        &mut self,
        at: f64,
        bytes: &[u8],
        current: u32,
        replies: &mut Vec<Reply<N, Q>>,
    ) -> usize {
        let mut decoded = std::mem::take(&mut self.decoded);
        decoded.clear();
        self.host_rx.feed_slice(bytes, |r| decoded.push(r));
        let accepted = decoded.iter().filter(|r| r.is_ok()).count();
        for r in decoded.drain(..) {
            match r {
                Err(_) => self.stats.host_decode_errors += 1,
                Ok((h, Message::Command(c))) => {
                    if c.status & (status::WATCHDOG | status::FAULT) != 0 {
                        self.need_hello = true;
                    }
                    let newer = self
                        .last_applied
                        .is_none_or(|last| tsmc_proto::node::seq_newer(h.seq, last));
                    if h.seq != current {
                        // an answer to an earlier period's measurement: too late
                        self.stats.deadline_misses += 1;
                        if !(self.cfg.late_policy == LatePolicy::Apply && newer) {
                            continue;
                        }
                        self.stats.late_applied += 1;
                    }
                    self.last_applied = Some(h.seq);
                    if let Some((seq, t0)) = self.sent_at.get((h.seq % 64) as usize).copied() {
                        if seq == h.seq {
                            self.latencies.push(at - t0);
                        }
                    }
                    self.last_command_period = self.period_index;
                    let diagnostics = match self.inside {
                        Some((seq, d)) if seq == h.seq && c.status & status::WATCHDOG == 0 => {
                            Some(d)
                        }
                        _ => None,
                    };
                    replies.push(Reply {
                        seq: h.seq,
                        arrival: at,
                        torque: SVector::<f64, N>::from(c.torque.map(f64::from)),
                        diagnostics,
                        telemetry: self.telemetry.take(),
                        status: c.status,
                    });
                }
                Ok((_, Message::Telemetry(t))) => {
                    let tel = Telemetry::from(&t);
                    // it follows its command and may arrive a period later: hand it on
                    // with the next command that reaches the plant
                    self.telemetry = Some(tel);
                }
                Ok((_, Message::HelloAck)) => self.need_hello = false,
                Ok((_, Message::Fault(_))) => self.need_hello = true,
                Ok(_) => {}
            }
        }
        self.decoded = decoded;
        accepted
    }

    fn finish_stats(&mut self) {
        self.stats.watchdog_trips = u64::from(self.node.stats().watchdog_trips);
        self.stats.node_decode_errors = u64::from(self.node.stats().decode_errors());
        self.stats.node_crc_errors = u64::from(self.node.stats().crc);
        self.stats.node_duplicates = u64::from(self.node.stats().duplicates);
        self.stats.node_out_of_order = u64::from(self.node.stats().out_of_order);
        (
            self.stats.latency_p50,
            self.stats.latency_p99,
            self.stats.latency_max,
        ) = crate::link::p50_p99_max(&self.latencies);
        let span = self.end.max(1e-9);
        self.stats.utilisation_up = self.up.busy / span;
        self.stats.utilisation_down = self.down.busy / span;
    }
}

impl<T: Real, M: ArmModel<T, N, Q> + WireModel<N> + Clone, const N: usize, const Q: usize>
    Link<N, Q> for EmulatedLink<T, M, N, Q>
{
    fn exchange(
        &mut self,
        sample: &Sample<N>,
        next_t: f64,
        replies: &mut Vec<Reply<N, Q>>,
    ) -> Result<(), Error> {
        self.period_index = u64::from(sample.seq) + 1;
        // the node's timer fires at the period's start
        let mut out = Outbox::new();
        self.tap.frame(Direction::Tick, sample.t, &[]);
        self.node.tick(&mut out);
        self.node_output(sample.t, &out);
        if self.need_hello {
            self.hello_seq = self.hello_seq.wrapping_add(1);
            self.stats.handshakes += 1;
            let bytes = self.frame(self.hello_seq, &Message::Hello(self.hello));
            self.transmit(true, sample.t, bytes);
            self.need_hello = false;
        }
        let m = Message::<N, Q>::Measurement(sample.to_wire());
        if let Some(slot) = self.sent_at.get_mut((sample.seq % 64) as usize) {
            *slot = (sample.seq, sample.t);
        }
        let bytes = self.frame(sample.seq, &m);
        self.transmit(true, sample.t, bytes);
        self.run_until(next_t, sample.seq, replies);
        if replies.is_empty() {
            self.stats.periods_without_command += 1;
            let idle = self.period_index - self.last_command_period;
            if self.cfg.drive_timeout_periods > 0
                && idle == u64::from(self.cfg.drive_timeout_periods)
            {
                // the drive's own watchdog: zero torque until a command arrives
                self.stats.drive_timeouts += 1;
                replies.push(Reply::zero_torque(sample, 0));
            }
        }
        // `end` is the run's duration, counted from its first sample (a session may
        // start at any clock time: `start_time`)
        let start = *self.start.get_or_insert(sample.t);
        if next_t >= start + self.end - 0.5 * self.period {
            self.finish_stats();
        }
        Ok(())
    }

    fn name(&self) -> &'static str {
        "emulated-uart"
    }

    fn record(&mut self, recorder: Option<std::sync::Arc<crate::link::record::Recorder>>) {
        match recorder {
            Some(r) => self.tap.attach(r),
            None => self.tap.close(),
        }
    }

    fn stats(&self) -> Option<LinkStats> {
        Some(self.stats.clone())
    }
}
