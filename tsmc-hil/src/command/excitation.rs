//! `tsmc-hil excitation`: which parameters a scenario's trajectory excites.

use std::fmt::Write as _;
use std::path::Path;

use crate::report::Done;
use crate::run::{Experiment, Progress, Target, Watch};
use crate::scenario::Scenario;
use crate::Error;

/// Runs `scenario` through the ideal link (the regressors need the controller's
/// diagnostics) and reports the ranks, conditioning, weakest and unidentifiable
/// parameter combinations of ∫YᵀY and ∫WWᵀ, the prediction-error term's time
/// constants and the scenario's `[limits]`; writes `excitation.json` (with the
/// eigenvalues' growth over the run) and, if `plots`, `excitation.png` into `out`.
/// The exit status is the run's.
pub fn excitation(
    scenario: &Scenario,
    out: &Path,
    plots: bool,
    progress: &dyn Progress,
) -> Result<Done, Error> {
    let limits = crate::scenario::exciting::check_limits(scenario)?;
    let experiment = Experiment::new(scenario.clone(), Target::Ideal)?;
    let run = experiment.run(&Watch::new(progress))?;
    let x = &run.summary.excitation;
    let outcome = &run.summary.outcome;
    let mut text = String::new();
    let _ = writeln!(
        text,
        "excitation of {} over {} s (ideal link, {} controller)",
        run.summary.scenario,
        run.summary.duration,
        run.summary.precision.name()
    );
    let _ = writeln!(text, "{}", crate::report::excitation_lines(x).trim_end());
    let ev = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.3e}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let _ = writeln!(text, "eig ∫YᵀYdt, ascending: {}", ev(&x.yy_eigenvalues));
    let _ = writeln!(text, "eig ∫WWᵀdt, ascending: {}", ev(&x.ww_eigenvalues));
    let _ = writeln!(
        text,
        "param   τ of the prediction-error term alone, 1/(γ Γᵢᵢ Mᵢᵢ), M = ∫WWᵀdt/T (s)"
    );
    for (i, t) in x.composite_time_constants_s.iter().enumerate() {
        let tau = t.map_or("never (not adapted by that term)".to_owned(), |t| {
            format!("{t:.3e}")
        });
        let _ = writeln!(text, "{:<7} {tau}", format!("a{}", i + 1));
    }
    let _ = writeln!(
        text,
        "{}",
        match &limits {
            None => "limits: none in the scenario (no [limits])".to_owned(),
            Some(l) if l.exceeded.is_empty() => {
                "limits: the reference keeps every one of the scenario's [limits]".to_owned()
            }
            Some(l) => format!("limits: the reference EXCEEDS {}", l.exceeded.join("; ")),
        }
    );
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let spectra: Vec<_> = x.growth.iter().map(|g| g.eigenvalues()).collect();
    let mut value = json(x)?;
    if let Some(m) = value.as_object_mut() {
        m.insert("growth".into(), json(&spectra)?);
        m.insert("limits".into(), json(&limits)?);
    }
    crate::report::write_json(&out.join("excitation.json"), &value)?;
    if plots {
        crate::report::figures::excitation_figure(&out.join("excitation.png"), &spectra)?;
    }
    let _ = writeln!(
        text,
        "wrote {}/excitation.json{} (status {})",
        out.display(),
        if plots { ", excitation.png" } else { "" },
        outcome.status
    );
    Ok(Done {
        headline: outcome.headline(),
        text,
        exit: outcome.status.exit_code(),
    })
}

/// A value as JSON, for the parts this report combines.
fn json<T: serde::Serialize>(value: &T) -> Result<serde_json::Value, Error> {
    serde_json::to_value(value).map_err(|e| Error::Output(format!("excitation.json: {e}")))
}
