//! Real transports: the same frames over a serial port or a pty.
//!
//! - [`SerialLink`]: the host side. It runs the plant in lock step with whatever answers
//!   on the port (a board, or `tsmc-hil node` on the other end of a pty): send the
//!   measurement, wait for the command with the same sequence number, apply it at the
//!   sample instant. Virtual time stops while it waits; the wall-clock round trip is
//!   reported as the latency.
//! - [`serve`]: the node side, the host's stand-in for the firmware: bytes in, node,
//!   bytes out, its watchdog ticked by the wall clock at the handshake's period.

use std::io::ErrorKind;
use std::time::{Duration, Instant};

use nalgebra::SVector;
use tsmc_core::{SumOfSines, TwoLink};
use tsmc_proto::node::SineReference;
use tsmc_proto::{
    status, Command, Decoder, Hello, Message, ModelGeometry, Node, Outbox, Trajectory,
};

use crate::link::port::Port;
use crate::link::record::Direction;
use crate::link::{frame_bytes, hello_bytes, LatePolicy, Link, Reply, Sample, Telemetry};
use crate::link::{LinkStats, PeriodProfile, Spread, StepProfile};
use crate::Error;

/// The baud rate of a serial port (`--port`) when none is given: 921,600, the
/// highest standard rate a USB–UART bridge and the STM32's USART both take.
pub const DEFAULT_BAUD: u32 = 921_600;

/// How long the handshake waits for an answer before sending its Hello again.
pub const HELLO_RETRY: Duration = Duration::from_millis(200);

/// Opens a serial port (or pty) by path: 8N1, no flow control, reads time out after
/// 10 ms. Built without `libudev`, so it needs no system library and cannot enumerate
/// ports, only open them by path.
pub fn open_port(path: &str, baud: u32) -> Result<Box<dyn serialport::SerialPort>, Error> {
    serialport::new(path, baud)
        .timeout(Duration::from_millis(10))
        .open()
        .map_err(|e| Error::Link(format!("{path}: {e}")))
}

/// The scenario's reference in the form a node evaluates, for
/// [`SerialLink::new`]: what the node then follows, bit for bit what the host's `f32`
/// runs compute ([`tsmc_proto::node::Reference`]).
pub fn trajectory_of<const N: usize>(
    scenario: &crate::scenario::Scenario,
) -> Result<Trajectory<N>, Error> {
    let sines = scenario.reference::<N>()?;
    let phased = tsmc_core::PhasedSines::from_sines(&sines).ok_or_else(|| Error::Input {
        field: "reference.omega".into(),
        message: format!(
            "a frequency above {} rad/s cannot be sent to a node (its phase increment a \
             microsecond would not fit the wire's 64 bits)",
            tsmc_core::MAX_OMEGA
        ),
    })?;
    Ok(Trajectory::of(&phased))
}

/// The host side of a real serial link.
pub struct SerialLink<P: Port, const N: usize = 2, const Q: usize = 7> {
    port: P,
    decoder: Decoder<N, Q>,
    timeout: Duration,
    stats: LinkStats,
    latencies: Vec<f64>,
    telemetry: Option<Telemetry<N, Q>>,
    started: Instant,
    step_ticks: Vec<u32>,
    period_ticks: Vec<[u32; 4]>,
    overruns: u32,
    stack_bytes: u32,
    ticks_to_instructions: Option<(f64, &'static str)>,
    hello: Hello<N, Q>,
    geometry: Option<ModelGeometry<N, Q>>,
    trajectory: Option<Trajectory<N>>,
    need_hello: bool,
    /// Every frame written and read, for a recording (wall-clock times).
    tap: crate::link::record::Tap,
    /// The bytes of the frame being read, for the recording.
    raw: Vec<u8>,
    /// The plant's time of the current period (the recording's `t`).
    now: f64,
    /// Real-time pacing (`--realtime`); `None`: lock step.
    pace: Option<crate::link::realtime::Pace>,
    /// Paced: what becomes of a command that arrives after its period.
    late_policy: LatePolicy,
    /// Paced: the sequence number of the last command applied.
    last_applied: Option<u32>,
    /// The link's name in reports and recordings (`serial`, or what is behind it).
    label: &'static str,
    /// Bytes read from the port and not yet decoded (a read takes what has arrived,
    /// a frame or more, and the decoder takes them one by one).
    rx: [u8; 256],
    /// `rx[rx_at..rx_len]` is still to decode.
    rx_at: usize,
    /// See `rx_at`.
    rx_len: usize,
}

impl<P: Port, const N: usize, const Q: usize> SerialLink<P, N, Q> {
    /// [`SerialLink::new`] for `scenario` on `arm`: the Hello of its `f32` controller
    /// with the link settings `link`, the geometry of the arm's model, the scenario's
    /// reference (what a board or the firmware under QEMU needs to run it).
    pub fn for_scenario<A: crate::scenario::arm::Arm<N, Q>>(
        port: P,
        scenario: &crate::scenario::Scenario,
        arm: &A,
        link: &crate::link::LinkConfig,
        timeout: Duration,
    ) -> Result<Self, Error> {
        use crate::scenario::arm::WireModel;
        let config = scenario.config::<f32, N, Q>()?;
        let hello = crate::link::emulated::hello_of(&config, scenario.period, link);
        let geometry = arm.model::<f32>().wire_geometry::<Q>();
        let trajectory = trajectory_of::<N>(scenario)?;
        Self::new(port, hello, geometry, Some(trajectory), timeout)
    }

    /// Handshakes over `port` and, given them, sends the arm's `geometry` (the
    /// controller's model's known constants, [`tsmc_proto::WireModel`]) and the
    /// reference `trajectory` (else the node uses the ones it was built with); `timeout`
    /// bounds every wait for an answer.
    pub fn new(
        port: P,
        hello: Hello<N, Q>,
        geometry: Option<ModelGeometry<N, Q>>,
        trajectory: Option<Trajectory<N>>,
        timeout: Duration,
    ) -> Result<Self, Error> {
        let mut link = SerialLink {
            port,
            decoder: Decoder::new(),
            timeout,
            stats: LinkStats::default(),
            latencies: Vec::new(),
            telemetry: None,
            started: Instant::now(),
            step_ticks: Vec::new(),
            period_ticks: Vec::new(),
            overruns: 0,
            stack_bytes: 0,
            ticks_to_instructions: None,
            hello,
            geometry,
            trajectory,
            need_hello: false,
            tap: crate::link::record::Tap::default(),
            raw: Vec::new(),
            now: 0.0,
            pace: None,
            late_policy: LatePolicy::Drop,
            last_applied: None,
            label: "serial",
            rx: [0; 256],
            rx_at: 0,
            rx_len: 0,
        };
        link.handshake()?;
        Ok(link)
    }

    /// Sends the `Hello` and waits for its answer, resending it every
    /// [`HELLO_RETRY`] until the link's timeout: a board that is still starting (its
    /// UART not yet enabled) drops what arrives meanwhile, as QEMU's STM32 USART does,
    /// and a node ignores the tail of a frame it saw only in part. Each resend is
    /// preceded by a lone `0x00`, which ends any partial frame at the node. A repeated
    /// Hello is harmless: the same Hello again restarts the same controller.
    ///
    /// Then, if the link has them, sends the geometry and the trajectory the same way:
    /// a node uses those of the session's last accepted Geometry and Trajectory frames,
    /// or the ones it was built with (every Hello starts a session).
    fn handshake(&mut self) -> Result<(), Error> {
        let hello = hello_bytes(self.hello)?;
        self.stats.handshakes += 1;
        self.exchange(&hello, "handshake")?;
        if let Some(g) = self.geometry {
            self.exchange(&frame_bytes(0, &g.message()), "geometry")?;
        }
        if let Some(t) = self.trajectory {
            let frame = frame_bytes(0, &Message::<N, Q>::Trajectory(t));
            if frame.is_empty() {
                return Err(Error::Link(format!(
                    "the trajectory for {N} joints does not fit a frame"
                )));
            }
            self.exchange(&frame, "trajectory")?;
        }
        Ok(())
    }

    /// Sends `frame` and waits for a HelloAck (or HelloReject), resending every
    /// [`HELLO_RETRY`] until the timeout.
    fn exchange(&mut self, frame: &[u8], what: &str) -> Result<(), Error> {
        let deadline = Instant::now() + self.timeout;
        self.send(frame)?;
        loop {
            let retry = (Instant::now() + HELLO_RETRY).min(deadline);
            match self.next_message(retry)? {
                Some(Message::HelloAck) => return Ok(()),
                Some(Message::HelloReject(r)) => {
                    return Err(Error::Link(format!(
                        "node refused the {what}: {:?}",
                        r.reason
                    )))
                }
                Some(_) => {}
                None if Instant::now() >= deadline => {
                    return Err(Error::Link(format!(
                        "no answer to the {what} within {:.1} s",
                        self.timeout.as_secs_f64()
                    )))
                }
                None => {
                    self.send(&[0])?;
                    self.send(frame)?;
                }
            }
        }
    }

    /// Paces the link to the wall clock, one period of `period` s a period (see
    /// [`crate::link::Pace`]): the measurement at the period's deadline, the command
    /// awaited until the period's end, the arm moving on without it. A command that
    /// arrives after its period is dropped, or with [`LatePolicy::Apply`] applied when it
    /// arrives if it answers a newer measurement than the torque held (what a drive does
    /// with a time-triggered node, whose command leaves at its tick, up to a period after
    /// the measurement).
    pub fn realtime(mut self, period: f64, late_policy: LatePolicy) -> Self {
        self.pace = Some(crate::link::realtime::Pace::new(period));
        self.late_policy = late_policy;
        self
    }

    /// The real-time statistics, when paced.
    pub fn realtime_stats(&self) -> Option<crate::link::realtime::RealtimeStats> {
        self.pace.as_ref().map(|p| p.stats())
    }

    /// Names the link `label` in the report and the recording (`serial` unless told:
    /// e.g. `qemu-f405` for the firmware under QEMU).
    pub fn labelled(mut self, label: &'static str) -> Self {
        self.label = label;
        self
    }

    /// Reports the node's `step_ticks` telemetry as a step profile, `factor`
    /// instructions a tick (the firmware under QEMU), `unit` saying how it was counted.
    pub fn with_step_profile(mut self, factor: f64, unit: &'static str) -> Self {
        self.ticks_to_instructions = Some((factor, unit));
        self
    }

    fn send(&mut self, bytes: &[u8]) -> Result<(), Error> {
        if bytes.len() > 1 {
            // (a lone delimiter before a resent Hello is not a frame)
            self.tap.frame(Direction::ToNode, self.now, bytes);
        }
        self.stats.frames_up += 1;
        self.stats.bytes_up += bytes.len() as u64;
        // a serial port bounds its writes by the same timeout as its reads: the link's
        // own, not what the last read was left with. No flush: on a tty it is
        // `tcdrain`, which blocks until the bytes have left the UART (2–3 ms a frame
        // seen on a pty), while `write` has already handed them to the driver
        self.port
            .wait_at_most(self.timeout)
            .and_then(|_| self.port.write_all(bytes))
            .map_err(|e| Error::Link(format!("write: {e}")))
    }

    /// The next decoded message (`None` at the deadline); counts bad frames.
    fn next_message(&mut self, deadline: Instant) -> Result<Option<Message<N, Q>>, Error> {
        Ok(self.next_frame(deadline)?.map(|(_, m)| m))
    }

    fn next_frame(&mut self, deadline: Instant) -> Result<Option<(u32, Message<N, Q>)>, Error> {
        loop {
            while self.rx_at < self.rx_len {
                let byte = self.rx[self.rx_at];
                self.rx_at += 1;
                self.stats.bytes_down += 1;
                if self.tap.wants() {
                    self.raw.push(byte);
                }
                let r = self.decoder.feed(byte);
                if r.is_some() && self.tap.wants() {
                    self.tap.frame(Direction::ToHost, self.now, &self.raw);
                    self.raw.clear();
                }
                match r {
                    Some(Ok((h, m))) => {
                        self.stats.frames_down += 1;
                        return Ok(Some((h.seq, m)));
                    }
                    Some(Err(_)) => self.stats.host_decode_errors += 1,
                    None => {}
                }
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            // the wait ends at the deadline, not at the port's own timeout
            self.port
                .wait_at_most(deadline - now)
                .map_err(|e| Error::Link(format!("read timeout: {e}")))?;
            match self.port.read(&mut self.rx) {
                Ok(0) => return Err(Error::Link("port closed".into())),
                Ok(n) => (self.rx_at, self.rx_len) = (0, n),
                Err(e) if e.kind() == ErrorKind::TimedOut || e.kind() == ErrorKind::WouldBlock => {}
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) => return Err(Error::Link(format!("read: {e}"))),
            }
        }
    }
}

impl<P: Port, const N: usize, const Q: usize> SerialLink<P, N, Q> {
    /// Command `c` (answering `seq`) reaches the arm at `arrival`.
    fn apply(&mut self, seq: u32, arrival: f64, c: &Command<N>, replies: &mut Vec<Reply<N, Q>>) {
        if c.status & status::WATCHDOG != 0 {
            self.stats.watchdog_trips += 1;
        }
        if c.status & (status::WATCHDOG | status::FAULT) != 0 {
            self.need_hello = true;
        }
        self.last_applied = Some(seq);
        replies.push(Reply {
            seq,
            arrival,
            torque: SVector::<f64, N>::from(c.torque.map(f64::from)),
            diagnostics: None,
            telemetry: self.telemetry.take(),
            status: c.status,
        });
    }

    /// A command that answers an earlier period's measurement, or completed after this
    /// period's end: a deadline miss; applied on arrival with [`LatePolicy::Apply`] if it
    /// answers a newer measurement than the torque held, else dropped.
    fn late_command(
        &mut self,
        seq: u32,
        due: Instant,
        sample: &Sample<N>,
        msg: Message<N, Q>,
        replies: &mut Vec<Reply<N, Q>>,
    ) {
        self.stats.deadline_misses += 1;
        if let Some(p) = self.pace.as_mut() {
            p.late();
        }
        let newer = self
            .last_applied
            .is_none_or(|last| tsmc_proto::node::seq_newer(seq, last));
        if let (Message::Command(c), LatePolicy::Apply, true) = (msg, self.late_policy, newer) {
            self.stats.late_applied += 1;
            // within this period at the latest: the plant integrates up to its end
            let arrival = sample.t + due.elapsed().as_secs_f64().min(self.period());
            self.apply(seq, arrival, &c, replies);
        }
    }

    /// The paced period (s); 0 in lock step.
    fn period(&self) -> f64 {
        self.pace.as_ref().map_or(0.0, |p| p.period())
    }
}

impl<P: Port, const N: usize, const Q: usize> Link<N, Q> for SerialLink<P, N, Q> {
    fn exchange(
        &mut self,
        sample: &Sample<N>,
        _next_t: f64,
        replies: &mut Vec<Reply<N, Q>>,
    ) -> Result<(), Error> {
        if self.need_hello {
            // the node latched a fault (watchdog or another): a new handshake clears it
            self.need_hello = false;
            self.handshake()?;
        }
        self.now = sample.t;
        let m = Message::<N, Q>::Measurement(sample.to_wire());
        let (due, deadline) = match self.pace.as_mut() {
            Some(p) => p.wait(sample.seq),
            None => (Instant::now(), Instant::now() + self.timeout),
        };
        let sent = Instant::now();
        self.send(&frame_bytes(sample.seq, &m))?;
        while let Some((seq, msg)) = self.next_frame(deadline)? {
            match msg {
                Message::Command(_) if self.pace.is_some() && Instant::now() > deadline => {
                    // paced: completed after its period's end (a read straddled the
                    // deadline): late, the period missed
                    self.late_command(seq, due, sample, msg, replies);
                    break;
                }
                Message::Command(c) if seq == sample.seq => {
                    let latency = sent.elapsed().as_secs_f64();
                    self.latencies.push(latency);
                    // paced: the command reaches the arm when it arrived
                    let arrival = match self.pace.as_mut() {
                        Some(p) => {
                            let since_due = due.elapsed().as_secs_f64();
                            p.on_time(latency);
                            sample.t + since_due
                        }
                        None => sample.t,
                    };
                    self.apply(seq, arrival, &c, replies);
                    return Ok(());
                }
                Message::Command(_) => self.late_command(seq, due, sample, msg, replies),
                Message::Fault(_) => self.need_hello = true,
                Message::Telemetry(t) => {
                    self.step_ticks.push(t.step_ticks);
                    // zeros until the node has ended a period (the first Telemetry)
                    if t.period != [0; 4] {
                        self.period_ticks.push(t.period);
                    }
                    self.overruns = t.overruns;
                    self.stack_bytes = self.stack_bytes.max(t.stack_bytes);
                    self.telemetry = Some(Telemetry::from(&t));
                }
                _ => {}
            }
        }
        // (a late command applied on arrival reached the arm: that period had one)
        if replies.is_empty() {
            self.stats.periods_without_command += 1;
        }
        if let Some(p) = self.pace.as_mut() {
            p.missed();
        }
        Ok(())
    }

    fn name(&self) -> &'static str {
        self.label
    }

    fn wall_clock(&self) -> bool {
        true
    }

    fn record(&mut self, recorder: Option<std::sync::Arc<crate::link::record::Recorder>>) {
        match recorder {
            Some(r) => self.tap.attach(r),
            None => self.tap.close(),
        }
    }

    fn stats(&self) -> Option<LinkStats> {
        let mut s = self.stats.clone();
        (s.latency_p50, s.latency_p99, s.latency_max) = crate::link::p50_p99_max(&self.latencies);
        // utilisation of the real wire is not observable from here (a pty has no baud):
        // reported as the share of wall time spent waiting for answers
        let wall = self.started.elapsed().as_secs_f64().max(1e-9);
        // (a fold from +0: `sum` of no floats is -0.0, "-0.0 %" for a run with no answer)
        s.utilisation_up = self.latencies.iter().fold(0.0, |a, &x| a + x) / wall;
        s.utilisation_down = s.utilisation_up;
        if let Some((f, unit)) = self.ticks_to_instructions {
            let step = Spread::of(&self.step_ticks, f);
            let part = |i: usize| -> Vec<u32> {
                self.period_ticks
                    .iter()
                    .map(|p| p.get(i).copied().unwrap_or(0))
                    .collect()
            };
            let total: Vec<u32> = self
                .period_ticks
                .iter()
                .map(|p| p.iter().fold(0u32, |a, &x| a.saturating_add(x)))
                .collect();
            s.firmware_profile = Some(StepProfile {
                steps: self.step_ticks.len(),
                min: step.min,
                median: step.median,
                p99: step.p99,
                max: step.max,
                mean: step.mean,
                unit,
                stack_bytes: self.stack_bytes,
                period: PeriodProfile {
                    periods: self.period_ticks.len(),
                    receive_decode: Spread::of(&part(0), f),
                    reference: Spread::of(&part(1), f),
                    step: Spread::of(&part(2), f),
                    encode_send: Spread::of(&part(3), f),
                    total: Spread::of(&total, f),
                    overruns: self.overruns,
                },
            });
        }
        s.realtime = self.realtime_stats();
        Some(s)
    }
}

/// The node's counters as a user reads them at the end of a session: frames and steps,
/// then only the counters that are not zero, by name
/// (`3015 frames, 2965 steps; 5 watchdog trips, 12 frames with a bad CRC`).
pub fn node_summary(s: &tsmc_proto::NodeStats) -> String {
    let mut out = format!("{} frames, {} steps", s.frames_ok, s.steps);
    let others = [
        (s.watchdog_trips, "watchdog trips"),
        (s.hello_rejected, "handshakes refused"),
        (s.rejected, "measurements the controller refused"),
        (s.duplicates, "duplicate measurements"),
        (s.out_of_order, "measurements out of order"),
        (s.gaps, "measurements missing in sequence"),
        (s.crc, "frames with a bad CRC"),
        (s.cobs, "frames with bad COBS"),
        (s.overlong, "frames too long"),
        (s.too_short, "frames too short"),
        (s.version, "frames of another protocol version"),
        (s.unknown_kind, "frames of an unknown kind"),
        (s.body, "frames with a bad body"),
        (s.unexpected, "frames the node does not take"),
        (s.tx_overflow, "answers that did not fit the outbox"),
        (s.stale_ticks, "ticks without a new measurement"),
        (s.overwritten, "measurements overwritten before their tick"),
    ];
    let said: Vec<String> = others
        .iter()
        .filter(|(n, _)| *n > 0)
        .map(|(n, what)| format!("{n} {what}"))
        .collect();
    if !said.is_empty() {
        out.push_str("; ");
        out.push_str(&said.join(", "));
    }
    out
}

/// How long the node server waits for the port to take its answer.
const WRITE_WAIT: Duration = Duration::from_secs(1);

/// Serves the controller node on `port` until the port closes or `max_idle` passes
/// without a byte; ticks the node's watchdog every handshake period of wall time.
/// Returns the node's counters.
pub fn serve<P: Port>(
    port: &mut P,
    reference: SumOfSines<f64, 2, 2>,
    g: f64,
    max_idle: Duration,
) -> Result<tsmc_proto::NodeStats, Error> {
    let mut node: Node<f32, TwoLink<f32>, _, 2, 7> =
        Node::new(TwoLink { g: g as f32 }, SineReference::new(reference));
    let mut buf = [0u8; 256];
    let mut last_byte = Instant::now();
    let mut next_tick: Option<Instant> = None;
    loop {
        let mut out = Outbox::new();
        // the wait ends at the next tick (or when the session would end idle): a fixed
        // poll interval would run the ticks in bursts of it
        let now = Instant::now();
        let idle_end = last_byte + max_idle;
        let until = next_tick.map_or(idle_end, |t| t.min(idle_end));
        port.wait_at_most(until.saturating_duration_since(now))
            .map_err(|e| Error::Link(format!("read timeout: {e}")))?;
        match port.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => {
                last_byte = Instant::now();
                node.receive(&buf[..n], &mut out);
            }
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
                ) => {}
            Err(_) => break, // EIO once the other end has closed a pty
        }
        if let Some(p) = node.period_us() {
            let period = Duration::from_micros(u64::from(p));
            let due = next_tick.get_or_insert_with(|| Instant::now() + period);
            while Instant::now() >= *due {
                node.tick(&mut out);
                *due += period;
            }
        }
        // (writes wait at most a second: a host that stopped reading ends the session;
        // no flush, as in `SerialLink::send`)
        if !out.is_empty()
            && port
                .wait_at_most(WRITE_WAIT)
                .and_then(|_| port.write_all(&out))
                .is_err()
        {
            break; // the other side stopped reading or closed the port: the session is over
        }
        if last_byte.elapsed() > max_idle {
            break;
        }
    }
    Ok(*node.stats())
}
