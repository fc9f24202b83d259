//! The closed loop: plant, sensor, link, controller, at a fixed control period.

use std::time::Instant;

use indicatif::ProgressBar;
use nalgebra::{SVector, Vector2};
use serde::Serialize;
use tsmc_plant::{Plant, TwoLinkArm};

use crate::link::{IdealLink, Link, LinkError, Reply, Sample};
use crate::metrics::{parameter_error, Excitation, JointMetrics, Metrics};
use crate::scenario::{ControllerSpec, Law, Precision, Scenario};

/// The parameter vector as printed in the paper's (31), for comparison only (correction
/// 5: the run uses the one computed from the physical parameters).
pub const PRINTED_PARAMETERS: [f64; 7] = [2.00, 0.25, 0.38, 2.1, 0.33, 0.1, 0.1];

/// One row of `trace.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Time (s).
    pub t: f64,
    /// True positions.
    pub q: [f64; 2],
    /// True velocities.
    pub qd: [f64; 2],
    /// Desired positions.
    pub q_des: [f64; 2],
    /// Desired velocities.
    pub qd_des: [f64; 2],
    /// Tracking error `Θ − Θd` (true state).
    pub e: [f64; 2],
    /// Torque applied over the period after this sample.
    pub tau: [f64; 2],
    /// Sliding variable (NaN where the link carried no diagnostics).
    pub s: [f64; 2],
    /// Filtered prediction error.
    pub ef: f64,
    /// Estimates `Â`.
    pub a: [f64; 7],
}

impl Row {
    /// Column names of `trace.csv`.
    pub const HEADER: [&'static str; 23] = [
        "t", "q1", "q2", "qd1", "qd2", "q_des1", "q_des2", "qd_des1", "qd_des2", "e1", "e2",
        "tau1", "tau2", "s1", "s2", "ef", "a1", "a2", "a3", "a4", "a5", "a6", "a7",
    ];

    /// The row's values in [`Row::HEADER`] order.
    pub fn values(&self) -> [f64; 23] {
        let mut v = [0.0; 23];
        let parts: [&[f64]; 10] = [
            &[self.t],
            &self.q,
            &self.qd,
            &self.q_des,
            &self.qd_des,
            &self.e,
            &self.tau,
            &self.s,
            &[self.ef],
            &self.a,
        ];
        for (slot, x) in v.iter_mut().zip(parts.iter().flat_map(|p| p.iter())) {
            *slot = *x;
        }
        v
    }
}

/// Everything `summary.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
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
    pub true_parameters: [f64; 7],
    /// `A` as printed in (31), not used.
    pub printed_parameters: [f64; 7],
    /// `Â(0)`.
    pub a_hat_initial: [f64; 7],
    /// `Â` at the end.
    pub a_hat_final: [f64; 7],
    /// Smallest value each estimate took over the run.
    pub a_hat_min: [f64; 7],
    /// Largest value each estimate took over the run.
    pub a_hat_max: [f64; 7],
    /// `‖Â(0) − A‖`.
    pub parameter_error_initial: f64,
    /// `‖Â(T) − A‖`.
    pub parameter_error_final: f64,
    /// Per joint.
    pub joints: [JointMetrics; 2],
    /// Excitation.
    pub excitation: Excitation,
    /// `max |e_f|`.
    pub max_abs_prediction_error: f64,
    /// Samples with a non-finite value.
    pub non_finite_samples: usize,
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

/// Runs `scenario` through `link`, ticking `progress` as it goes.
pub fn run(
    scenario: &Scenario,
    link: &mut dyn Link,
    progress: &ProgressBar,
) -> Result<RunResult, LinkError> {
    let start = Instant::now();
    let steps = scenario.steps();
    let period = scenario.period;
    let reference = scenario.reference();
    let a_true = scenario.true_parameters();
    let mut plant: Plant<TwoLinkArm, 2> = Plant::new(scenario.plant_config());
    let mut metrics = Metrics::new(period, Vector2::from(scenario.controller.rho));
    let mut rows = Vec::with_capacity(steps / scenario.decimate as usize + 1);
    let mut replies: Vec<Reply> = Vec::with_capacity(4);
    let mut a_hat = SVector::<f64, 7>::from(scenario.controller.a_hat0);
    let (mut a_min, mut a_max) = (a_hat, a_hat);
    let mut s = Vector2::repeat(f64::NAN);
    let mut ef = f64::NAN;
    let tick = (steps / 200).max(1);
    progress.set_length(steps as u64);
    for k in 0..steps {
        let t = k as f64 * period;
        let next_t = (k + 1) as f64 * period;
        let (q, qd) = plant.measure();
        let sample = Sample {
            seq: k as u32,
            t,
            q,
            qd,
        };
        replies.clear();
        link.exchange(&sample, next_t, &mut replies)?;
        let truth = plant.state();
        let r = reference.evaluate(t);
        let e = truth.q - r.q;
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
        metrics.observe(t, &e, &tau, diagnostics.as_ref(), required.as_ref());
        if k % scenario.decimate as usize == 0 {
            rows.push(Row {
                t,
                q: truth.q.into(),
                qd: truth.qd.into(),
                q_des: r.q.into(),
                qd_des: r.qd.into(),
                e: e.into(),
                tau: tau.into(),
                s: s.into(),
                ef,
                a: a_hat.into(),
            });
        }
        // Apply each command at the instant it arrives, then run to the next sample.
        for reply in &replies {
            plant.advance_to(reply.arrival.min(next_t));
            plant.set_torque(reply.torque);
        }
        plant.advance_to(next_t);
        if k % tick == 0 {
            progress.set_position(k as u64);
        }
    }
    progress.set_position(steps as u64);
    let wall = start.elapsed().as_secs_f64();
    let a_hat0 = SVector::<f64, 7>::from(scenario.controller.a_hat0);
    let summary = Summary {
        scenario: scenario.name.clone(),
        law: scenario.controller.law,
        precision: scenario.precision,
        link: link.name().to_owned(),
        duration: steps as f64 * period,
        period,
        steps,
        true_parameters: a_true.into(),
        printed_parameters: PRINTED_PARAMETERS,
        a_hat_initial: a_hat0.into(),
        a_hat_final: a_hat.into(),
        a_hat_min: a_min.into(),
        a_hat_max: a_max.into(),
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
    use crate::emulated::EmulatedLink;
    match kind {
        LinkKind::Ideal => Ok((run_ideal(scenario, progress)?, None)),
        LinkKind::Serial => Err(LinkError(
            "the serial link needs a port: use --port PATH".into(),
        )),
        LinkKind::Uart => {
            let (g, r, p, d) = (
                scenario.arm.g,
                scenario.reference(),
                scenario.period,
                scenario.duration,
            );
            let lc = scenario.link.clone();
            match scenario.precision {
                Precision::F32 => {
                    let mut l = EmulatedLink::<f32>::new(&scenario.config(), g, r, p, d, lc)?;
                    let warn = l.feasibility();
                    Ok((run(scenario, &mut l, progress)?, warn))
                }
                Precision::F64 => {
                    let mut l = EmulatedLink::<f64>::new(&scenario.config(), g, r, p, d, lc)?;
                    let warn = l.feasibility();
                    Ok((run(scenario, &mut l, progress)?, warn))
                }
            }
        }
    }
}

/// Runs `scenario` through the ideal link in its configured precision.
pub fn run_ideal(scenario: &Scenario, progress: &ProgressBar) -> Result<RunResult, LinkError> {
    let (g, r, p) = (scenario.arm.g, scenario.reference(), scenario.period);
    match scenario.precision {
        Precision::F32 => run(
            scenario,
            &mut IdealLink::<f32>::new(scenario.config(), g, r, p)?,
            progress,
        ),
        Precision::F64 => run(
            scenario,
            &mut IdealLink::<f64>::new(scenario.config(), g, r, p)?,
            progress,
        ),
    }
}
