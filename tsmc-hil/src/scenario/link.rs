//! The scenario's `[link]` table: the serial link's baud rate, timing, faults and the
//! node's options (watchdog, telemetry, late commands), shared by the emulated link
//! (all of it), a real port and QEMU (the node's options).

use serde::{Deserialize, Serialize};

/// The link's configuration (the scenario's `[link]` table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LinkConfig {
    /// Baud rate (bit/s); 0: instantaneous.
    pub baud: u32,
    /// Bits on the wire a byte: 10 for 8N1.
    pub bits_per_byte: u32,
    /// One-way latency after the last bit (s).
    pub latency: f64,
    /// Extra one-way delay, uniform in `[0, jitter]` (s), seeded.
    pub jitter: f64,
    /// The node's compute time from measurement to command (s).
    pub compute: f64,
    /// Probability that a frame is lost.
    pub drop: f64,
    /// Probability that a frame has bytes corrupted.
    pub corrupt: f64,
    /// Probability that a frame is sent twice.
    pub duplicate: f64,
    /// Probability that a frame is held back by `delay_time`.
    pub delay: f64,
    /// How long a delayed frame is held back (s).
    pub delay_time: f64,
    /// Link cut: every byte in `[outage_start, outage_start + outage_length)` is lost.
    pub outage_start: f64,
    /// Length of the cut (s); 0: none.
    pub outage_length: f64,
    /// The node's watchdog, in periods.
    pub watchdog_periods: u16,
    /// The drive's own timeout: with no command for this many periods it applies zero
    /// torque (0: hold the last torque forever).
    pub drive_timeout_periods: u32,
    /// A telemetry frame every this many measurements.
    pub telemetry_every: u16,
    /// What the host does with a command that arrives after its period's deadline.
    pub late_policy: LatePolicy,
    /// When the node steps: on each measurement's arrival, or at its own periodic tick.
    pub node_step: NodeStep,
    /// Seed of the fault and jitter generator.
    pub seed: u64,
}

/// What becomes of a command that reaches the plant after the next sample instant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LatePolicy {
    /// Dropped and counted; the previous torque is held (the drive's timeout applies
    /// zero torque after `drive_timeout_periods` periods without a command). With a
    /// round trip longer than the period every command is dropped.
    #[default]
    Drop,
    /// Applied when it arrives, if it answers a newer measurement than the torque
    /// being held; still counted as a deadline miss. The loop then runs with one period
    /// more of delay instead of none at all.
    Apply,
}

/// When the node steps (the `Hello`'s sampled option, `docs/PROTOCOL.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NodeStep {
    /// Each measurement as it arrives, answered at once (event-triggered; lock step).
    #[default]
    Event,
    /// The newest measurement at the node's own control tick, once a period of its
    /// timer (time-triggered, as a motor controller's control interrupt): the command
    /// leaves at the tick after the measurement arrived, up to a period later.
    Timer,
}

impl Default for LinkConfig {
    fn default() -> Self {
        LinkConfig {
            baud: 921_600,
            bits_per_byte: 10,
            latency: 50e-6,
            jitter: 0.0,
            compute: 20e-6,
            drop: 0.0,
            corrupt: 0.0,
            duplicate: 0.0,
            delay: 0.0,
            delay_time: 2e-3,
            outage_start: 0.0,
            outage_length: 0.0,
            watchdog_periods: 10,
            drive_timeout_periods: 20,
            telemetry_every: 10,
            late_policy: LatePolicy::Drop,
            node_step: NodeStep::Event,
            seed: 1,
        }
    }
}
