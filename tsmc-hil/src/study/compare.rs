//! The paper's law against the baselines it argues against, in one harness.

use crate::run::Progress;
use serde::Serialize;

use crate::run::metrics::{label, or_na};
use crate::run::{Experiment, RunResult, Summary, Target, Watch};
use crate::scenario::{Law, Scenario};
use crate::Error;

/// The switching gains tried for the no-adaptation baseline, in order.
pub const RHO_LADDER: [f64; 10] = [0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0];

/// One try of the no-adaptation baseline's switching gain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RhoTry {
    /// `ρ` on every joint.
    pub rho: f64,
    /// The worse joint's RMS error over `t ≥ 5 s`.
    pub rms_error: f64,
}

/// `compare.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// How the no-adaptation baseline's gain was chosen.
    pub no_adaptation_rule: String,
    /// The tries, in order.
    pub no_adaptation_tries: Vec<RhoTry>,
    /// The summaries, the paper's first.
    pub runs: Vec<Summary>,
}

fn worst_rms(s: &Summary) -> f64 {
    crate::run::metrics::worst(s.joints.iter().map(|j| j.rms_error_after_5s))
}

/// Runs every law on `scenario`; returns the comparison and the runs (for plots).
///
/// The no-adaptation baseline (`Γ = 0`, `Â = Â(0)`) takes the smallest `ρ` of
/// [`RHO_LADDER`] whose worse-joint RMS error over `t ≥ 5 s` is no larger than the
/// paper law's; if none is, the one with the smallest error.
pub fn compare(
    scenario: &Scenario,
    progress: &dyn Progress,
) -> Result<(Comparison, Vec<RunResult>), Error> {
    // each variant through the scenario's validation, never a field changed in place
    let with_law = |law: Law, more: &[String]| {
        let mut o = vec![format!("controller.law=\"{}\"", law.name())];
        o.extend_from_slice(more);
        scenario.with(&o)
    };
    let paper = ideal(&with_law(Law::Paper, &[])?, progress)?;
    let target = worst_rms(&paper.summary);
    let linear = ideal(&with_law(Law::Linear, &[])?, progress)?;
    let tracking = ideal(&with_law(Law::TrackingOnly, &[])?, progress)?;
    let mut tries = Vec::new();
    let mut best: Option<RunResult> = None;
    for rho in RHO_LADDER {
        let s = with_law(Law::NoAdaptation, &[format!("controller.rho={rho:?}")])?;
        let r = ideal(&s, progress)?;
        let rms = worst_rms(&r.summary);
        tries.push(RhoTry {
            rho,
            rms_error: rms,
        });
        let better = best.as_ref().is_none_or(|b| rms < worst_rms(&b.summary));
        let good_enough = rms <= target;
        if better || good_enough {
            best = Some(r);
        }
        if good_enough {
            break;
        }
    }
    let mut runs = vec![paper, linear, tracking];
    runs.extend(best);
    let comparison = Comparison {
        no_adaptation_rule: format!(
            "smallest rho in {RHO_LADDER:?} whose worse-joint RMS error over t >= 5 s is at most the paper law's ({target:.3e} rad); otherwise the one with the smallest error"
        ),
        no_adaptation_tries: tries,
        runs: runs.iter().map(|r| r.summary.clone()).collect(),
    };
    Ok((comparison, runs))
}

/// Runs `s` through the ideal link, ticking `progress`.
fn ideal(s: &Scenario, progress: &dyn Progress) -> Result<RunResult, Error> {
    Experiment::new(s.clone(), Target::Ideal)?.run(&Watch::new(progress))
}

/// The comparison as a terminal table.
pub fn table(c: &Comparison) -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let _ = write!(o, "{:<34}", "");
    for s in &c.runs {
        let _ = write!(o, " {:>15}", s.law.name());
    }
    let _ = writeln!(o);
    let _ = write!(o, "{:<34}", "switching gain ρ");
    for s in &c.runs {
        let _ = write!(o, " {:>15}", format!("{}", s.controller.rho.first()));
    }
    let _ = writeln!(o);
    type Metric = fn(&Summary, usize) -> String;
    let metrics: [(String, Metric); 8] = [
        (label::peak(), |s, j| {
            or_na(s.joints[j].max_abs_error_after_1s, |x| format!("{x:.2e}"))
        }),
        (label::rms(), |s, j| {
            or_na(s.joints[j].rms_error_after_5s, |x| format!("{x:.2e}"))
        }),
        (label::near_zero(), |s, j| {
            or_na(s.joints[j].near_zero_fraction_after_5s, |x| {
                format!("{:.1} %", 100.0 * x)
            })
        }),
        (label::settle(1) + " (s)", |s, j| {
            s.joints[j]
                .settle_time_1e4
                .map_or("never".into(), |t| format!("{t:.2}"))
        }),
        ("max |τ| (N m)".into(), |s, j| {
            or_na(s.joints[j].max_abs_torque, |x| format!("{x:.2}"))
        }),
        ("total variation τ (N m)".into(), |s, j| {
            or_na(s.joints[j].torque_total_variation, |x| format!("{x:.1}"))
        }),
        ("sliding condition held".into(), |s, j| {
            s.joints[j]
                .sliding_condition_fraction
                .map_or("n/a".into(), |x| format!("{:.1} %", 100.0 * x))
        }),
        ("‖Â − A‖ at end".into(), |s, _| {
            format!("{:.3}", s.parameter_error_final)
        }),
    ];
    let joints = c.runs.iter().map(|s| s.joints.len()).min().unwrap_or(0);
    for (k, (name, f)) in metrics.iter().enumerate() {
        // the parameter error is one figure for the arm
        let rows = if k + 1 == metrics.len() { 1 } else { joints };
        for j in 0..rows {
            let label = if rows == 1 && k + 1 == metrics.len() {
                (*name).to_owned()
            } else {
                format!("{name} [j{}]", j + 1)
            };
            let _ = write!(o, "{label:<34}");
            for s in &c.runs {
                let _ = write!(o, " {:>15}", f(s, j));
            }
            let _ = writeln!(o);
        }
    }
    o
}
