//! Parallel sweeps: a grid of scenario overrides, every run's summary metrics, plots.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::run::Progress;
use plotters::prelude::*;
use rayon::prelude::*;
use serde::Serialize;

use super::design::Design;
use crate::report::plots::{draw, Panel, Series, PALETTE};
use crate::run::{Experiment, LinkKind, Summary, Target, Watch};
use crate::scenario::{Scenario, ScenarioError};
use crate::Error;

/// Tracking counts as held when the worse joint's max |e| over t ≥ 1 s stays below this
/// (rad, about 3°): the level at which a pick-and-place task on this arm (1.7 m reach)
/// misses by 5 cm.
pub const TRACKING_BOUND: f64 = 0.05;

/// One axis of a sweep: a scenario field and its values.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Axis {
    /// Dotted field path, e.g. `link.drop`.
    pub key: String,
    /// Values, in order.
    pub values: Vec<f64>,
}

impl Axis {
    /// Parses `key=start:stop:count` (inclusive, evenly spaced) or `key=v1,v2,…`.
    pub fn parse(spec: &str) -> Result<Axis, ScenarioError> {
        let bad = || {
            ScenarioError::new(format!(
                "--vary `{spec}`: expected key=start:stop:count or key=v1,v2,..."
            ))
        };
        let (key, range) = spec.split_once('=').ok_or_else(bad)?;
        let values = if range.contains(':') {
            let parts: Vec<&str> = range.split(':').collect();
            let [a, b, n] = parts.as_slice() else {
                return Err(bad());
            };
            let (a, b): (f64, f64) = (
                a.trim().parse().map_err(|_| bad())?,
                b.trim().parse().map_err(|_| bad())?,
            );
            let n: usize = n.trim().parse().map_err(|_| bad())?;
            if n == 0 {
                return Err(bad());
            }
            if n > MAX_RUNS {
                return Err(ScenarioError::new(format!(
                    "--vary `{spec}`: {n} values, at most {MAX_RUNS} runs a sweep supported"
                )));
            }
            if !(a.is_finite() && b.is_finite()) {
                return Err(bad());
            }
            (0..n)
                .map(|i| {
                    if n == 1 {
                        a
                    } else {
                        a + (b - a) * i as f64 / (n - 1) as f64
                    }
                })
                .collect()
        } else {
            range
                .split(',')
                .map(|v| v.trim().parse().map_err(|_| bad()))
                .collect::<Result<Vec<f64>, _>>()?
        };
        Ok(Axis {
            key: key.trim().to_owned(),
            values,
        })
    }
}

/// A share of a study's runs for one task of a batch scheduler: the runs whose index
/// is `k` modulo `n` (round robin, so every share has the same mix of the design).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct Shard {
    /// This share, `0 ≤ k < n`.
    pub k: usize,
    /// Number of shares.
    pub n: usize,
}

impl Shard {
    /// Parses `K/N`.
    pub fn parse(spec: &str) -> Result<Shard, ScenarioError> {
        let bad = || {
            ScenarioError::field(
                "--shard",
                format!("`{spec}`: expected K/N with 0 ≤ K < N, whole numbers"),
            )
        };
        let (k, n) = spec.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if n == 0 || k >= n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    /// The share of this task: `explicit` (`K/N`) if given; else with `shards = Some(N)`
    /// K from `JOB_COMPLETION_INDEX` (a Kubernetes Indexed Job) or Slurm's task index;
    /// else, inside a Slurm array task, K = `(SLURM_ARRAY_TASK_ID −
    /// SLURM_ARRAY_TASK_MIN) / SLURM_ARRAY_TASK_STEP` and N = `SLURM_ARRAY_TASK_COUNT`
    /// (`--array=0-6:2`: tasks 0, 2, 4, 6 are shares 0–3 of 4); else none. An array of
    /// one task whose id is not 0 (`sbatch --array=K`, a re-run of one task) is refused:
    /// it needs its share named. `env` reads a variable.
    pub fn resolve(
        explicit: Option<&str>,
        shards: Option<usize>,
        env: &dyn Fn(&str) -> Option<String>,
    ) -> Result<Option<Shard>, ScenarioError> {
        if let Some(spec) = explicit {
            return Shard::parse(spec).map(Some);
        }
        let num = |name: &str| -> Result<Option<usize>, ScenarioError> {
            env(name)
                .map(|v| {
                    v.trim().parse::<usize>().map_err(|_| {
                        ScenarioError::field(name, format!("`{v}` is not a whole number ≥ 0"))
                    })
                })
                .transpose()
        };
        // task K of an array `--array=MIN-MAX:STEP` is (ID − MIN) / STEP
        let slurm_k = || -> Result<Option<usize>, ScenarioError> {
            let Some(id) = num("SLURM_ARRAY_TASK_ID")? else {
                return Ok(None);
            };
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let step = num("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
            if step == 0 {
                return Err(ScenarioError::field(
                    "SLURM_ARRAY_TASK_STEP",
                    "is 0: an array's step is a whole number ≥ 1".to_owned(),
                ));
            }
            let from_min = id.checked_sub(min).ok_or_else(|| {
                ScenarioError::field(
                    "SLURM_ARRAY_TASK_ID",
                    format!("{id} is below SLURM_ARRAY_TASK_MIN = {min}"),
                )
            })?;
            if from_min % step != 0 {
                return Err(ScenarioError::field(
                    "SLURM_ARRAY_TASK_ID",
                    format!(
                        "{id} is not MIN + a multiple of STEP ({min} + k·{step}): not a task \
                         of the array Slurm describes"
                    ),
                ));
            }
            Ok(Some(from_min / step))
        };
        let checked = |k: usize, n: usize| {
            if n == 0 || k >= n {
                Err(ScenarioError::field(
                    "--shard",
                    format!("share {k} of {n} from the environment: must be 0 ≤ K < N"),
                ))
            } else {
                Ok(Some(Shard { k, n }))
            }
        };
        match shards {
            Some(n) => {
                let k = match num("JOB_COMPLETION_INDEX")? {
                    Some(k) => k,
                    None => slurm_k()?.ok_or_else(|| {
                        ScenarioError::field(
                            "--shards",
                            "needs JOB_COMPLETION_INDEX or SLURM_ARRAY_TASK_ID in the environment (or use --shard K/N)".to_owned(),
                        )
                    })?,
                };
                checked(k, n)
            }
            None => match (
                num("SLURM_ARRAY_TASK_ID")?,
                slurm_k()?,
                num("SLURM_ARRAY_TASK_COUNT")?,
            ) {
                (Some(id), Some(_), Some(1)) if id != 0 => {
                    // `sbatch --array=K` to re-run task K: an array of one task, which
                    // would run the whole study as one part beside the others
                    Err(ScenarioError::field(
                        "SLURM_ARRAY_TASK_ID",
                        format!(
                            "{id} in an array of one task: a task of a study run again needs \
                             its share named (--shard K/N; deploy/slurm: SHARD=K/N), else it \
                             would run the whole study as one part"
                        ),
                    ))
                }
                (_, Some(k), Some(n)) => checked(k, n),
                _ => Ok(None),
            },
        }
    }

    /// Whether run `index` is in this share.
    pub fn holds(self, index: usize) -> bool {
        index % self.n == self.k
    }

    /// The part file's name for the study file `sweep{suffix}.csv`.
    pub fn file_name(self, stem: &str) -> String {
        format!("{stem}.part-{:05}-of-{:05}.csv", self.k, self.n)
    }
}

/// The most runs one sweep may have; a larger grid is refused with its count.
pub const MAX_RUNS: usize = 1_000_000;

/// What one run of a sweep reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepRow {
    /// The run's index in the grid (first axis slowest).
    pub index: usize,
    /// The axis values of this run, in axis order.
    pub values: Vec<f64>,
    /// How the run ended ([`crate::run::status::Status`] name), or `failed` when it could
    /// not be made (a bad value, a panic).
    pub status: String,
    /// RMS error over t ≥ 5 s, per joint (rad); `None` without data.
    pub rms_error: Vec<Option<f64>>,
    /// Max |e| over t ≥ 1 s, per joint (rad).
    pub max_error: Vec<Option<f64>>,
    /// Total variation of τ, per joint (N m).
    pub chattering: Vec<Option<f64>>,
    /// Commands that missed their deadline.
    pub deadline_misses: u64,
    /// Frames dropped by injection.
    pub dropped: u64,
    /// Frames corrupted by injection.
    pub corrupted: u64,
    /// Frames rejected by node or host (CRC, COBS, …).
    pub rejected: u64,
    /// Corrupted frames accepted anyway (must be 0).
    pub corrupted_accepted: u64,
    /// Watchdog trips.
    pub watchdog_trips: u64,
    /// Non-finite samples.
    pub non_finite: usize,
    /// Max |e| stayed below [`TRACKING_BOUND`].
    pub tracked: bool,
    /// Why the run could not be made, if it could not.
    pub error: Option<String>,
}

impl SweepRow {
    fn of(index: usize, values: Vec<f64>, s: &Summary) -> SweepRow {
        let l = s.link_stats.clone().unwrap_or_default();
        let per_joint = |f: fn(&crate::run::metrics::JointMetrics) -> Option<f64>| {
            s.joints.iter().map(f).collect::<Vec<_>>()
        };
        let max_error = per_joint(|j| j.max_abs_error_after_1s);
        SweepRow {
            index,
            values,
            status: s.outcome.status.name().to_owned(),
            rms_error: per_joint(|j| j.rms_error_after_5s),
            chattering: per_joint(|j| j.torque_total_variation),
            deadline_misses: l.deadline_misses,
            dropped: l.dropped,
            corrupted: l.corrupted,
            rejected: l.node_decode_errors + l.host_decode_errors,
            corrupted_accepted: l.corrupted_accepted,
            watchdog_trips: l.watchdog_trips,
            non_finite: s.non_finite_samples,
            tracked: s.outcome.status == crate::run::status::Status::Ok
                && max_error
                    .iter()
                    .all(|e| e.is_some_and(|e| e < TRACKING_BOUND))
                && s.non_finite_samples == 0,
            max_error,
            error: s.outcome.reason.clone(),
        }
    }

    fn failed(index: usize, values: Vec<f64>, why: String) -> SweepRow {
        SweepRow {
            index,
            values,
            status: "failed".into(),
            rms_error: Vec::new(),
            max_error: Vec::new(),
            chattering: Vec::new(),
            deadline_misses: 0,
            dropped: 0,
            corrupted: 0,
            rejected: 0,
            corrupted_accepted: 0,
            watchdog_trips: 0,
            non_finite: 0,
            tracked: false,
            error: Some(why),
        }
    }
}

/// Every combination of the axes' values (first axis slowest).
pub fn grid(axes: &[Axis]) -> Vec<Vec<f64>> {
    axes.iter().fold(vec![Vec::new()], |acc, axis| {
        acc.into_iter()
            .flat_map(|prefix| {
                axis.values.iter().map(move |&v| {
                    let mut p = prefix.clone();
                    p.push(v);
                    p
                })
            })
            .collect()
    })
}

/// `key=v` as an override: whole numbers as integers, so that integer fields (seeds,
/// counts) take them; a non-finite value as TOML spells it (`nan`, `inf`), so that the
/// key's rule refuses it by name.
pub fn setting(key: &str, v: f64) -> String {
    // (a non-finite `v` has a NaN fraction: never taken for a whole number)
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{key}={}", v as i64)
    } else {
        format!("{key}={}", crate::scenario::keys::toml_f64(v))
    }
}

/// One cell of a sweep: the scenario with the cell's values set, run to its end (or
/// its `limit` of wall time). Never panics: a bad value, a failed run or a panic
/// inside it becomes a row with its reason.
pub fn cell(
    text: &str,
    overrides: &[String],
    design: &Design,
    link: LinkKind,
    index: usize,
    values: Vec<f64>,
    limit: Option<Duration>,
) -> SweepRow {
    let mut o = overrides.to_vec();
    for (key, v) in design.keys().iter().zip(&values) {
        o.push(setting(key, *v));
    }
    let watch = Watch {
        progress: &crate::run::NoProgress,
        deadline: limit.map(|l| Instant::now() + l),
        trace: None,
        record: None,
    };
    // no trace needed: one row kept (through the key's rule, as every value is)
    o.push(format!("decimate={}", u32::MAX));
    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let s = Scenario::parse(text, &o)?;
        Experiment::new(s, Target::of(link)?)?.run(&watch)
    }));
    match run {
        Ok(Ok(r)) => SweepRow::of(index, values, &r.summary),
        Ok(Err(e)) => SweepRow::failed(index, values, e.to_string()),
        Err(p) => {
            let why = p
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            SweepRow::failed(index, values, format!("panicked: {why}"))
        }
    }
}

/// Runs the grid in parallel on all cores, in memory. Every run is seeded by its
/// scenario, so the same inputs give the same rows in the same order.
pub fn sweep(
    text: &str,
    overrides: &[String],
    axes: &[Axis],
    link: LinkKind,
    progress: &dyn Progress,
) -> Vec<SweepRow> {
    let design = Design::grid(axes.to_vec());
    let points = design.points();
    progress.set_length(points.len() as u64);
    let done = AtomicU64::new(0);
    points
        .into_par_iter()
        .enumerate()
        .map(|(i, values)| {
            let row = cell(text, overrides, &design, link, i, values, None);
            progress.set_position(done.fetch_add(1, Ordering::Relaxed) + 1);
            row
        })
        .collect()
}

/// A run's wall-clock limit in seconds, checked: > 0 and at most a day; `None` is no
/// limit. A refusal names `field`, as the caller spells it (`--cell-limit` on the
/// command line, `cell_limit` in Python).
pub fn cell_limit(seconds: Option<f64>, field: &str) -> Result<Option<Duration>, ScenarioError> {
    match seconds {
        None => Ok(None),
        Some(x) if x.is_finite() && x > 0.0 && x <= 86_400.0 => {
            Ok(Some(Duration::from_secs_f64(x)))
        }
        Some(x) => Err(ScenarioError::field(
            field,
            format!(
                "{} s given, must be > 0 and ≤ 86400 s",
                crate::scenario::keys::number(x)
            ),
        )),
    }
}

/// What identifies a sweep: the scenario text, the overrides and the axes. A resumed
/// sweep must have the same (checked through the sidecar `sweep.json`).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct SweepId {
    /// FNV-1a hash of the scenario text, the overrides and the axes.
    pub hash: String,
    /// The overrides (the flags and `--set`, then the law).
    pub overrides: Vec<String>,
    /// `key=v1,v2,…` of each axis (or the sampled keys, the run count and the seed).
    pub axes: Vec<String>,
    /// Runs in the study.
    pub runs: usize,
    /// The share of the runs this file holds (`K/N`), when sharded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
    /// The design itself (for `sweep merge`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design: Option<Design>,
    /// `running`, `complete` or `interrupted`.
    pub state: String,
    /// Runs finished and in the CSV.
    pub finished: usize,
}

impl SweepId {
    /// The identity of a sweep of `design` over `text` with `overrides`.
    pub fn of(text: &str, overrides: &[String], design: &Design) -> SweepId {
        let axes_text = design.describe();
        // FNV-1a, 64 bits: stable across builds and platforms (std's hasher is not)
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for part in std::iter::once(text)
            .chain(overrides.iter().map(String::as_str))
            .chain(axes_text.iter().map(String::as_str))
        {
            for b in part.bytes().chain(std::iter::once(0xFF)) {
                h ^= u64::from(b);
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
        SweepId {
            hash: format!("{h:016x}"),
            overrides: overrides.to_vec(),
            axes: axes_text,
            runs: design.runs(),
            shard: None,
            design: Some(design.clone()),
            state: "running".into(),
            finished: 0,
        }
    }
}

/// How a durable sweep ended.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOutcome {
    /// Every row finished (this run and, when resumed, before), by index.
    pub rows: Vec<SweepRow>,
    /// `true` when every run of the grid finished.
    pub complete: bool,
    /// Rows that were already in the file (resumed).
    pub resumed: usize,
}

/// Runs the grid into `csv` durably: each row is appended and flushed as its run
/// finishes, the sidecar `<csv stem>.json` identifies the sweep and says whether it
/// is `running`, `complete` or `interrupted`; an interrupt
/// ([`crate::run::status::request_interrupt`]) lets the runs under way stop, keeps every
/// finished row and marks the sweep `interrupted`. With `resume`, the rows already
/// in `csv` are kept (the sidecar must name the same sweep) and only the missing runs
/// are made. When complete, the file is rewritten in index order: the same bytes as
/// an uninterrupted sweep. `limit` bounds each run's wall time (a run past it is
/// recorded `timed_out`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn sweep_to(
    csv_path: &Path,
    text: &str,
    overrides: &[String],
    design: &Design,
    link: LinkKind,
    how: &super::spec::Durable,
    progress: &dyn Progress,
    on_row: &(dyn Fn(&SweepRow) + Sync),
) -> Result<SweepOutcome, Error> {
    let (shard, resume, limit) = (how.shard, how.resume, how.limit);
    let io = |e: &dyn std::fmt::Display| Error::Output(format!("{}: {e}", csv_path.display()));
    let side = csv_path.with_extension("json");
    let mut id = SweepId::of(text, overrides, design);
    id.shard = shard;
    let joints = joints_of(text, overrides);
    let mut done: Vec<SweepRow> = Vec::new();
    // a resume with nothing to resume (a retried task that had not started) starts
    if resume && !side.exists() && !csv_path.exists() {
        progress.note(&format!(
            "--resume: no {} yet: starting the sweep",
            csv_path.display()
        ));
    } else if resume {
        let old: SweepId = std::fs::read_to_string(&side)
            .map_err(|e| Error::Output(format!("--resume: {}: {e}", side.display())))
            .and_then(|t| {
                serde_json::from_str(&t)
                    .map_err(|e| Error::Output(format!("--resume: {}: {e}", side.display())))
            })?;
        if old.hash != id.hash {
            return Err(Error::Output(format!(
                "--resume: {} describes another sweep (hash {} against {}): same scenario, flags and --vary needed",
                side.display(),
                old.hash,
                id.hash
            )));
        }
        done = read_csv(csv_path, design)?;
    }
    let have: std::collections::HashSet<usize> = done.iter().map(|r| r.index).collect();
    let mine = |i: &usize| shard.is_none_or(|s| s.holds(*i));
    let todo: Vec<(usize, Vec<f64>)> = (0..design.runs())
        .filter(|i| mine(i) && !have.contains(i))
        .map(|i| (i, design.point(i)))
        .collect();
    let expected = (0..design.runs()).filter(mine).count();
    let resumed = done.len();
    write_sidecar(&side, &id)?;
    // rewrite what is kept (a row cut by a crash mid-line is dropped), then append
    write_csv_rows(csv_path, design, joints, &done)?;
    let file = std::fs::OpenOptions::new()
        .append(true)
        .open(csv_path)
        .map_err(|e| io(&e))?;
    let writer = Mutex::new(
        csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(file),
    );
    progress.set_length(expected as u64);
    progress.set_position(resumed as u64);
    let count = AtomicU64::new(resumed as u64);
    let fresh: Vec<Result<Option<SweepRow>, Error>> = todo
        .into_par_iter()
        .map(|(i, values)| {
            if crate::run::status::interrupted() {
                return Ok(None);
            }
            let row = cell(text, overrides, design, link, i, values, limit);
            if row.status == crate::run::status::Status::Interrupted.name() {
                return Ok(None); // not finished: a resume runs it again
            }
            {
                let mut w = writer.lock().map_err(|_| io(&"writer poisoned"))?;
                w.write_record(record(design.keys().len(), joints, &row))
                    .map_err(|e| io(&e))?;
                w.flush().map_err(|e| io(&e))?;
            }
            on_row(&row);
            progress.set_position(count.fetch_add(1, Ordering::Relaxed) + 1);
            Ok(Some(row))
        })
        .collect();
    drop(writer);
    for r in fresh {
        if let Some(row) = r? {
            done.push(row);
        }
    }
    done.sort_by_key(|r| r.index);
    let complete = done.len() == expected;
    id.finished = done.len();
    id.state = if complete { "complete" } else { "interrupted" }.into();
    // in index order, through a temporary name: the file is never half written
    let tmp = csv_path.with_extension("csv.tmp");
    write_csv_rows(&tmp, design, joints, &done)?;
    std::fs::rename(&tmp, csv_path).map_err(|e| io(&e))?;
    write_sidecar(&side, &id)?;
    Ok(SweepOutcome {
        rows: done,
        complete,
        resumed,
    })
}

fn write_sidecar(path: &Path, id: &SweepId) -> Result<(), Error> {
    crate::report::write_json(path, id)
}

/// The number of joints of the sweep's scenario (columns a joint), 0 if it does not
/// parse (every row then failed).
fn joints_of(text: &str, overrides: &[String]) -> usize {
    Scenario::parse(text, overrides).map_or(0, |s| s.arm.joints())
}

const COUNTS: [&str; 6] = [
    "deadline_misses",
    "dropped",
    "corrupted",
    "rejected",
    "corrupted_accepted",
    "watchdog_trips",
];

/// The per-joint metric columns, each named with its window: `rms_e{i}_after_5s` (RMS
/// error over `t ≥ STEADY_FROM`), `max_e{i}_after_1s` (`t ≥ PEAK_FROM`), `chattering{i}`
/// (the whole run), joints from 1.
pub const JOINT_METRICS: [&str; 3] = ["rms_e", "max_e", "chattering"];

/// The column of metric `name` (one of [`JOINT_METRICS`]) for joint `i` (from 1).
pub fn metric_column(name: &str, i: usize) -> String {
    use crate::run::metrics::{PEAK_FROM, STEADY_FROM};
    match name {
        "rms_e" => format!("rms_e{i}_after_{STEADY_FROM}s"),
        "max_e" => format!("max_e{i}_after_{PEAK_FROM}s"),
        _ => format!("{name}{i}"),
    }
}

/// The columns of `sweep.csv`: `index`, the varied keys, `status`, the per-joint
/// metrics ([`metric_column`]), the link counts, `non_finite`, `tracked`, `error`.
pub fn header(keys: &[String], joints: usize) -> Vec<String> {
    let mut header = vec!["index".to_owned()];
    header.extend(keys.iter().cloned());
    header.push("status".into());
    for name in JOINT_METRICS {
        header.extend((1..=joints).map(|i| metric_column(name, i)));
    }
    header.extend(COUNTS.iter().map(|s| (*s).to_owned()));
    for h in ["non_finite", "tracked", "error"] {
        header.push(h.into());
    }
    header
}

/// A row as CSV fields; a missing figure is an empty field (NaN to pandas), never 0.
pub fn record(keys: usize, joints: usize, r: &SweepRow) -> Vec<String> {
    let mut rec = vec![r.index.to_string()];
    rec.extend((0..keys).map(|i| r.values.get(i).map_or(String::new(), |v| v.to_string())));
    rec.push(r.status.clone());
    for v in [&r.rms_error, &r.max_error, &r.chattering] {
        rec.extend((0..joints).map(|i| {
            v.get(i)
                .copied()
                .flatten()
                .map_or(String::new(), |x| x.to_string())
        }));
    }
    for x in [
        r.deadline_misses,
        r.dropped,
        r.corrupted,
        r.rejected,
        r.corrupted_accepted,
        r.watchdog_trips,
    ] {
        rec.push(x.to_string());
    }
    rec.push(r.non_finite.to_string());
    rec.push(r.tracked.to_string());
    rec.push(r.error.clone().unwrap_or_default());
    rec
}

fn write_csv_rows(
    path: &Path,
    design: &Design,
    joints: usize,
    rows: &[SweepRow],
) -> Result<(), Error> {
    write_keyed_rows(path, &design.keys(), joints, rows)
}

/// Writes rows under the columns of [`header`] for `keys`.
pub fn write_keyed_rows(
    path: &Path,
    keys: &[String],
    joints: usize,
    rows: &[SweepRow],
) -> Result<(), Error> {
    let err = |e: &dyn std::fmt::Display| Error::Output(format!("{}: {e}", path.display()));
    let mut w = csv::Writer::from_path(path).map_err(|e| err(&e))?;
    w.write_record(header(keys, joints)).map_err(|e| err(&e))?;
    for r in rows {
        w.write_record(record(keys.len(), joints, r))
            .map_err(|e| err(&e))?;
    }
    w.flush().map_err(|e| err(&e))
}

/// Reads back the rows of a sweep CSV written by
/// [`crate::study::Study::run_into`] (for `--resume`); a
/// last line cut short by a crash is left out, to be run again.
pub fn read_csv(path: &Path, design: &Design) -> Result<Vec<SweepRow>, Error> {
    read_keyed(path, &design.keys())
}

/// [`read_csv`] for the varied `keys`.
pub fn read_keyed(path: &Path, keys: &[String]) -> Result<Vec<SweepRow>, Error> {
    let err = |e: &dyn std::fmt::Display| Error::Output(format!("{}: {e}", path.display()));
    let mut rd = csv::ReaderBuilder::new()
        .flexible(true)
        .from_path(path)
        .map_err(|e| err(&e))?;
    let head: Vec<String> = rd
        .headers()
        .map_err(|e| err(&e))?
        .iter()
        .map(str::to_owned)
        .collect();
    let joints = head.iter().filter(|h| h.starts_with("rms_e")).count();
    let mut rows = Vec::new();
    for rec in rd.records() {
        let Ok(rec) = rec else { continue };
        if rec.len() != head.len() {
            continue; // cut short
        }
        let col = |name: &str| {
            head.iter()
                .position(|h| h == name)
                .and_then(|i| rec.get(i))
                .unwrap_or("")
        };
        let opt = |name: String| col(&name).parse::<f64>().ok();
        let per = |p: &str| (1..=joints).map(|i| opt(metric_column(p, i))).collect();
        let n = |name: &str| col(name).parse::<u64>().unwrap_or(0);
        let Ok(index) = col("index").parse::<usize>() else {
            continue;
        };
        let error = col("error");
        rows.push(SweepRow {
            index,
            values: keys
                .iter()
                .map(|k| opt(k.clone()).unwrap_or(f64::NAN))
                .collect(),
            status: col("status").to_owned(),
            rms_error: per("rms_e"),
            max_error: per("max_e"),
            chattering: per("chattering"),
            deadline_misses: n("deadline_misses"),
            dropped: n("dropped"),
            corrupted: n("corrupted"),
            rejected: n("rejected"),
            corrupted_accepted: n("corrupted_accepted"),
            watchdog_trips: n("watchdog_trips"),
            non_finite: n("non_finite") as usize,
            tracked: col("tracked") == "true",
            error: (!error.is_empty()).then(|| error.to_owned()),
        });
    }
    let mut seen = std::collections::HashSet::new();
    rows.retain(|r| seen.insert(r.index));
    Ok(rows)
}

/// Writes `sweep.csv` from rows in memory.
pub fn write_csv(path: &Path, axes: &[Axis], rows: &[SweepRow]) -> Result<(), Error> {
    write_rows(path, &Design::grid(axes.to_vec()), rows)
}

/// Writes a study's rows as `sweep.csv` (the columns of [`header`]).
pub fn write_rows(path: &Path, design: &Design, rows: &[SweepRow]) -> Result<(), Error> {
    let joints = rows.iter().map(|r| r.rms_error.len()).max().unwrap_or(0);
    write_csv_rows(path, design, joints, rows)
}

/// A value with at most six decimals and no trailing zeros (axis labels).
pub fn short(v: f64) -> String {
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" {
        "0".into()
    } else {
        s.into()
    }
}

/// The largest of per-joint values (NaN when there are none, or any is missing).
pub fn worst(v: &[Option<f64>]) -> f64 {
    crate::run::metrics::worst(v.iter().copied())
}

type Metric = (&'static str, fn(&SweepRow) -> f64, bool);

const METRICS: [Metric; 4] = [
    (
        "RMS error, worse joint (rad)",
        |r| worst(&r.rms_error),
        true,
    ),
    ("max |e|, worse joint (rad)", |r| worst(&r.max_error), true),
    (
        "chattering index, Σ|Δτ| (N m)",
        |r| {
            if r.chattering.is_empty() || r.chattering.iter().any(Option::is_none) {
                f64::NAN
            } else {
                r.chattering.iter().flatten().sum()
            }
        },
        true,
    ),
    ("deadline misses", |r| r.deadline_misses as f64, false),
];

/// One axis: line plots of the four metrics; two axes: heat maps. Returns the file.
pub fn plot(dir: &Path, design: &Design, rows: &[SweepRow]) -> Result<PathBuf, Error> {
    let path = dir.join("sweep.png");
    let Some(axes) = design.axes() else {
        return super::stats::histograms(&path, rows).map(|()| path);
    };
    match axes {
        [a] => {
            let data: Vec<Vec<(f64, f64)>> = METRICS
                .iter()
                .map(|(_, f, _)| rows.iter().map(|r| (r.values[0], f(r))).collect())
                .collect();
            let panels: Vec<Panel<'_>> = METRICS
                .iter()
                .zip(&data)
                .enumerate()
                .map(|(i, ((name, _, log), d))| Panel {
                    title: format!("{name} against {}", a.key),
                    y_label: (*name).into(),
                    log: *log,
                    series: vec![Series {
                        label: (*name).into(),
                        color: PALETTE[i],
                        points: d,
                        dashed: false,
                    }],
                    x_label: Some(a.key.clone()),
                })
                .collect();
            draw(&path, &panels)?;
        }
        [a, b] => heat_maps(&path, a, b, rows)?,
        _ => return Err(Error::Output("plots are drawn for one or two axes".into())),
    }
    Ok(path)
}

fn heat_maps(path: &Path, a: &Axis, b: &Axis, rows: &[SweepRow]) -> Result<(), Error> {
    crate::report::plots::ensure_font();
    let e = |x: DrawingAreaErrorKind<_>| Error::Output(format!("{}: {x}", path.display()));
    let root = BitMapBackend::new(path, (1400, 1000)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let (na, nb) = (a.values.len(), b.values.len());
    for ((name, f, log), area) in METRICS.iter().zip(root.split_evenly((2, 2)).iter()) {
        let tr = |v: f64| if *log { v.max(1e-12).log10() } else { v };
        let vals: Vec<f64> = rows.iter().map(|r| tr(f(r))).collect();
        let finite = vals.iter().copied().filter(|v| v.is_finite());
        let (lo, hi) = finite.fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(v), h.max(v)));
        let span = if hi > lo { hi - lo } else { 1.0 };
        let caption = if *log {
            format!("log10 {name}")
        } else {
            (*name).to_owned()
        };
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("{caption}  [{lo:.2} … {hi:.2}]"),
                ("sans-serif", 18),
            )
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..na as f64, 0.0..nb as f64)
            .map_err(e)?;
        // cell k of an axis spans [k, k+1): label its value at the cell's middle
        let label = |vals: &[f64], x: f64| {
            let k = x - 0.5;
            if (k - k.round()).abs() > 1e-6 {
                return String::new();
            }
            vals.get(k.round() as usize)
                .map_or(String::new(), |v| short(*v))
        };
        let fmt_a = |x: &f64| label(&a.values, *x);
        let fmt_b = |y: &f64| label(&b.values, *y);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(a.key.as_str())
            .y_desc(b.key.as_str())
            .x_labels(2 * na + 1)
            .y_labels(2 * nb + 1)
            .x_label_formatter(&fmt_a)
            .y_label_formatter(&fmt_b)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(e)?;
        let cells = rows.iter().zip(&vals).enumerate().map(|(k, (_, v))| {
            let (i, j) = ((k / nb) as f64, (k % nb) as f64);
            let color = if v.is_finite() {
                let t = (v - lo) / span;
                ViridisRGB::get_color(t)
            } else {
                RGBColor(200, 200, 200)
            };
            Rectangle::new([(i, j), (i + 1.0, j + 1.0)], color.filled())
        });
        chart.draw_series(cells).map_err(e)?;
    }
    root.present().map_err(e)
}
