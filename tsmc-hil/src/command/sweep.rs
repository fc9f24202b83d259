//! `tsmc-hil sweep`: a study into its folder, once a law; and `sweep merge`.

use std::fmt::Write as _;
use std::path::Path;

use crate::report::{Done, EXIT_FAILED};
use crate::run::{Progress, Status};
use crate::scenario::Law;
use crate::study::design::Design;
use crate::study::merge::merge as merge_parts;
use crate::study::spec::{Durable, Study};
use crate::study::stats::StudyStats;
use crate::study::sweep::{plot, short, SweepRow, TRACKING_BOUND};
use crate::Error;

/// A study to run into a folder.
#[derive(Debug, Clone)]
pub struct SweepPlan {
    /// The study (from a study file, the CLI's `--vary`/`--sample`, or Python).
    pub study: Study,
    /// Run it once for each of these laws (`sweep_<law>.csv`); empty: once, with the
    /// study's own law (`sweep.csv`).
    pub laws: Vec<Law>,
    /// The share, resume and per-run limit.
    pub how: Durable,
    /// Draw `sweep*.png` (a grid of one or two axes) when a study is complete.
    pub plots: bool,
}

/// Runs `plan` into `out`: `sweep*.csv` with its sidecar `.json` (durable: see
/// [`Study::run_into`]), and, when a whole study is complete, `sweep*_stats.json` and
/// the plot. The text lists every run; the exit status is 130 when interrupted
/// (run again with `resume`), [`EXIT_FAILED`] when a run did not end `ok`, else 0.
/// Each failed run is also [`Progress::note`]d as it finishes.
pub fn sweep(plan: &SweepPlan, out: &Path, progress: &dyn Progress) -> Result<Done, Error> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    if let Some(s) = plan.how.shard {
        progress.note(&format!(
            "shard {}/{}: runs with index mod {} = {}",
            s.k, s.n, s.n, s.k
        ));
    }
    let named = !plan.laws.is_empty();
    let laws: Vec<Option<Law>> = if named {
        plan.laws.iter().copied().map(Some).collect()
    } else {
        vec![None]
    };
    let start = std::time::Instant::now();
    let (mut text, mut complete, mut failed) = (String::new(), true, false);
    for law in laws {
        let study = match law {
            Some(l) => plan
                .study
                .with_overrides(&[format!("controller.law=\"{}\"", l.name())])?,
            None => plan.study.clone(),
        };
        let law = study.base()?.controller.law;
        progress.set_message(&format!("sweep ({law})"));
        let stem = if named {
            format!("sweep_{}", law.name())
        } else {
            "sweep".into()
        };
        let csv = out.join(match plan.how.shard {
            Some(s) => s.file_name(&stem),
            None => format!("{stem}.csv"),
        });
        // the reason of every run that failed, as it finishes
        let report = |r: &SweepRow| {
            if r.status != "ok" {
                progress.note(&format!(
                    "run {} ({}): {}: {}",
                    r.index,
                    values(r),
                    r.status,
                    r.error.as_deref().unwrap_or("")
                ));
            }
        };
        let done = study.run_into(&csv, &plan.how, progress, &report)?;
        if done.complete && plan.how.shard.is_none() {
            let stats = StudyStats::of(&done.rows);
            crate::report::write_json(&out.join(format!("{stem}_stats.json")), &stats)?;
            let _ = writeln!(text, "{}", stats.table().trim_end());
            if plan.plots {
                draw(out, &stem, &study.design, &done.rows)?;
            }
        }
        failed |= done.rows.iter().any(|r| r.status != "ok");
        complete &= done.complete;
        if !done.complete {
            let _ = writeln!(
                text,
                "SWEEP INTERRUPTED: {} of {} runs finished and kept in {} (marked interrupted in its .json); run again with --resume to finish",
                done.rows.len(),
                study.runs(),
                csv.display()
            );
        }
        let tracked = done.rows.iter().filter(|r| r.tracked).count();
        let not_ok = done.rows.iter().filter(|r| r.status != "ok").count();
        let _ = writeln!(
            text,
            "{law}: {} runs ({} resumed), tracking held (max |e| < {TRACKING_BOUND} rad) in {tracked}, not ok {not_ok}",
            done.rows.len(),
            done.resumed
        );
        text.push_str(&rows_table(&done.rows));
        if !done.complete {
            break;
        }
    }
    let _ = writeln!(
        text,
        "wall {:.1} s; wrote {}/sweep*.csv{}",
        start.elapsed().as_secs_f64(),
        out.display(),
        if plan.plots && complete {
            " and sweep*.png"
        } else {
            ""
        }
    );
    let exit = if !complete {
        Status::Interrupted.exit_code()
    } else if failed {
        EXIT_FAILED
    } else {
        0
    };
    Ok(Done {
        headline: None,
        text,
        exit,
    })
}

/// `sweep merge DIR`: the parts `{stem}.part-K-of-N.csv` in `dir` into `{stem}.csv`
/// (checked: every run exactly once, one study), its statistics and plot. Exit status
/// [`EXIT_FAILED`] when a run did not end `ok`.
pub fn merge(dir: &Path, stem: &str, plots: bool) -> Result<Done, Error> {
    let m = merge_parts(dir, stem)?;
    let mut text = format!(
        "merged {} parts, {} runs into {}\n{}\n",
        m.parts.len(),
        m.rows.len(),
        m.csv.display(),
        m.stats.table().trim_end()
    );
    crate::report::write_json(&dir.join(format!("{stem}_stats.json")), &m.stats)?;
    if plots && draw(dir, stem, &m.design, &m.rows)? {
        let _ = writeln!(text, "wrote {}", dir.join(format!("{stem}.png")).display());
    }
    let failed = m.rows.iter().any(|r| r.status != "ok");
    Ok(Done {
        headline: None,
        text,
        exit: if failed { EXIT_FAILED } else { 0 },
    })
}

/// The study's plot as `{stem}.png` (a grid of one or two axes, or a Monte-Carlo
/// sample); `false` for a grid of more axes, which has none.
fn draw(out: &Path, stem: &str, design: &Design, rows: &[SweepRow]) -> Result<bool, Error> {
    if design.axes().is_some_and(|a| a.len() > 2) {
        return Ok(false);
    }
    let p = plot(out, design, rows)?;
    let png = out.join(format!("{stem}.png"));
    std::fs::rename(&p, &png).map_err(|e| Error::io(&png, e))?;
    Ok(true)
}

/// A run's values, short.
fn values(r: &SweepRow) -> String {
    r.values
        .iter()
        .map(|x| short(*x))
        .collect::<Vec<_>>()
        .join(", ")
}

/// One line a run: its values, errors per joint, link counts and verdict.
fn rows_table(rows: &[SweepRow]) -> String {
    let joints = |x: &[Option<f64>]| {
        x.iter()
            .map(|e| e.map_or("n/a".to_owned(), |e| format!("{e:.2e}")))
            .collect::<Vec<_>>()
            .join("/")
    };
    let mut text = String::new();
    for r in rows {
        let verdict = if r.status != "ok" {
            r.status.to_uppercase()
        } else if r.tracked {
            "held".into()
        } else if r.max_error.iter().all(Option::is_none) {
            // a run that ends before the tracking window opens (1 s)
            "n/a (ends before 1 s)".into()
        } else {
            "LOST".into()
        };
        let _ = writeln!(
            text,
            "  {:<24} rms {}  max {}  misses {:>6}  dropped {:>6}  corrupted {:>6}  rejected {:>6}  trips {:>3}  {verdict}",
            values(r),
            joints(&r.rms_error),
            joints(&r.max_error),
            r.deadline_misses,
            r.dropped,
            r.corrupted,
            r.rejected,
            r.watchdog_trips,
        );
    }
    text
}
