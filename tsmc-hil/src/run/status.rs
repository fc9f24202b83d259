//! How a run ended: its status, the reason and the time, the exit code the CLI gives
//! it, and the process-wide interrupt flag (Ctrl-C) that runs and sweeps poll.

use std::sync::atomic::{AtomicBool, Ordering};

use serde::Serialize;

/// A run has lost the arm when any joint's tracking error exceeds this (rad): half a
/// turn off the reference, far outside any tracking a controller could still claim.
pub const DIVERGENCE_BOUND: f64 = std::f64::consts::PI;

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Ran to the end; the arm stayed within [`DIVERGENCE_BOUND`] and every step was
    /// taken.
    Ok,
    /// The arm was lost: a non-finite state or an error beyond [`DIVERGENCE_BOUND`].
    /// The run stopped there.
    Diverged,
    /// The controller refused one or more measurements (answered with zero torque);
    /// the run went on to the end.
    ControllerRefused,
    /// The link failed (a port closed, no answer in time); the run stopped there. Also
    /// a run that went to its end with more than half of its periods passing without a
    /// command reaching the arm (every command late and dropped, or lost): the
    /// controller was not in the loop.
    LinkFailed,
    /// Stopped by an interrupt (Ctrl-C, SIGTERM); the outputs hold what ran.
    Interrupted,
    /// Stopped at its wall-clock limit (a sweep's per-run limit).
    TimedOut,
}

impl Status {
    /// The name in `summary.json` and `sweep.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Diverged => "diverged",
            Status::ControllerRefused => "controller_refused",
            Status::LinkFailed => "link_failed",
            Status::Interrupted => "interrupted",
            Status::TimedOut => "timed_out",
        }
    }

    /// The CLI's exit code for a run that ended so: 0 ok, 3 diverged, 4 controller
    /// refused, 5 link failed, 6 timed out, 130 interrupted (1 is an error before the
    /// run, 2 a command-line usage error).
    pub fn exit_code(self) -> u8 {
        match self {
            Status::Ok => 0,
            Status::Diverged => 3,
            Status::ControllerRefused => 4,
            Status::LinkFailed => 5,
            Status::TimedOut => 6,
            Status::Interrupted => 130,
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A status with its reason and the simulated time at which it arose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    /// How the run ended.
    pub status: Status,
    /// Why, in words (`null` for `ok`).
    #[serde(rename = "status_reason")]
    pub reason: Option<String>,
    /// Simulated time (s) at which it arose (`null` for `ok`).
    #[serde(rename = "status_time")]
    pub time: Option<f64>,
}

impl Outcome {
    /// A run that ended well.
    pub fn ok() -> Self {
        Outcome {
            status: Status::Ok,
            reason: None,
            time: None,
        }
    }

    /// A run that ended with `status` at `time`, for `reason`.
    pub fn at(status: Status, time: f64, reason: impl Into<String>) -> Self {
        Outcome {
            status,
            reason: Some(reason.into()),
            time: Some(time),
        }
    }

    /// The first line the CLI prints for it (`None` for `ok`).
    pub fn headline(&self) -> Option<String> {
        if self.status == Status::Ok {
            return None;
        }
        Some(format!(
            "RUN {}: {} (at t = {:.3} s)",
            self.status.name().to_uppercase(),
            self.reason.as_deref().unwrap_or(""),
            self.time.unwrap_or(f64::NAN)
        ))
    }
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Asks every run and sweep of this process to stop at its next check (what the
/// CLI's Ctrl-C and SIGTERM handler calls).
pub fn request_interrupt() {
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Whether an interrupt was requested.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// Clears a request (for a library user that handled it and goes on).
pub fn clear_interrupt() {
    INTERRUPTED.store(false, Ordering::SeqCst);
}
