//! `tsmc-hil convergence`: how fast the estimates converge, scenario by scenario.

use std::path::{Path, PathBuf};

use crate::report::Done;
use crate::run::convergence::{study, table};
use crate::scenario::{Scenario, CONVERGENCE_SCENARIOS};
use crate::Error;

/// The scenarios of a convergence study, each labelled by its file: those in `files`,
/// or (none given) the four shipped ones; `overrides` applied to each. An error names
/// the file whose scenario was refused.
pub fn convergence_inputs(
    files: &[PathBuf],
    overrides: &[String],
) -> Result<Vec<(String, Scenario)>, Error> {
    let named = |label: String, s: Result<Scenario, crate::ScenarioError>| {
        s.map(|s| (label.clone(), s)).map_err(|e| {
            Error::Scenario(crate::ScenarioError {
                message: format!("{label}: {}", e.message),
                ..e
            })
        })
    };
    if files.is_empty() {
        CONVERGENCE_SCENARIOS
            .iter()
            .map(|(file, text)| named((*file).to_owned(), Scenario::parse(text, overrides)))
            .collect()
    } else {
        files
            .iter()
            .map(|p| named(p.display().to_string(), Scenario::load(Some(p), overrides)))
            .collect()
    }
}

/// Runs each of `inputs` on the ideal link (in parallel) and reports ‖Â − A‖ over
/// time, the times it stays below 10 % and 1 % of its initial value, and the tracking
/// error; writes `convergence.json` and, if `plots`, `convergence.png` into `out`.
/// The exit status is the worst run's.
pub fn convergence(inputs: &[(String, Scenario)], out: &Path, plots: bool) -> Result<Done, Error> {
    let runs = study(inputs)?;
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    crate::report::write_json(&out.join("convergence.json"), &runs)?;
    if plots {
        crate::report::figures::convergence_figure(&out.join("convergence.png"), &runs)?;
    }
    let text = format!(
        "{}\nwrote {}/convergence.json{}\n",
        table(&runs).trim_end(),
        out.display(),
        if plots { ", convergence.png" } else { "" }
    );
    Ok(Done {
        headline: None,
        text,
        exit: runs.iter().map(|r| r.status.exit_code()).max().unwrap_or(0),
    })
}
