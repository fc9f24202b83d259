//! The closed loop: plant, sensor, link, controller, at a fixed control period.

use std::time::Instant;

use indicatif::ProgressBar;
use nalgebra::SVector;
use serde::Serialize;
use tsmc_core::Real;
use tsmc_plant::Plant;

use crate::arm::{Arm, Visit};
use crate::link::{IdealLink, Link, LinkError, Reply, Sample};
use crate::metrics::{parameter_error, Excitation, JointMetrics, Metrics};
use crate::scenario::{ArmSpec, ControllerSpec, Law, Precision, Scenario};
use crate::status::{Outcome, Status, DIVERGENCE_BOUND};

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
    pub link_stats: Option<crate::emulated::LinkStats>,
    /// Wall time of the loop (s).
    pub wall_time_s: f64,
    /// Simulated seconds per wall second.
    pub realtime_factor: f64,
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
/// ([`crate::status::request_interrupt`]).
#[derive(Clone)]
pub struct Watch<'a> {
    /// Ticked as the run goes.
    pub progress: &'a ProgressBar,
    /// Stop with [`Status::TimedOut`] when this instant passes.
    pub deadline: Option<Instant>,
    /// Where every trace row goes as it is made (a file, say); the run then keeps
    /// only a bounded copy in [`RunResult::rows`] (at most [`KEPT_ROWS`], evenly
    /// spaced, for the figures), so memory stays bounded for a run of any length.
    pub trace: Option<&'a dyn TraceSink>,
}

/// Takes the trace rows of a run as they are made.
pub trait TraceSink: Sync {
    /// One row; an error ends the run (`link_failed` is not it: the run returns the
    /// error).
    fn row(&self, row: &Row) -> Result<(), String>;
}

/// The most rows a run keeps in memory when its trace is streamed to a
/// [`TraceSink`].
pub const KEPT_ROWS: usize = 200_000;

impl<'a> Watch<'a> {
    /// Progress only, no limit.
    pub fn new(progress: &'a ProgressBar) -> Self {
        Watch {
            progress,
            deadline: None,
            trace: None,
        }
    }
}

/// Periods between two looks at the interrupt flag and the deadline.
const CHECK_EVERY: usize = 256;

/// Runs `scenario` on `arm` (`N` joints, `Q` parameters) through `link`, ticking
/// `progress` as it goes.
///
/// A run that loses the arm (a non-finite state, or an error beyond
/// [`DIVERGENCE_BOUND`]), whose link fails, that is interrupted or that passes its
/// deadline stops there and returns what it has, with the [`Outcome`] saying which
/// and when; one in which the controller refused measurements runs on (zero torque
/// for each) and says so. `Err` is kept for what stops a run before it starts.
pub fn run<A: Arm<N, Q>, const N: usize, const Q: usize>(
    scenario: &Scenario,
    arm: A,
    link: &mut dyn Link<N, Q>,
    progress: &ProgressBar,
) -> Result<RunResult, LinkError> {
    run_watched(scenario, arm, link, &Watch::new(progress))
}

/// [`run`] with a [`Watch`].
pub fn run_watched<A: Arm<N, Q>, const N: usize, const Q: usize>(
    scenario: &Scenario,
    arm: A,
    link: &mut dyn Link<N, Q>,
    watch: &Watch<'_>,
) -> Result<RunResult, LinkError> {
    let progress = watch.progress;
    let start = Instant::now();
    let steps = scenario.steps();
    let period = scenario.period;
    let start_time = scenario.start_time;
    let reference = scenario.reference::<N>()?;
    let a_true = arm.parameters();
    let mut plant: Plant<A, N> = Plant::new(scenario.plant_config(arm)?);
    let rho = scenario.controller.rho.vector::<N>("controller.rho")?;
    let mut metrics = Metrics::<N, Q>::new(period, rho);
    let all_rows = steps / scenario.decimate as usize + 1;
    // streamed: keep every `keep`-th row for the figures; in memory: all, if they fit
    let keep = match watch.trace {
        Some(_) => all_rows.div_ceil(KEPT_ROWS).max(1),
        None => {
            crate::validate::trace_fits(scenario)?;
            1
        }
    };
    let mut rows = Vec::with_capacity(all_rows.min(KEPT_ROWS.max(all_rows / keep + 1)));
    let mut made = 0usize;
    let mut replies: Vec<Reply<N, Q>> = Vec::with_capacity(4);
    let a_hat0 = scenario.config::<f64, N, Q>()?.a_hat0;
    let mut a_hat = a_hat0;
    let (mut a_min, mut a_max) = (a_hat, a_hat);
    let mut s = SVector::<f64, N>::repeat(f64::NAN);
    let mut ef = f64::NAN;
    let tick = (steps / 200).max(1);
    progress.set_length(steps as u64);
    let mut outcome = Outcome::ok();
    let mut refused: u64 = 0;
    let mut first_refusal: Option<(f64, String)> = None;
    let mut ran = 0;
    for k in 0..steps {
        // the session clock (what the wire, the reference and the trace see) starts at
        // `start_time`; the plant and the metrics' windows count from the run's start
        let t_run = k as f64 * period;
        let t = start_time + t_run;
        let next_t = start_time + (k + 1) as f64 * period;
        if k % CHECK_EVERY == 0 {
            if crate::status::interrupted() {
                outcome = Outcome::at(Status::Interrupted, t, "interrupted (Ctrl-C or SIGTERM)");
                break;
            }
            if watch.deadline.is_some_and(|d| Instant::now() >= d) {
                outcome = Outcome::at(
                    Status::TimedOut,
                    t,
                    format!(
                        "wall-clock limit reached after {:.1} s",
                        start.elapsed().as_secs_f64()
                    ),
                );
                break;
            }
        }
        let (q, qd) = plant.measure();
        let sample = Sample {
            // the wire's seq is the period index modulo 2³² (the node compares it as a
            // serial number, so it may wrap)
            seq: k as u32,
            t,
            q,
            qd,
        };
        replies.clear();
        if let Err(e) = link.exchange(&sample, next_t, &mut replies) {
            outcome = Outcome::at(Status::LinkFailed, t, e.to_string());
            break;
        }
        ran = k + 1;
        let truth = plant.state();
        let r = reference.evaluate(t);
        let e = truth.q - r.q;
        for reply in &replies {
            if reply.status & tsmc_proto::status::REJECTED != 0 {
                refused += 1;
                if first_refusal.is_none() {
                    let why = link
                        .refusal()
                        .unwrap_or_else(|| "the node answered REJECTED".to_owned());
                    first_refusal = Some((t, why));
                }
            }
        }
        let mut required = None;
        let mut diagnostics = None;
        for reply in &replies {
            if let Some(d) = &reply.diagnostics {
                if reply.seq == sample.seq {
                    let qd_r = qd - d.s;
                    required = Some(plant.required_torque(&qd_r, &d.qdd_r));
                    diagnostics = Some(*d);
                }
                a_hat = d.a_hat;
                s = d.s;
                ef = d.e_f;
            }
            if let Some(t) = &reply.telemetry {
                a_hat = t.a_hat;
                s = t.s;
                ef = t.e_f;
                if reply.diagnostics.is_none() {
                    metrics.observe_prediction_error(t.e_f);
                }
            }
        }
        a_min = a_min.inf(&a_hat);
        a_max = a_max.sup(&a_hat);
        // the torque this sample's reply sets (the held one if none arrived)
        let tau = replies.last().map_or(plant.torque(), |r| r.torque);
        metrics.observe(t_run, &e, &tau, diagnostics.as_ref(), required.as_ref());
        if k % scenario.decimate as usize == 0 {
            let mut values = Vec::with_capacity(2 + 7 * N + Q);
            values.push(t);
            for v in [&truth.q, &truth.qd, &r.q, &r.qd, &e, &tau, &s] {
                values.extend(v.iter());
            }
            values.push(ef);
            values.extend(a_hat.iter());
            let row = Row { joints: N, values };
            if let Some(sink) = watch.trace {
                sink.row(&row).map_err(LinkError)?;
            }
            if made % keep == 0 {
                rows.push(row);
            }
            made += 1;
        }
        let lost = truth
            .q
            .iter()
            .chain(truth.qd.iter())
            .any(|x| !x.is_finite())
            || e.iter().any(|x| x.is_nan() || x.abs() > DIVERGENCE_BOUND);
        if lost {
            let worst = e.iter().map(|x| x.abs()).fold(0.0, f64::max);
            outcome = Outcome::at(
                Status::Diverged,
                t,
                if e.iter().all(|x| x.is_finite()) && truth.qd.iter().all(|x| x.is_finite()) {
                    format!("the arm was lost: |e| = {worst:.3e} rad > π")
                } else {
                    "the arm was lost: the state is not finite".to_owned()
                },
            );
            break;
        }
        // Apply each command at the instant it arrives, then run to the next sample.
        for reply in &replies {
            plant.advance_to(reply.arrival.min(next_t) - start_time);
            plant.set_torque(reply.torque);
        }
        plant.advance_to(next_t - start_time);
        if k % tick == 0 {
            progress.set_position(k as u64);
        }
    }
    if outcome.status == Status::Ok {
        if let Some((t, why)) = first_refusal {
            outcome = Outcome::at(
                Status::ControllerRefused,
                t,
                format!("the controller refused {refused} measurement(s), the first: {why}"),
            );
        }
    }
    let steps = ran;
    progress.set_position(steps as u64);
    let wall = start.elapsed().as_secs_f64();
    let as_vec = |v: &SVector<f64, Q>| v.iter().copied().collect::<Vec<f64>>();
    let summary = Summary {
        outcome,
        refused_steps: refused,
        scenario: scenario.name.clone(),
        law: scenario.controller.law,
        precision: scenario.precision,
        link: link.name().to_owned(),
        duration: steps as f64 * period,
        period,
        steps,
        true_parameters: as_vec(&a_true),
        printed_parameters: matches!(scenario.arm, ArmSpec::TwoLink(_))
            .then_some(PRINTED_PARAMETERS),
        a_hat_initial: as_vec(&a_hat0),
        a_hat_final: as_vec(&a_hat),
        a_hat_min: as_vec(&a_min),
        a_hat_max: as_vec(&a_max),
        parameter_error_initial: parameter_error(&a_hat0, &a_true),
        parameter_error_final: parameter_error(&a_hat, &a_true),
        joints: metrics.joints(),
        excitation: metrics.excitation(),
        max_abs_prediction_error: metrics.max_abs_ef(),
        non_finite_samples: metrics.non_finite(),
        controller: scenario.controller.clone(),
        link_stats: link.stats(),
        wall_time_s: wall,
        realtime_factor: steps as f64 * period / wall.max(1e-9),
    };
    Ok(RunResult { rows, summary })
}

/// Which path the runner uses between sensor and controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LinkKind {
    /// The controller stepped in place: no delay, no loss.
    Ideal,
    /// The controller node behind the emulated UART of the scenario's `[link]`.
    Uart,
    /// A real serial port or pty (`--port`), in lock step.
    Serial,
}

/// Runs `scenario` through `kind` of link in its configured precision; returns the run
/// and the link's feasibility warning, if any.
pub fn run_with(
    scenario: &Scenario,
    kind: LinkKind,
    progress: &ProgressBar,
) -> Result<(RunResult, Option<String>), LinkError> {
    run_watched_with(scenario, kind, &Watch::new(progress))
}

/// [`run_with`] with a [`Watch`].
pub fn run_watched_with(
    scenario: &Scenario,
    kind: LinkKind,
    watch: &Watch<'_>,
) -> Result<(RunResult, Option<String>), LinkError> {
    struct Go<'a>(LinkKind, &'a Watch<'a>);
    impl Visit for Go<'_> {
        type Out = Result<(RunResult, Option<String>), LinkError>;
        fn visit<A: Arm<N, Q>, const N: usize, const Q: usize>(
            self,
            s: &Scenario,
            arm: A,
        ) -> Self::Out {
            match s.precision {
                Precision::F32 => run_on::<f32, A, N, Q>(s, arm, self.0, self.1),
                Precision::F64 => run_on::<f64, A, N, Q>(s, arm, self.0, self.1),
            }
        }
    }
    crate::arm::visit(scenario, Go(kind, watch))?
}

/// Runs `scenario` on `arm` through `kind` of link, the controller in `T`.
fn run_on<T: Real, A: Arm<N, Q>, const N: usize, const Q: usize>(
    scenario: &Scenario,
    arm: A,
    kind: LinkKind,
    watch: &Watch<'_>,
) -> Result<(RunResult, Option<String>), LinkError> {
    use crate::emulated::EmulatedLink;
    let config = scenario.config::<T, N, Q>()?;
    let reference = scenario.reference::<N>()?;
    let model = arm.model::<T>();
    match kind {
        LinkKind::Ideal => {
            let mut l = IdealLink::new(model, config, reference, scenario.period)?;
            Ok((run_watched(scenario, arm, &mut l, watch)?, None))
        }
        LinkKind::Serial => Err(LinkError(
            "the serial link needs a port: use --port PATH".into(),
        )),
        LinkKind::Uart => {
            let (p, d, lc) = (scenario.period, scenario.duration, scenario.link.clone());
            let mut l = EmulatedLink::new(model, &config, reference, p, d, lc)?;
            let warn = l.feasibility();
            Ok((run_watched(scenario, arm, &mut l, watch)?, warn))
        }
    }
}

/// Why the scenario's emulated link cannot carry a round trip in one period, if it
/// cannot (see [`crate::emulated::EmulatedLink::feasibility`]).
pub fn feasibility(scenario: &Scenario) -> Result<Option<String>, LinkError> {
    struct Probe;
    impl Visit for Probe {
        type Out = Result<Option<String>, LinkError>;
        fn visit<A: Arm<N, Q>, const N: usize, const Q: usize>(
            self,
            s: &Scenario,
            arm: A,
        ) -> Self::Out {
            let link = crate::emulated::EmulatedLink::new(
                arm.model::<f32>(),
                &s.config::<f32, N, Q>()?,
                s.reference::<N>()?,
                s.period,
                s.duration,
                s.link.clone(),
            )?;
            Ok(link.feasibility())
        }
    }
    crate::arm::visit(scenario, Probe)?
}

/// Runs `scenario` through the ideal link in its configured precision.
pub fn run_ideal(scenario: &Scenario, progress: &ProgressBar) -> Result<RunResult, LinkError> {
    run_with(scenario, LinkKind::Ideal, progress).map(|(r, _)| r)
}
