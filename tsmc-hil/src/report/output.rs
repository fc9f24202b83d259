//! A command's outputs on their way into its folder, and what it leaves for the
//! person who ran it.
//!
//! A run's files are written into a fresh folder beside `--out` first ([`Staging`]);
//! only when every one is written are the previous run's files removed and the new
//! ones renamed in, so the folder never mixes two runs (a file this run does not
//! write, such as the figures under `--no-plots`, does not stay behind from an
//! earlier run), and a run whose outputs fail leaves the earlier ones untouched and
//! says so ([`untouched`]).

use std::path::{Path, PathBuf};

use crate::run::RunResult;
use crate::Error;

/// The files a run writes into its folder.
pub const RUN_FILES: [&str; 7] = [
    "trace.csv",
    "trace.arrow",
    "summary.json",
    "fig2_tracking_errors.png",
    "fig3_torques.png",
    "fig4_parameters.png",
    "realtime.png",
];

/// What a command leaves for the person who ran it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Done {
    /// The line that says a run failed (also for standard error: a failed run must not
    /// read as a success), if one did.
    pub headline: Option<String>,
    /// The report for standard output.
    pub text: String,
    /// The process's exit status: 0, or the code of the worst status
    /// ([`crate::Status::exit_code`], [`EXIT_FAILED`], [`EXIT_MISMATCH`]).
    pub exit: u8,
}

/// The exit status of a command that could not run (an error), or of a study in which
/// a run did not end `ok`.
pub const EXIT_FAILED: u8 = 1;

/// The exit status of a replay whose commands differ from the recording's.
pub const EXIT_MISMATCH: u8 = 7;

/// A run's outputs being written: a fresh folder beside `out`, removed when dropped.
pub struct Staging {
    out: PathBuf,
    dir: PathBuf,
}

impl Staging {
    /// Creates `out` (if needed) and the staging folder inside it.
    pub fn new(out: &Path) -> Result<Staging, Error> {
        std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
        let dir = out.join(format!(".tsmc-writing-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        Ok(Staging {
            out: out.to_owned(),
            dir,
        })
    }

    /// The folder the files are written into before they move to `out`.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Writes `summary.json` (and `trace.csv` if `csv`, `trace.arrow` if `arrow`, from
    /// the rows the run kept; and the figures if `plots`) into the staging folder, then
    /// moves every file of the staging folder into `out`, replacing the earlier run's.
    pub fn finish(
        &self,
        run: &RunResult,
        plots: bool,
        csv: bool,
        arrow: bool,
    ) -> Result<(), Error> {
        let written = self.write(run, plots, csv, arrow);
        if let Err(e) = written {
            return Err(e.context(&untouched(&self.out)));
        }
        for name in RUN_FILES {
            let (new, old) = (self.dir.join(name), self.out.join(name));
            if old.exists() {
                std::fs::remove_file(&old).map_err(|e| Error::io(&old, e))?;
            }
            if new.exists() {
                std::fs::rename(&new, &old).map_err(|e| Error::io(&old, e))?;
            }
        }
        Ok(())
    }

    fn write(&self, run: &RunResult, plots: bool, csv: bool, arrow: bool) -> Result<(), Error> {
        let precision = run.summary.precision;
        // the trace is written on its own thread while the figures are drawn
        std::thread::scope(|scope| {
            let csv = csv.then(|| {
                scope
                    .spawn(|| super::write_trace(&self.dir.join("trace.csv"), &run.rows, precision))
            });
            let arrow = arrow.then(|| {
                scope.spawn(|| {
                    super::arrow::write_trace_arrow(
                        &self.dir.join("trace.arrow"),
                        &run.rows,
                        precision,
                    )
                })
            });
            super::write_json(&self.dir.join("summary.json"), &run.summary)?;
            if plots {
                super::figures::paper_figures(&self.dir, &run.rows, &run.summary.true_parameters)?;
                let realtime = run
                    .summary
                    .link_stats
                    .as_ref()
                    .and_then(|l| l.realtime.as_ref());
                if let Some(rt) = realtime {
                    super::figures::realtime_figure(&self.dir.join("realtime.png"), rt)?;
                }
            }
            for h in [csv, arrow].into_iter().flatten() {
                h.join()
                    .map_err(|_| Error::Output("a trace writer panicked".into()))??;
            }
            Ok(())
        })
    }
}

impl Drop for Staging {
    /// The staging folder goes whether the run was written or failed.
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Writes a finished run's outputs (trace, summary, figures if `plots`, `trace.arrow`
/// if `arrow`) into `dir` through a [`Staging`] folder.
pub fn write_run(dir: &Path, run: &RunResult, plots: bool, arrow: bool) -> Result<(), Error> {
    Staging::new(dir)?.finish(run, plots, true, arrow)
}

/// Which earlier outputs a failed command left in `dir`, for its error message.
pub fn untouched(dir: &Path) -> String {
    let left: Vec<&str> = RUN_FILES
        .iter()
        .copied()
        .filter(|f| dir.join(f).exists())
        .collect();
    if left.is_empty() {
        format!("nothing was written to {}", dir.display())
    } else {
        format!(
            "nothing was written; the earlier files in {} are left untouched: {}",
            dir.display(),
            left.join(", ")
        )
    }
}
