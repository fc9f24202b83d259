//! The statistics of a study: how many runs tracked, percentiles and CVaR of the
//! worse-joint errors and of the chattering, the worst runs with their values; and the
//! histograms of a Monte-Carlo study.

use std::path::Path;

use serde::Serialize;

use super::sweep::{worst, SweepRow};
use crate::report::plots::{draw, Panel, Series, PALETTE};
use crate::Error;

/// Percentiles and the tail mean of one metric over the runs that produced it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spread {
    /// Runs with a value.
    pub runs: usize,
    /// Median.
    pub p50: Option<f64>,
    /// 95th percentile.
    pub p95: Option<f64>,
    /// 99th percentile.
    pub p99: Option<f64>,
    /// CVaR at 95 %: the mean of the worst 5 % of the values (at least one value).
    pub cvar95: Option<f64>,
    /// Largest.
    pub max: Option<f64>,
}

impl Spread {
    /// The spread of the finite values of `v`.
    pub fn of(v: impl IntoIterator<Item = f64>) -> Spread {
        let mut x: Vec<f64> = v.into_iter().filter(|x| x.is_finite()).collect();
        x.sort_by(f64::total_cmp);
        let n = x.len();
        // nearest-rank percentile: the smallest value with at least p of the runs at or below
        let q = |p: f64| (n > 0).then(|| x[((p * n as f64).ceil() as usize).clamp(1, n) - 1]);
        let tail = (n as f64 * 0.05).ceil().max(1.0) as usize;
        Spread {
            runs: n,
            p50: q(0.50),
            p95: q(0.95),
            p99: q(0.99),
            cvar95: (n > 0).then(|| x[n - tail.min(n)..].iter().sum::<f64>() / tail.min(n) as f64),
            max: x.last().copied(),
        }
    }
}

/// One of the worst runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WorstRun {
    /// Its index.
    pub index: usize,
    /// Its varied values, in key order.
    pub values: Vec<f64>,
    /// Its status.
    pub status: String,
    /// Its worse-joint RMS error (rad; NaN without one).
    pub rms_error: f64,
}

/// What a study's runs say together.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudyStats {
    /// Runs.
    pub runs: usize,
    /// Runs that ended `ok`.
    pub ok: usize,
    /// Runs in which tracking held (see [`super::sweep::TRACKING_BOUND`]).
    pub tracked: usize,
    /// `tracked / runs`.
    pub tracked_share: f64,
    /// Worse-joint RMS error over `t ≥ 5 s` (rad).
    pub rms_error: Spread,
    /// Worse-joint max |e| over `t ≥ 1 s` (rad).
    pub max_error: Spread,
    /// Chattering index: total variation of τ summed over the joints (N m).
    pub chattering: Spread,
    /// The five runs with the largest worse-joint RMS error (those that failed first).
    pub worst: Vec<WorstRun>,
}

impl StudyStats {
    /// The statistics of `rows`.
    pub fn of(rows: &[SweepRow]) -> StudyStats {
        let rms = |r: &SweepRow| worst(&r.rms_error);
        let chatter = |r: &SweepRow| {
            if r.chattering.is_empty() || r.chattering.iter().any(Option::is_none) {
                f64::NAN
            } else {
                r.chattering.iter().flatten().sum()
            }
        };
        let tracked = rows.iter().filter(|r| r.tracked).count();
        let mut order: Vec<&SweepRow> = rows.iter().collect();
        // failed runs (no figure) first, then by error, largest first
        order.sort_by(|a, b| {
            let (x, y) = (rms(a), rms(b));
            match (x.is_nan(), y.is_nan()) {
                (true, false) => std::cmp::Ordering::Less,
                (false, true) => std::cmp::Ordering::Greater,
                _ => y.total_cmp(&x).then(a.index.cmp(&b.index)),
            }
        });
        StudyStats {
            runs: rows.len(),
            ok: rows.iter().filter(|r| r.status == "ok").count(),
            tracked,
            tracked_share: if rows.is_empty() {
                0.0
            } else {
                tracked as f64 / rows.len() as f64
            },
            rms_error: Spread::of(rows.iter().map(rms)),
            max_error: Spread::of(rows.iter().map(|r| worst(&r.max_error))),
            chattering: Spread::of(rows.iter().map(chatter)),
            worst: order
                .into_iter()
                .take(5)
                .map(|r| WorstRun {
                    index: r.index,
                    values: r.values.clone(),
                    status: r.status.clone(),
                    rms_error: rms(r),
                })
                .collect(),
        }
    }

    /// A few lines for the terminal.
    pub fn table(&self) -> String {
        let f = |x: Option<f64>| x.map_or("n/a".to_owned(), |x| format!("{x:.3e}"));
        let line = |name: &str, s: &Spread| {
            format!(
                "  {name:<22} p50 {}  p95 {}  p99 {}  CVaR95 {}  max {}\n",
                f(s.p50),
                f(s.p95),
                f(s.p99),
                f(s.cvar95),
                f(s.max)
            )
        };
        let mut o = format!(
            "{} runs, {} ok, tracking held in {} ({:.1} %)\n",
            self.runs,
            self.ok,
            self.tracked,
            100.0 * self.tracked_share
        );
        o += &line("RMS e, worse joint", &self.rms_error);
        o += &line("max |e|, worse joint", &self.max_error);
        o += &line("chattering Σ|Δτ|", &self.chattering);
        for w in &self.worst {
            let v: Vec<String> = w.values.iter().map(|x| super::sweep::short(*x)).collect();
            let rms = if w.rms_error.is_finite() {
                format!("{:.3e}", w.rms_error)
            } else {
                "n/a".to_owned()
            };
            o += &format!(
                "  worst: run {} ({}) {} rms {rms}\n",
                w.index,
                v.join(", "),
                w.status,
            );
        }
        o
    }
}

/// Histograms (as step outlines over 30 bins) of the worse-joint RMS error (log10),
/// max error (log10) and chattering of a study's runs, into `path`.
pub fn histograms(path: &Path, rows: &[SweepRow]) -> Result<(), Error> {
    let series: [(&str, Vec<f64>); 3] = [
        (
            "log10 RMS e, worse joint (rad)",
            rows.iter().map(|r| worst(&r.rms_error).log10()).collect(),
        ),
        (
            "log10 max |e|, worse joint (rad)",
            rows.iter().map(|r| worst(&r.max_error).log10()).collect(),
        ),
        (
            "chattering Σ|Δτ| (N m)",
            rows.iter()
                .map(|r| r.chattering.iter().map(|x| x.unwrap_or(f64::NAN)).sum())
                .collect(),
        ),
    ];
    let outlines: Vec<Vec<(f64, f64)>> = series.iter().map(|(_, v)| outline(v, 30)).collect();
    let panels: Vec<Panel<'_>> = series
        .iter()
        .zip(&outlines)
        .enumerate()
        .map(|(i, ((name, _), pts))| Panel {
            title: format!("{name}: {} runs", rows.len()),
            y_label: "runs".into(),
            log: false,
            series: vec![Series {
                label: (*name).into(),
                color: PALETTE[i],
                points: pts,
                dashed: false,
            }],
            x_label: Some((*name).into()),
        })
        .collect();
    draw(path, &panels)
}

/// The outline of a histogram of the finite values of `v` over `bins` bins.
fn outline(v: &[f64], bins: usize) -> Vec<(f64, f64)> {
    let x: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    let (lo, hi) = x
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &v| (l.min(v), h.max(v)));
    if x.is_empty() {
        return vec![(0.0, 0.0), (1.0, 0.0)];
    }
    let width = if hi > lo {
        (hi - lo) / bins as f64
    } else {
        1.0
    };
    let mut count = vec![0usize; bins];
    for v in &x {
        let b = (((v - lo) / width) as usize).min(bins - 1);
        count[b] += 1;
    }
    let mut pts = vec![(lo, 0.0)];
    for (b, c) in count.iter().enumerate() {
        let (a, z) = (lo + b as f64 * width, lo + (b + 1) as f64 * width);
        pts.push((a, *c as f64));
        pts.push((z, *c as f64));
    }
    pts.push((lo + bins as f64 * width, 0.0));
    pts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_and_cvar_by_nearest_rank() {
        let s = Spread::of((1..=100).map(f64::from));
        assert_eq!(
            (s.p50, s.p95, s.p99, s.max),
            (Some(50.0), Some(95.0), Some(99.0), Some(100.0))
        );
        // the worst 5 % of 1..=100: 96..=100, mean 98
        assert_eq!(s.cvar95, Some(98.0));
        let one = Spread::of([f64::NAN, 2.0]);
        assert_eq!((one.runs, one.p99, one.cvar95), (1, Some(2.0), Some(2.0)));
        assert_eq!(Spread::of([]).p50, None);
    }
}
