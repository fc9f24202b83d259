//! How fast the estimates converge: `‖Â(t) − A‖` over a run, relative to its initial
//! value, the times after which it stays below 10 % and 1 %, and the tracking error
//! paid for the excitation. `tsmc-hil convergence` runs several scenarios (the paper's
//! reference and the optimised one, for the model (28) and the planar model) and draws
//! them together.

use serde::Serialize;

use rayon::prelude::*;

use crate::run::{simulate, LinkKind, RunResult, Status};
use crate::scenario::{ArmSpec, Scenario};
use crate::Error;

/// The thresholds reported, as fractions of the initial parameter error.
pub const THRESHOLDS: [f64; 2] = [0.1, 0.01];

/// The convergence of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Convergence {
    /// Scenario name.
    pub scenario: String,
    /// `"two-link"` (the model (28)) or `"planar"`.
    pub model: String,
    /// Controller scalar type.
    pub precision: String,
    /// How the run ended.
    pub status: Status,
    /// Simulated time (s).
    pub duration: f64,
    /// `‖Â(0) − A‖` (in the model's own parameters).
    pub initial_error: f64,
    /// `‖Â − A‖` at the end.
    pub final_error: f64,
    /// `final_error / initial_error`.
    pub final_ratio: f64,
    /// The time after which `‖Â − A‖ ≤ 10 %` of its initial value for the rest of the
    /// run (s); `null` if it is above at the end.
    pub time_to_10_percent: Option<f64>,
    /// The same for 1 %.
    pub time_to_1_percent: Option<f64>,
    /// RMS tracking error over `t ≥ 5 s`, per joint (rad).
    pub rms_error_after_5s: Vec<Option<f64>>,
    /// `max |e|` over `t ≥ 1 s`, per joint (rad).
    pub max_abs_error_after_1s: Vec<Option<f64>>,
    /// `max |τ|`, per joint (N m).
    pub max_abs_torque: Vec<Option<f64>>,
    /// `(t, ‖Â(t) − A‖ / ‖Â(0) − A‖)` at every trace row (for the figure).
    #[serde(skip)]
    pub curve: Vec<(f64, f64)>,
}

impl Convergence {
    /// The convergence of `run` (of a scenario whose arm is `model`), from its trace
    /// rows and summary.
    pub fn of(run: &RunResult, model: &str) -> Convergence {
        let s = &run.summary;
        let truth = &s.true_parameters;
        let error = |a: &[f64]| -> f64 {
            a.iter()
                .zip(truth)
                .map(|(x, y)| (x - y) * (x - y))
                .sum::<f64>()
                .sqrt()
        };
        let initial = s.parameter_error_initial;
        let t0 = run.rows.first().map_or(0.0, |r| r.t());
        let curve: Vec<(f64, f64)> = run
            .rows
            .iter()
            .map(|r| (r.t() - t0, error(r.a()) / initial))
            .collect();
        // the first time after the last sample above the threshold
        let for_good = |threshold: f64| -> Option<f64> {
            let last_above = curve
                .iter()
                .rposition(|&(_, r)| r.is_nan() || r > threshold);
            match last_above {
                None => curve.first().map(|p| p.0),
                Some(k) => curve.get(k + 1).map(|p| p.0),
            }
        };
        let final_error = s.parameter_error_final;
        Convergence {
            scenario: s.scenario.clone(),
            model: model.to_owned(),
            precision: s.precision.name().to_owned(),
            status: s.outcome.status,
            duration: s.duration,
            initial_error: initial,
            final_error,
            final_ratio: final_error / initial,
            time_to_10_percent: for_good(THRESHOLDS[0]),
            time_to_1_percent: for_good(THRESHOLDS[1]),
            rms_error_after_5s: s.joints.iter().map(|j| j.rms_error_after_5s).collect(),
            max_abs_error_after_1s: s.joints.iter().map(|j| j.max_abs_error_after_1s).collect(),
            max_abs_torque: s.joints.iter().map(|j| j.max_abs_torque).collect(),
            curve,
        }
    }
}

/// Runs each scenario (labelled by its file) on the ideal link, in parallel, and
/// measures its convergence; in the order given.
pub fn study(inputs: &[(String, Scenario)]) -> Result<Vec<Convergence>, Error> {
    inputs
        .par_iter()
        .map(|(_, s)| {
            let model = match s.arm {
                ArmSpec::TwoLink(_) => "two-link",
                ArmSpec::Planar(_) => "planar",
                ArmSpec::Urdf(_) => "urdf",
            };
            simulate(s, LinkKind::Ideal).map(|r| Convergence::of(&r, model))
        })
        .collect()
}

/// The table `tsmc-hil convergence` prints (Markdown, as in the README).
pub fn table(runs: &[Convergence]) -> String {
    let t = |x: Option<f64>| x.map_or_else(|| "not reached".to_owned(), |t| format!("{t:.1} s"));
    let list = |v: &[Option<f64>], fmt: fn(f64) -> String| {
        v.iter()
            .map(|x| x.map_or_else(|| "n/a".to_owned(), fmt))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut out = String::from(
        "| scenario | model | precision | ‖Â−A‖ start → end | end/start | ≤ 10 % after | ≤ 1 % after | RMS e, t ≥ 5 s (rad) | max \\|τ\\| (N m) | status |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for c in runs {
        out.push_str(&format!(
            "| {} | {} | {} | {:.4} → {:.4} | {:.2} % | {} | {} | {} | {} | {} |\n",
            c.scenario,
            c.model,
            c.precision,
            c.initial_error,
            c.final_error,
            100.0 * c.final_ratio,
            t(c.time_to_10_percent),
            t(c.time_to_1_percent),
            list(&c.rms_error_after_5s, |x| format!("{x:.2e}")),
            list(&c.max_abs_torque, |x| format!("{x:.1}")),
            c.status,
        ));
    }
    out
}
