//! The closed loop: plant, sensor, link, controller, at a fixed control period.

use std::time::Instant;

use crate::run::Progress;
use nalgebra::SVector;
use tsmc_plant::Plant;

use super::metrics::{parameter_error, Metrics};
use super::status::{Outcome, Status, DIVERGENCE_BOUND};
use super::{Recording, Row, RunResult, Summary, Watch, KEPT_ROWS, PRINTED_PARAMETERS};
use crate::link::record::{Clock, Recorder};
use crate::link::{Link, Reply, Sample};
use crate::scenario::arm::Arm;
use crate::scenario::{ArmSpec, Scenario};
use crate::Error;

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
    progress: &dyn Progress,
) -> Result<RunResult, Error> {
    run_watched(scenario, arm, link, &Watch::new(progress))
}

/// [`run`] with a [`Watch`].
pub fn run_watched<A: Arm<N, Q>, const N: usize, const Q: usize>(
    scenario: &Scenario,
    arm: A,
    link: &mut dyn Link<N, Q>,
    watch: &Watch<'_>,
) -> Result<RunResult, Error> {
    // a scenario changed after it was made is checked again, against this arm
    scenario.check_with(arm.clone())?;
    let progress = watch.progress;
    let start = Instant::now();
    let steps = scenario.steps();
    let period = scenario.period;
    let start_time = scenario.start_time;
    let reference = scenario.reference::<N>()?;
    let a_true = arm.parameters();
    // a base-set build's inert slots are left out of the trace and the reports
    let used = arm.used_parameters();
    let mut plant: Plant<A, N> = Plant::new(scenario.plant_config(arm)?);
    let rho = scenario.controller.rho.vector::<N>("controller.rho")?;
    let mut metrics = Metrics::<N, Q>::new(period, rho).with_snapshots(steps);
    let all_rows = steps / scenario.decimate as usize + 1;
    // streamed: keep every `keep`-th row for the figures; in memory: all, if they fit
    let keep = match watch.trace {
        Some(sink) if !sink.keep_all_rows() => all_rows.div_ceil(KEPT_ROWS).max(1),
        _ => {
            crate::scenario::validate::trace_fits(scenario)?;
            1
        }
    };
    let mut rows = Vec::with_capacity(all_rows.min(KEPT_ROWS.max(all_rows / keep + 1)));
    let mut made = 0usize;
    let mut replies: Vec<Reply<N, Q>> = Vec::with_capacity(4);
    let recorder = match watch.record {
        Some(path) => {
            let clock = if link.wall_clock() {
                Clock::Wall
            } else {
                Clock::Virtual
            };
            Some(Recorder::create::<N, Q>(
                path,
                clock,
                link.name(),
                scenario,
            )?)
        }
        None => None,
    };
    link.record(recorder.clone());
    let config = scenario.config::<f64, N, Q>()?;
    let a_hat0 = config.a_hat0;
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
            if crate::run::status::interrupted() {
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
                    let why = link.refusal().unwrap_or_else(|| refused_because(&sample));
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
        if let Some(r) = &recorder {
            r.arm(
                t_run,
                truth.q.as_slice(),
                truth.qd.as_slice(),
                tau.as_slice(),
            );
        }
        metrics.observe(t_run, &e, &tau, diagnostics.as_ref(), required.as_ref());
        if k % scenario.decimate as usize == 0 {
            let mut values = Vec::with_capacity(2 + 7 * N + Q);
            values.push(t);
            for v in [&truth.q, &truth.qd, &r.q, &r.qd, &e, &tau, &s] {
                values.extend(v.iter());
            }
            values.push(ef);
            values.extend(a_hat.iter().take(used));
            let row = Row { joints: N, values };
            if let Some(sink) = watch.trace {
                sink.row(&row).map_err(Error::Output)?;
            }
            if made.is_multiple_of(keep) {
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
        // a run the controller was mostly not in: more than half of its periods passed
        // without a command reaching the arm (all late and dropped, or lost) — failed,
        // however well the arm happened to stay near the reference
        if let Some(l) = link.stats() {
            if ran > 0 && l.periods_without_command.saturating_mul(2) > ran as u64 {
                outcome = Outcome::at(
                    Status::LinkFailed,
                    start_time + ran as f64 * period,
                    format!(
                        "no command reached the arm in {} of {ran} periods ({} late, {} of \
                         them applied; late_policy \"{}\"): the controller was not in the loop",
                        l.periods_without_command,
                        l.deadline_misses,
                        l.late_applied,
                        match scenario.link.late_policy {
                            crate::link::LatePolicy::Drop => "drop",
                            crate::link::LatePolicy::Apply => "apply",
                        }
                    ),
                );
            }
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
    let as_vec = |v: &SVector<f64, Q>| v.iter().take(used).copied().collect::<Vec<f64>>();
    // a URDF arm's names come from its file: read once for the report and the summary
    let parameter_names = scenario.parameter_names();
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
        excitation: {
            let mut x = metrics.excitation(&config.gains.adaptation, config.gains.gamma, used);
            x.rename(&parameter_names);
            x
        },
        parameter_names,
        max_abs_prediction_error: metrics.max_abs_ef(),
        non_finite_samples: metrics.non_finite(),
        controller: scenario.controller.clone(),
        link_stats: link.stats(),
        recording: match (&recorder, watch.record) {
            (Some(r), Some(path)) => {
                let done = r.finish()?;
                Some(Recording {
                    path: path.display().to_string(),
                    clock: r.clock().name().to_owned(),
                    to_node: done.to_node,
                    to_host: done.to_host,
                })
            }
            _ => None,
        },
        warnings: scenario.warnings(),
        wall_time_s: wall,
        realtime_factor: steps as f64 * period / wall.max(1e-9),
    };
    Ok(RunResult { rows, summary })
}

/// Why a node refused `sample`, from what was sent: the first entry that is not finite
/// or beyond the controller's input limit (the node's REJECTED carries no reason).
fn refused_because<const N: usize>(sample: &Sample<N>) -> String {
    let limit = crate::scenario::keys::INPUT_LIMIT;
    let bad = |x: &f64| !x.is_finite() || x.abs() > limit;
    for (name, v) in [("q", &sample.q), ("qd", &sample.qd)] {
        if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| bad(x)) {
            return format!(
                "the node answered REJECTED: the measurement's {name}[{i}] = {} is beyond the controller's input limit {} (the plant's state, or the sensor's noise or quantisation)",
                crate::scenario::keys::number(*x),
                crate::scenario::keys::number(limit)
            );
        }
    }
    "the node answered REJECTED (every entry of the measurement was within the input limit)"
        .to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_refusal_names_the_entry_that_caused_it() {
        let s = Sample::<2> {
            seq: 0,
            t: 0.0,
            q: SVector::from([0.1, 2e6]),
            qd: SVector::from([f64::NAN, 0.0]),
        };
        let why = refused_because(&s);
        assert!(
            why.contains("q[1] = 2000000 is beyond the controller's input limit 1000000"),
            "{why}"
        );
        let s = Sample::<2> {
            q: SVector::from([0.1, 0.2]),
            ..s
        };
        assert!(
            refused_because(&s).contains("qd[0] = NaN"),
            "{}",
            refused_because(&s)
        );
    }
}
