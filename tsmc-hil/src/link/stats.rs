//! What crossed a serial link, for the report: the same counters whether the link is
//! emulated, a real port, or the firmware under QEMU.

use serde::Serialize;

/// What crossed the link, for the report.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct LinkStats {
    /// Frames sent host → node.
    pub frames_up: u64,
    /// Frames sent node → host.
    pub frames_down: u64,
    /// Bytes sent host → node.
    pub bytes_up: u64,
    /// Bytes sent node → host.
    pub bytes_down: u64,
    /// Frames the node rejected (CRC, COBS, length, kind, version).
    pub node_decode_errors: u64,
    /// Of which CRC mismatches.
    pub node_crc_errors: u64,
    /// Frames the host rejected.
    pub host_decode_errors: u64,
    /// Frames lost by injection.
    pub dropped: u64,
    /// Frames corrupted by injection.
    pub corrupted: u64,
    /// Corrupted frames that a decoder nevertheless accepted (must stay 0).
    pub corrupted_accepted: u64,
    /// Frames duplicated by injection.
    pub duplicated: u64,
    /// Frames delayed by injection.
    pub delayed: u64,
    /// Frames lost to the link cut.
    pub lost_in_outage: u64,
    /// Duplicate measurements the node dropped.
    pub node_duplicates: u64,
    /// Out-of-order measurements the node dropped.
    pub node_out_of_order: u64,
    /// Commands that arrived after their period's deadline.
    pub deadline_misses: u64,
    /// Of those, the ones applied on arrival (`late_policy = "apply"`).
    pub late_applied: u64,
    /// Periods that ended without a new command.
    pub periods_without_command: u64,
    /// Node watchdog trips.
    pub watchdog_trips: u64,
    /// Handshakes (the first included).
    pub handshakes: u64,
    /// Times the drive's own timeout set zero torque.
    pub drive_timeouts: u64,
    /// Measurement-to-command latency, median (s).
    pub latency_p50: f64,
    /// 99th percentile (s).
    pub latency_p99: f64,
    /// Maximum (s).
    pub latency_max: f64,
    /// Fraction of the run the up direction was transmitting.
    pub utilisation_up: f64,
    /// Fraction of the run the down direction was transmitting.
    pub utilisation_down: f64,
    /// The firmware's own time per controller step (processor in the loop only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub firmware_profile: Option<StepProfile>,
    /// Real-time pacing statistics (`--realtime` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub realtime: Option<crate::link::realtime::RealtimeStats>,
}

/// Time per controller step as the firmware measured it, in instructions.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct StepProfile {
    /// Steps measured.
    pub steps: usize,
    /// Minimum.
    pub min: f64,
    /// Median.
    pub median: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Maximum.
    pub max: f64,
    /// Mean. Each step's count is whole ticks, and where a step starts within a tick
    /// varies from step to step, so the mean resolves what the quantiles cannot: a
    /// change smaller than one tick (the median of one binary moved by a tick between
    /// runs).
    pub mean: f64,
    /// How the count was made.
    pub unit: &'static str,
    /// The firmware's stack high-water mark (bytes), by stack painting.
    pub stack_bytes: u32,
    /// The whole control period's work on the firmware, by part (from the Telemetry's
    /// `period`; each period reported by the next one's Telemetry).
    pub period: PeriodProfile,
}

/// The firmware's work per control period, by part, in instructions: from the first
/// byte of a measurement taken from the receiver (its receive interrupt included) to the
/// last byte of its replies handed to the transmitter.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PeriodProfile {
    /// Periods measured.
    pub periods: usize,
    /// Taking the bytes from the receiver, COBS, CRC, parsing.
    pub receive_decode: Spread,
    /// The reference trajectory at the measurement's time, and the conversions.
    pub reference: Spread,
    /// The controller step.
    pub step: Spread,
    /// Encoding the Command and Telemetry and handing them to the transmitter.
    pub encode_send: Spread,
    /// The four together, period by period.
    pub total: Spread,
    /// Periods whose work took longer than the control period (the firmware's count).
    pub overruns: u32,
}

/// Minimum, median, 99th percentile, maximum and mean of a count.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Spread {
    /// Minimum.
    pub min: f64,
    /// Median.
    pub median: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Maximum.
    pub max: f64,
    /// Mean.
    pub mean: f64,
}

impl Spread {
    /// The spread of `ticks`, each scaled by `factor` (instructions a tick); all zero
    /// (positive zero) for none.
    ///
    /// ```
    /// use tsmc_hil::link::Spread;
    /// let s = Spread::of(&[10, 20, 30], 2.0);
    /// assert_eq!((s.min, s.median, s.max, s.mean), (20.0, 40.0, 60.0, 40.0));
    /// let none = Spread::of(&[], 2.0);
    /// assert!(none.mean == 0.0 && none.mean.is_sign_positive());
    /// ```
    pub fn of(ticks: &[u32], factor: f64) -> Spread {
        let mut t = ticks.to_vec();
        t.sort_unstable();
        let q = |p: f64| f64::from(crate::link::quantile(&t, p)) * factor;
        Spread {
            min: f64::from(t.first().copied().unwrap_or(0)) * factor,
            median: q(0.5),
            p99: q(0.99),
            max: f64::from(t.last().copied().unwrap_or(0)) * factor,
            // a fold from +0: `sum` of no floats is -0.0, which printed "mean -0" for a
            // run that profiled no step
            mean: t.iter().fold(0.0, |a, &x| a + f64::from(x)) / t.len().max(1) as f64 * factor,
        }
    }
}
