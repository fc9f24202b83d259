//! Parallel sweeps: a grid of scenario overrides, every run's summary metrics, plots.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use indicatif::ProgressBar;
use plotters::prelude::*;
use rayon::prelude::*;
use serde::Serialize;

use crate::plots::{draw, Panel, Series, PALETTE};
use crate::report::ReportError;
use crate::runner::{run_with, LinkKind, Summary};
use crate::scenario::{Scenario, ScenarioError};

/// Tracking counts as held when the worse joint's max |e| over t ≥ 1 s stays below this
/// (rad, about 3°): the level at which a pick-and-place task on this arm (1.7 m reach)
/// misses by 5 cm.
pub const TRACKING_BOUND: f64 = 0.05;

/// One axis of a sweep: a scenario field and its values.
#[derive(Debug, Clone, PartialEq)]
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

/// What one run of a sweep reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepRow {
    /// The axis values of this run, in axis order.
    pub values: Vec<f64>,
    /// RMS error over t ≥ 5 s, per joint (rad).
    pub rms_error: Vec<f64>,
    /// Max |e| over t ≥ 1 s, per joint (rad).
    pub max_error: Vec<f64>,
    /// Total variation of τ, per joint (N m).
    pub chattering: Vec<f64>,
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
    fn of(values: Vec<f64>, s: &Summary) -> SweepRow {
        let l = s.link_stats.clone().unwrap_or_default();
        let per_joint = |f: fn(&crate::metrics::JointMetrics) -> f64| -> Vec<f64> {
            s.joints.iter().map(f).collect()
        };
        let max_error = per_joint(|j| j.max_abs_error_after_1s);
        SweepRow {
            values,
            rms_error: per_joint(|j| j.rms_error_after_5s),
            chattering: per_joint(|j| j.torque_total_variation),
            deadline_misses: l.deadline_misses,
            dropped: l.dropped,
            corrupted: l.corrupted,
            rejected: l.node_decode_errors + l.host_decode_errors,
            corrupted_accepted: l.corrupted_accepted,
            watchdog_trips: l.watchdog_trips,
            non_finite: s.non_finite_samples,
            tracked: max_error
                .iter()
                .all(|e| e.is_finite() && *e < TRACKING_BOUND)
                && s.non_finite_samples == 0,
            max_error,
            error: None,
        }
    }

    fn failed(values: Vec<f64>, why: String) -> SweepRow {
        SweepRow {
            values,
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

/// Runs the grid in parallel on all cores. Every run is seeded by its scenario, so the
/// same inputs give the same rows in the same order.
pub fn sweep(
    text: &str,
    overrides: &[String],
    axes: &[Axis],
    link: LinkKind,
    progress: &ProgressBar,
) -> Vec<SweepRow> {
    let points = grid(axes);
    progress.set_length(points.len() as u64);
    let done = AtomicU64::new(0);
    points
        .into_par_iter()
        .map(|values| {
            let mut o = overrides.to_vec();
            for (axis, v) in axes.iter().zip(&values) {
                // whole numbers as integers, so integer fields (seeds, counts) take them
                if v.fract() == 0.0 && v.abs() < 1e15 {
                    o.push(format!("{}={}", axis.key, *v as i64));
                } else {
                    o.push(format!("{}={v:?}", axis.key));
                }
            }
            let row = match Scenario::parse(text, &o) {
                Err(e) => SweepRow::failed(values, e.to_string()),
                Ok(mut s) => {
                    s.decimate = u32::MAX; // no trace needed
                    match run_with(&s, link, &ProgressBar::hidden()) {
                        Ok((r, _)) => SweepRow::of(values, &r.summary),
                        Err(e) => SweepRow::failed(values, e.to_string()),
                    }
                }
            };
            progress.set_position(done.fetch_add(1, Ordering::Relaxed) + 1);
            row
        })
        .collect()
}

/// Writes `sweep.csv`.
pub fn write_csv(path: &Path, axes: &[Axis], rows: &[SweepRow]) -> Result<(), ReportError> {
    let err = |e: csv::Error| ReportError(format!("{}: {e}", path.display()));
    let mut w = csv::Writer::from_path(path).map_err(err)?;
    let mut header: Vec<String> = axes.iter().map(|a| a.key.clone()).collect();
    // one column a joint, for the most joints any row has (a failed run has none)
    let joints = rows.iter().map(|r| r.rms_error.len()).max().unwrap_or(0);
    for name in ["rms_e", "max_e", "chattering"] {
        header.extend((1..=joints).map(|i| format!("{name}{i}")));
    }
    for h in [
        "deadline_misses",
        "dropped",
        "corrupted",
        "rejected",
        "corrupted_accepted",
        "watchdog_trips",
        "non_finite",
        "tracked",
        "error",
    ] {
        header.push(h.into());
    }
    w.write_record(&header).map_err(err)?;
    for r in rows {
        let mut rec: Vec<String> = r.values.iter().map(|v| v.to_string()).collect();
        for v in [&r.rms_error, &r.max_error, &r.chattering] {
            rec.extend((0..joints).map(|i| v.get(i).copied().unwrap_or(f64::NAN).to_string()));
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
        w.write_record(&rec).map_err(err)?;
    }
    w.flush()
        .map_err(|e| ReportError(format!("{}: {e}", path.display())))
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

/// The largest of per-joint values (NaN when there are none, or any is NaN).
pub fn worst(v: &[f64]) -> f64 {
    if v.is_empty() || v.iter().any(|x| x.is_nan()) {
        return f64::NAN;
    }
    v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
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
            if r.chattering.is_empty() {
                f64::NAN
            } else {
                r.chattering.iter().sum()
            }
        },
        true,
    ),
    ("deadline misses", |r| r.deadline_misses as f64, false),
];

/// One axis: line plots of the four metrics; two axes: heat maps. Returns the file.
pub fn plot(dir: &Path, axes: &[Axis], rows: &[SweepRow]) -> Result<PathBuf, ReportError> {
    let path = dir.join("sweep.png");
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
        _ => return Err(ReportError("plots are drawn for one or two axes".into())),
    }
    Ok(path)
}

fn heat_maps(path: &Path, a: &Axis, b: &Axis, rows: &[SweepRow]) -> Result<(), ReportError> {
    crate::plots::ensure_font();
    let e = |x: DrawingAreaErrorKind<_>| ReportError(format!("{}: {x}", path.display()));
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
