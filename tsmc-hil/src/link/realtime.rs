//! Real-time pacing of a serial link (`--realtime`): the plant's period `k` starts at
//! `start + k·Ts` of wall time — an absolute deadline, so lateness does not accumulate —
//! reached by sleeping to within [`SPIN`] of it and spinning the rest; the measurement is
//! sent then, and the command awaited only until the period's end: the arm moves on
//! whether or not it came back, as on a rig. Every period is accounted for: its command
//! on time, or missed (with a late command of an earlier period counted apart); a
//! period the host itself began more than a period late is an overrun, never on time.

use std::time::{Duration, Instant};

use serde::Serialize;

/// How close to a deadline the wait stops sleeping and spins (a Linux sleep overshoots
/// by 50–100 µs; spinning the last stretch keeps the send within a few µs).
pub const SPIN: Duration = Duration::from_micros(200);

/// The real-time statistics of a run.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RealtimeStats {
    /// Periods run.
    pub periods: u64,
    /// Periods whose command arrived before the period's end.
    pub on_time: u64,
    /// Periods without their command by the period's end.
    pub missed: u64,
    /// Commands that arrived after their period (dropped, or with `late_policy =
    /// "apply"` applied on arrival: the link's `late_applied`).
    pub late_commands: u64,
    /// Periods the host began more than a period after their deadline (its own overrun:
    /// the plant fell behind real time there).
    pub host_overruns: u64,
    /// Whether the loop thread got a real-time scheduling priority (`SCHED_FIFO`).
    pub realtime_priority: bool,
    /// Why not, where it did not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub priority_note: Option<String>,
    /// Send lag after the period's deadline (s): p50, p99, max — the host's period
    /// jitter.
    pub send_lag_p50: f64,
    /// See `send_lag_p50`.
    pub send_lag_p99: f64,
    /// See `send_lag_p50`.
    pub send_lag_max: f64,
    /// Measurement-to-command latency of the on-time periods (s): p50, p99, max.
    pub latency_p50: f64,
    /// See `latency_p50`.
    pub latency_p99: f64,
    /// See `latency_p50`.
    pub latency_max: f64,
    /// Every period's send lag (s), for the figure (not in the JSON).
    #[serde(skip)]
    pub send_lags: Vec<f64>,
    /// Every on-time latency (s), for the figure (not in the JSON).
    #[serde(skip)]
    pub latencies: Vec<f64>,
}

/// The pacer of a real-time link.
#[derive(Debug)]
pub struct Pace {
    period: Duration,
    start: Option<(Instant, u32)>,
    stats: RealtimeStats,
}

impl Pace {
    /// A pacer for period `period` (s).
    pub fn new(period: f64) -> Pace {
        Pace {
            period: Duration::from_secs_f64(period),
            start: None,
            stats: RealtimeStats::default(),
        }
    }

    /// Waits for the deadline of period `seq` (the first call fixes the clock and asks
    /// for a real-time priority); returns the deadline and when the period ends.
    pub fn wait(&mut self, seq: u32) -> (Instant, Instant) {
        let (t0, seq0) = *self.start.get_or_insert_with(|| {
            let (ok, note) = realtime_priority();
            self.stats.realtime_priority = ok;
            self.stats.priority_note = note;
            (Instant::now(), seq)
        });
        let k = seq.wrapping_sub(seq0);
        let due = t0 + self.period * k;
        let now = Instant::now();
        self.stats.periods += 1;
        if now > due + self.period {
            self.stats.host_overruns += 1;
        } else {
            if due > now + SPIN {
                std::thread::sleep(due - now - SPIN);
            }
            while Instant::now() < due {
                std::hint::spin_loop();
            }
        }
        self.stats
            .send_lags
            .push(Instant::now().saturating_duration_since(due).as_secs_f64());
        (due, due + self.period)
    }

    /// The period (s).
    pub fn period(&self) -> f64 {
        self.period.as_secs_f64()
    }

    /// The period's command arrived `latency` after its deadline.
    pub fn on_time(&mut self, latency: f64) {
        self.stats.on_time += 1;
        self.stats.latencies.push(latency);
    }

    /// No command by the period's end.
    pub fn missed(&mut self) {
        self.stats.missed += 1;
    }

    /// A command of an earlier period arrived.
    pub fn late(&mut self) {
        self.stats.late_commands += 1;
    }

    /// The statistics, quantiles filled in.
    pub fn stats(&self) -> RealtimeStats {
        let mut s = self.stats.clone();
        (s.send_lag_p50, s.send_lag_p99, s.send_lag_max) = crate::link::p50_p99_max(&s.send_lags);
        (s.latency_p50, s.latency_p99, s.latency_max) = crate::link::p50_p99_max(&s.latencies);
        s
    }
}

/// Asks for `SCHED_FIFO` priority 50 on this thread: `(true, None)` when granted,
/// `(false, why)` otherwise (needs `CAP_SYS_NICE` or an `rtprio` limit on Linux).
fn realtime_priority() -> (bool, Option<String>) {
    #[cfg(target_os = "linux")]
    {
        use thread_priority::unix::{
            set_thread_priority_and_policy, thread_native_id, RealtimeThreadSchedulePolicy,
            ThreadSchedulePolicy,
        };
        use thread_priority::{ThreadPriority, ThreadPriorityValue};
        let priority = ThreadPriorityValue::try_from(50u8)
            .map(ThreadPriority::Crossplatform)
            .unwrap_or(ThreadPriority::Max);
        match set_thread_priority_and_policy(
            thread_native_id(),
            priority,
            ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
        ) {
            Ok(()) => (true, None),
            Err(e) => (
                false,
                Some(format!(
                    "no real-time priority (SCHED_FIFO refused: {e:?}); run with CAP_SYS_NICE \
                     or an rtprio limit for tighter periods"
                )),
            ),
        }
    }
    #[cfg(not(target_os = "linux"))]
    {
        (
            false,
            Some("real-time priority is only asked for on Linux".into()),
        )
    }
}
