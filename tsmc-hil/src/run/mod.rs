//! A run: the closed loop of plant, sensor, link and controller at a fixed control
//! period ([`run`]), set up once from a scenario and a [`Target`] ([`Experiment`]; the
//! firmware under QEMU in [`pil`]), with what it gives back: the trace ([`Row`],
//! [`Trace`]), the [`Summary`] (what `summary.json` holds), the metrics ([`metrics`])
//! and how it ended ([`Status`], [`Outcome`]). The analyses over runs have a module
//! each: [`convergence`], [`excitation`], [`replay`].

pub(crate) mod closed_loop;
pub mod convergence;
pub mod excitation;
pub(crate) mod experiment;
pub mod metrics;
pub mod pil;
mod progress;
pub mod replay;
pub(crate) mod status;
pub(crate) mod trace;

pub use closed_loop::{run, run_watched};
pub use experiment::{run_with, simulate, Experiment, LinkKind, Target};
pub use progress::{NoProgress, Progress};
pub use status::{clear_interrupt, request_interrupt, Outcome, Status, DIVERGENCE_BOUND};
pub use trace::Trace;

use std::time::Instant;

use serde::Serialize;

use crate::run::metrics::{Excitation, JointMetrics};
use crate::scenario::{ControllerSpec, Law, Precision};

/// The parameter vector as printed in the paper's (31), for comparison only (correction
/// 5: the run uses the one computed from the physical parameters).
pub const PRINTED_PARAMETERS: [f64; 7] = [2.00, 0.25, 0.38, 2.1, 0.33, 0.1, 0.1];

/// One row of `trace.csv`: time, then per joint the true positions and velocities,
/// desired positions and velocities, tracking error `Θ − Θd` (true state), torque
/// applied over the period after this sample, sliding variable (NaN where the link
/// carried no diagnostics); then `e_f` and the estimates `Â`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    joints: usize,
    values: Vec<f64>,
}

/// The per-joint column groups of a [`Row`], in order.
const GROUPS: [&str; 7] = ["q", "qd", "q_des", "qd_des", "e", "tau", "s"];

impl Row {
    /// The index of the first of the controller's columns (`tau1`; then `s`, `ef`, `a`
    /// follow), for an arm of `joints` joints: the columns an f32 controller computed,
    /// which the trace files write as `f32`.
    pub fn controller_from(joints: usize) -> usize {
        1 + 5 * joints
    }

    /// Column names of `trace.csv` for an arm of `joints` joints and `parameters`
    /// parameters: `t, q1…, qd1…, q_des1…, qd_des1…, e1…, tau1…, s1…, ef, a1…`.
    pub fn header(joints: usize, parameters: usize) -> Vec<String> {
        let mut h = vec!["t".to_owned()];
        for g in GROUPS {
            h.extend((1..=joints).map(|i| format!("{g}{i}")));
        }
        h.push("ef".to_owned());
        h.extend((1..=parameters).map(|i| format!("a{i}")));
        h
    }

    fn group(&self, k: usize) -> &[f64] {
        let start = 1 + k * self.joints;
        self.values.get(start..start + self.joints).unwrap_or(&[])
    }

    /// Time (s).
    pub fn t(&self) -> f64 {
        self.values.first().copied().unwrap_or(f64::NAN)
    }
    /// True positions.
    pub fn q(&self) -> &[f64] {
        self.group(0)
    }
    /// True velocities.
    pub fn qd(&self) -> &[f64] {
        self.group(1)
    }
    /// Desired positions.
    pub fn q_des(&self) -> &[f64] {
        self.group(2)
    }
    /// Desired velocities.
    pub fn qd_des(&self) -> &[f64] {
        self.group(3)
    }
    /// Tracking error `Θ − Θd` (true state).
    pub fn e(&self) -> &[f64] {
        self.group(4)
    }
    /// Torque applied over the period after this sample.
    pub fn tau(&self) -> &[f64] {
        self.group(5)
    }
    /// Sliding variable (NaN where the link carried no diagnostics).
    pub fn s(&self) -> &[f64] {
        self.group(6)
    }
    /// Filtered prediction error.
    pub fn ef(&self) -> f64 {
        self.values
            .get(1 + GROUPS.len() * self.joints)
            .copied()
            .unwrap_or(f64::NAN)
    }
    /// Estimates `Â`.
    pub fn a(&self) -> &[f64] {
        self.values
            .get(2 + GROUPS.len() * self.joints..)
            .unwrap_or(&[])
    }
    /// The row's values in [`Row::header`] order.
    pub fn values(&self) -> &[f64] {
        &self.values
    }
}

/// Everything `summary.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// How the run ended (`status`, `status_reason`, `status_time` in the JSON).
    #[serde(flatten)]
    pub outcome: Outcome,
    /// Scenario name.
    pub scenario: String,
    /// Control law.
    pub law: Law,
    /// Controller scalar type.
    pub precision: Precision,
    /// The link.
    pub link: String,
    /// Simulated time (s).
    pub duration: f64,
    /// Control period (s).
    pub period: f64,
    /// Control periods run.
    pub steps: usize,
    /// The true `A`, computed from the physical parameters (correction 5).
    pub true_parameters: Vec<f64>,
    /// `A` as printed in (31), not used (the two-link arm only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub printed_parameters: Option<[f64; 7]>,
    /// The parameters' names where the arm gives them (a URDF arm: `panda_link2.mcx`,
    /// …); empty for the others (`a1`, `a2`, …).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub parameter_names: Vec<String>,
    /// `Â(0)`.
    pub a_hat_initial: Vec<f64>,
    /// `Â` at the end.
    pub a_hat_final: Vec<f64>,
    /// Smallest value each estimate took over the run.
    pub a_hat_min: Vec<f64>,
    /// Largest value each estimate took over the run.
    pub a_hat_max: Vec<f64>,
    /// `‖Â(0) − A‖`.
    pub parameter_error_initial: f64,
    /// `‖Â(T) − A‖`.
    pub parameter_error_final: f64,
    /// Per joint.
    pub joints: Vec<JointMetrics>,
    /// Excitation.
    pub excitation: Excitation,
    /// `max |e_f|`.
    pub max_abs_prediction_error: f64,
    /// Samples with a non-finite value.
    pub non_finite_samples: usize,
    /// Measurements the controller refused (answered with zero torque).
    pub refused_steps: u64,
    /// The controller section of the scenario, as run.
    pub controller: ControllerSpec,
    /// Link statistics (serial links only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link_stats: Option<crate::link::LinkStats>,
    /// The MCAP recording (`--record`): its file and frame counts.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub recording: Option<Recording>,
    /// What the scenario allows but will not do as likely meant
    /// ([`crate::Scenario::warnings`]: a torque limit below what the reference needs).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// Wall time of the loop (s).
    pub wall_time_s: f64,
    /// Simulated seconds per wall second.
    pub realtime_factor: f64,
}

/// What a run recorded (`--record`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Recording {
    /// The MCAP file.
    pub path: String,
    /// `log_time`'s clock: `virtual` or `wall`.
    pub clock: String,
    /// Frames the node received.
    pub to_node: u64,
    /// Frames the node sent.
    pub to_host: u64,
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Decimated trace.
    pub rows: Vec<Row>,
    /// Summary.
    pub summary: Summary,
}

/// What a run reports to and takes from its caller while it runs: the progress bar
/// and an optional wall-clock limit. Every run also stops at an interrupt
/// ([`crate::run::status::request_interrupt`]).
#[derive(Clone)]
pub struct Watch<'a> {
    /// Ticked as the run goes.
    pub progress: &'a dyn Progress,
    /// Stop with [`Status::TimedOut`] when this instant passes.
    pub deadline: Option<Instant>,
    /// Where every trace row goes as it is made (a file, say); the run then keeps
    /// only a bounded copy in [`RunResult::rows`] (at most [`KEPT_ROWS`], evenly
    /// spaced, for the figures), so memory stays bounded for a run of any length.
    pub trace: Option<&'a dyn TraceSink>,
    /// Record every frame of the link into this MCAP file (`--record`; see
    /// [`crate::link::record`]); the summary's `recording` says what it holds.
    pub record: Option<&'a std::path::Path>,
}

/// Takes the trace rows of a run as they are made.
pub trait TraceSink: Sync {
    /// One row; an error ends the run (`link_failed` is not it: the run returns the
    /// error).
    fn row(&self, row: &Row) -> Result<(), String>;

    /// `true` if the run should still keep every row in [`RunResult::rows`] (a sink
    /// that mirrors the rows to a file as they are made, for a caller that needs them
    /// all afterwards, as the CLI's figures do); `false` (the default) keeps at most
    /// [`KEPT_ROWS`].
    fn keep_all_rows(&self) -> bool {
        false
    }
}

/// A sink whose run keeps every row as well ([`TraceSink::keep_all_rows`]): the rows
/// go to the inner sink as they are made and stay in memory.
pub struct Mirror<'a>(pub &'a dyn TraceSink);

impl TraceSink for Mirror<'_> {
    fn row(&self, row: &Row) -> Result<(), String> {
        self.0.row(row)
    }

    fn keep_all_rows(&self) -> bool {
        true
    }
}

/// The most rows a run keeps in memory when its trace is streamed to a
/// [`TraceSink`].
pub const KEPT_ROWS: usize = 200_000;

impl<'a> Watch<'a> {
    /// Progress only, no limit.
    pub fn new(progress: &'a dyn Progress) -> Self {
        Watch {
            progress,
            deadline: None,
            trace: None,
            record: None,
        }
    }
}
