//! `tsmc-hil optimise-reference`: a Fourier-series reference that excites every
//! parameter within the scenario's limits, written as a scenario.

use std::path::Path;

use crate::report::Done;
use crate::scenario::exciting::{optimise, DesignOptions};
use crate::scenario::Scenario;
use crate::Error;

/// Optimises `scenario`'s reference with `options` and writes `scenario.toml` (the
/// scenario with the optimised reference, its initial state on the reference, named
/// `name` or the scenario's with `_fourier`; its first line the command that wrote it,
/// `scenario_file` the scenario's file as the command named it) and `design.json`
/// into `out`. What is written reads back as the same scenario (checked).
pub fn optimise_reference(
    scenario: &Scenario,
    scenario_file: Option<&Path>,
    options: &DesignOptions,
    name: Option<&str>,
    out: &Path,
) -> Result<Done, Error> {
    let design = optimise(scenario, options)?;
    let name = name.map_or_else(|| format!("{}_fourier", scenario.name), str::to_owned);
    let description = format!(
        "{}: optimised Fourier reference (λ_min {:.4e}, condition {:.3e})",
        scenario.name, design.lambda_min, design.condition
    );
    let optimised = design.apply(scenario, &name, &description)?;
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let header = format!(
        "# Written by `{}`\n# from scenario {} ({} evaluations spent). The \
         criterion, the limits and their check:\n# tsmc-hil/src/scenario/exciting.rs.\n",
        options.command_line(scenario_file),
        scenario.name,
        design.evaluations
    );
    let text = header + &optimised.to_toml()?;
    // what is written reads back as the same scenario
    Scenario::parse(&text, &[])?;
    let path = out.join("scenario.toml");
    std::fs::write(&path, text).map_err(|e| Error::io(&path, e))?;
    crate::report::write_json(&out.join("design.json"), &design)?;
    Ok(Done {
        headline: None,
        text: format!(
            "{}\nwrote {}/scenario.toml, design.json\n",
            crate::report::design_lines(&design).trim_end(),
            out.display()
        ),
        exit: 0,
    })
}
