//! `tsmc-hil run` and `tsmc-hil compare`: runs into a folder.

use std::path::{Path, PathBuf};

use crate::report::arrow::{ArrowFile, Both};
use crate::report::{table, Done, Staging, TraceFile};
use crate::run::{Experiment, Mirror, Progress, TraceSink, Watch};
use crate::scenario::Scenario;
use crate::Error;

/// What a run writes besides `trace.csv` and `summary.json`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RunOptions {
    /// The paper's figures (and `realtime.png` for a real-time run).
    pub plots: bool,
    /// `trace.arrow` too.
    pub arrow: bool,
    /// Keep only a bounded copy of the trace in memory (the files are written as the
    /// run goes either way).
    pub stream_trace: bool,
    /// Record every frame of the link into this MCAP file.
    pub record: Option<PathBuf>,
}

/// Runs `experiment` into `out`: `trace.csv` written as the run goes (formatted on a
/// thread of its own) into a [`Staging`] folder, then the summary, the figures and
/// `trace.arrow` as `options` say, all renamed into `out` together. The emulated
/// link's feasibility warning, if any, is [`Progress::note`]d before the run. The exit
/// status is the run's ([`crate::Status::exit_code`]).
pub fn run(
    experiment: &Experiment,
    out: &Path,
    options: &RunOptions,
    progress: &dyn Progress,
) -> Result<Done, Error> {
    let scenario = experiment.scenario();
    progress.set_message(&format!("{} ({})", scenario.name, scenario.controller.law));
    if let Some(w) = experiment.feasibility()? {
        progress.note(&w);
    }
    let staging = Staging::new(out)?;
    let precision = scenario.precision;
    let file = TraceFile::create(&staging.dir().join("trace.csv"), precision)?;
    let arrow = if options.stream_trace && options.arrow {
        Some(ArrowFile::create(
            &staging.dir().join("trace.arrow"),
            precision,
        )?)
    } else {
        None
    };
    let both = arrow.as_ref().map(|a| Both(&file, a));
    let streamed: &dyn TraceSink = match &both {
        Some(b) => b,
        None => &file,
    };
    // streamed: the run keeps a bounded copy; otherwise every row, for the figures
    let mirror = Mirror(streamed);
    let watch = Watch {
        progress,
        deadline: None,
        trace: Some(if options.stream_trace {
            streamed
        } else {
            &mirror
        }),
        record: options.record.as_deref(),
    };
    let run = experiment.run(&watch)?;
    file.finish()?;
    if let Some(a) = &arrow {
        a.finish()?;
    }
    let outcome = &run.summary.outcome;
    let headline = outcome.headline();
    let arrow_after = options.arrow && !options.stream_trace;
    staging.finish(&run, options.plots, false, arrow_after)?;
    let text = format!(
        "{}\nwrote {}/trace.csv{}, summary.json{} (status {})\n",
        table(&run.summary).trim_end(),
        out.display(),
        if options.arrow { ", trace.arrow" } else { "" },
        if options.plots {
            ", fig2–fig4 PNGs"
        } else {
            ""
        },
        outcome.status
    );
    Ok(Done {
        headline,
        text,
        exit: outcome.status.exit_code(),
    })
}

/// Runs the paper's law and the baselines on `scenario` (the ideal link) into `out`:
/// one folder a law (as [`run`] writes it), `compare.json`, and the comparison
/// figures. The exit status is the paper law's run's: a baseline is expected to do
/// worse, and may diverge.
pub fn compare(
    scenario: &Scenario,
    out: &Path,
    options: &RunOptions,
    progress: &dyn Progress,
) -> Result<Done, Error> {
    progress.set_message("comparing laws");
    let (cmp, runs) = crate::study::compare::compare(scenario, progress)?;
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    for r in &runs {
        crate::report::write_run(
            &out.join(r.summary.law.name()),
            r,
            options.plots,
            options.arrow,
        )?;
    }
    crate::report::write_json(&out.join("compare.json"), &cmp)?;
    if options.plots {
        let named: Vec<(String, &[crate::run::Row])> = runs
            .iter()
            .map(|r| (r.summary.law.name().to_owned(), r.rows.as_slice()))
            .collect();
        crate::report::figures::compare_figures(out, &named)?;
    }
    let paper = &runs[0].summary.outcome;
    let text = format!(
        "{}{}\nwrote {}/compare.json and one folder a law\n",
        crate::study::compare::table(&cmp),
        cmp.no_adaptation_rule,
        out.display()
    );
    Ok(Done {
        headline: paper.headline(),
        text,
        exit: paper.status.exit_code(),
    })
}
