//! The paper's Figures 2–4 from a trace (for any number of joints and parameters), and
//! the comparison overlays.

use std::path::{Path, PathBuf};

use crate::report::plots::{draw, Panel, Series, PALETTE};
use crate::report::Error;
use crate::run::Row;

fn joint<'a>(data: &'a [Vec<(f64, f64)>], name: &str) -> Vec<Series<'a>> {
    (0..data.len())
        .map(|i| Series {
            label: format!("{name}{}", i + 1),
            color: PALETTE[i % PALETTE.len()],
            points: &data[i],
            dashed: false,
        })
        .collect()
}

fn per_joint<'a>(
    names: &[String],
    data: &'a [Vec<Vec<(f64, f64)>>],
    what: &str,
    unit: &str,
    log: bool,
) -> Vec<Panel<'a>> {
    let joints = data.iter().map(Vec::len).min().unwrap_or(0);
    (0..joints)
        .map(|j| Panel {
            title: format!("{what}, joint {}", j + 1),
            y_label: unit.into(),
            log,
            series: names
                .iter()
                .zip(data)
                .enumerate()
                .map(|(k, (name, d))| Series {
                    label: name.clone(),
                    color: PALETTE[k % PALETTE.len()],
                    points: &d[j],
                    dashed: false,
                })
                .collect(),
            x_label: None,
        })
        .collect()
}

fn column(rows: &[Row], f: impl Fn(&Row) -> f64) -> Vec<(f64, f64)> {
    // every row: `draw` reduces each series to what its pixel columns show
    rows.iter().map(|r| (r.t(), f(r))).collect()
}

/// One series a joint of `part` (`Row::e`, `Row::tau`, …).
fn joints(rows: &[Row], part: fn(&Row) -> &[f64]) -> Vec<Vec<(f64, f64)>> {
    let n = rows.first().map_or(0, |r| part(r).len());
    (0..n)
        .map(|i| column(rows, |r| part(r).get(i).copied().unwrap_or(f64::NAN)))
        .collect()
}

/// Writes `fig2_tracking_errors.png`, `fig3_torques.png`, `fig4_parameters.png` into
/// `dir` and returns their paths.
pub fn paper_figures(dir: &Path, rows: &[Row], a_true: &[f64]) -> Result<Vec<PathBuf>, Error> {
    let (fig2, fig3, fig4) = (
        dir.join("fig2_tracking_errors.png"),
        dir.join("fig3_torques.png"),
        dir.join("fig4_parameters.png"),
    );
    // the three figures drawn at once, one thread each
    std::thread::scope(|scope| -> Result<(), Error> {
        let a = scope.spawn(|| errors_figure(&fig2, rows));
        let b = scope.spawn(|| torques_figure(&fig3, rows));
        parameters_figure(&fig4, rows, a_true)?;
        for h in [a, b] {
            h.join()
                .map_err(|_| Error::Output("a figure's thread panicked".into()))??;
        }
        Ok(())
    })?;
    Ok(vec![fig2, fig3, fig4])
}

fn errors_figure(fig2: &Path, rows: &[Row]) -> Result<(), Error> {
    let e = joints(rows, Row::e);
    draw(
        fig2,
        &[
            Panel {
                title: "Figure 2: tracking errors".into(),
                y_label: "e (rad)".into(),
                log: false,
                series: joint(&e, "e"),
                x_label: None,
            },
            Panel {
                title: "tracking errors, log scale".into(),
                y_label: "e".into(),
                log: true,
                series: joint(&e, "e"),
                x_label: None,
            },
        ],
    )
}

fn torques_figure(fig3: &Path, rows: &[Row]) -> Result<(), Error> {
    let tau = joints(rows, Row::tau);
    draw(
        fig3,
        &[Panel {
            title: "Figure 3: control torques".into(),
            y_label: "τ (N m)".into(),
            log: false,
            series: joint(&tau, "τ"),
            x_label: None,
        }],
    )
}

fn parameters_figure(fig4: &Path, rows: &[Row], a_true: &[f64]) -> Result<(), Error> {
    let est = joints(rows, Row::a);
    let (t0, t1) = (
        rows.first().map_or(0.0, |r| r.t()),
        rows.last().map_or(1.0, |r| r.t()),
    );
    let truth: Vec<Vec<(f64, f64)>> = a_true.iter().map(|&a| vec![(t0, a), (t1, a)]).collect();
    let mut series = Vec::new();
    for (i, (est, truth)) in est.iter().zip(&truth).enumerate() {
        // past seven parameters the colours repeat; the line style tells truth apart
        let color = PALETTE[i % PALETTE.len()];
        series.push(Series {
            label: format!("â{}", i + 1),
            color,
            points: est,
            dashed: false,
        });
        series.push(Series {
            label: format!("a{} true", i + 1),
            color,
            points: truth,
            dashed: true,
        });
    }
    draw(
        fig4,
        &[Panel {
            title: "Figure 4: estimated parameters (dashed: true A)".into(),
            y_label: "Â".into(),
            log: false,
            series,
            x_label: None,
        }],
    )
}

/// Overlays of several runs: `compare_errors.png` (log |e| per joint) and
/// `compare_torques.png`.
pub fn compare_figures(dir: &Path, runs: &[(String, &[Row])]) -> Result<Vec<PathBuf>, Error> {
    let e: Vec<Vec<Vec<(f64, f64)>>> = runs.iter().map(|(_, r)| joints(r, Row::e)).collect();
    let tau: Vec<Vec<Vec<(f64, f64)>>> = runs.iter().map(|(_, r)| joints(r, Row::tau)).collect();
    let names: Vec<String> = runs.iter().map(|(n, _)| n.clone()).collect();
    let fe = dir.join("compare_errors.png");
    draw(&fe, &per_joint(&names, &e, "tracking error", "e", true))?;
    let ft = dir.join("compare_torques.png");
    draw(&ft, &per_joint(&names, &tau, "torque", "τ (N m)", false))?;
    Ok(vec![fe, ft])
}

/// `excitation.png`: the eigenvalues of `∫ Yᵀ Y dt` and `∫ W Wᵀ dt` as they grow over
/// the run (log scale, one curve an eigenvalue, smallest first), from
/// [`crate::run::excitation::Excitation::growth`]'s spectra.
pub fn excitation_figure(
    path: &Path,
    spectra: &[crate::run::excitation::Spectrum],
) -> Result<(), Error> {
    let curves = |pick: fn(&crate::run::excitation::Spectrum) -> &Vec<f64>| {
        let q = spectra.first().map_or(0, |s| pick(s).len());
        (0..q)
            .map(|k| {
                spectra
                    .iter()
                    .filter_map(|s| pick(s).get(k).map(|&v| (s.t, v)))
                    // log scale: an eigenvalue at (or rounded below) zero is left out
                    .filter(|&(_, v)| v > 0.0)
                    .collect::<Vec<(f64, f64)>>()
            })
            .collect::<Vec<_>>()
    };
    let (yy, ww) = (curves(|s| &s.yy_eigenvalues), curves(|s| &s.ww_eigenvalues));
    fn series(c: &[Vec<(f64, f64)>]) -> Vec<Series<'_>> {
        c.iter()
            .enumerate()
            .map(|(k, points)| Series {
                label: format!("λ{}", k + 1),
                color: PALETTE[k % PALETTE.len()],
                points,
                dashed: k >= PALETTE.len(),
            })
            .collect()
    }
    draw(
        path,
        &[
            Panel {
                title: "eigenvalues of ∫YᵀY dt (torque regressor), ascending".into(),
                y_label: "λ".into(),
                log: true,
                series: series(&yy),
                x_label: None,
            },
            Panel {
                title: "eigenvalues of ∫WWᵀ dt (energy prediction error), ascending".into(),
                y_label: "λ (J² s)".into(),
                log: true,
                series: series(&ww),
                x_label: None,
            },
        ],
    )
}

/// `convergence.png`: `‖Â(t) − A‖ / ‖Â(0) − A‖` of several runs (log scale), with the
/// 10 % and 1 % lines.
pub fn convergence_figure(
    path: &Path,
    runs: &[crate::run::convergence::Convergence],
) -> Result<(), Error> {
    let end = runs
        .iter()
        .filter_map(|c| c.curve.last().map(|p| p.0))
        .fold(0.0_f64, f64::max);
    let lines: Vec<Vec<(f64, f64)>> = crate::run::convergence::THRESHOLDS
        .iter()
        .map(|&y| vec![(0.0, y), (end, y)])
        .collect();
    let mut series: Vec<Series<'_>> = runs
        .iter()
        .enumerate()
        .map(|(k, c)| Series {
            label: format!("{} ({}, {})", c.scenario, c.model, c.precision),
            color: PALETTE[k % PALETTE.len()],
            // log scale: an exact zero (never met in practice) is left out
            points: &c.curve,
            dashed: false,
        })
        .collect();
    for (line, label) in lines.iter().zip(["10 %", "1 %"]) {
        series.push(Series {
            label: label.into(),
            color: PALETTE[PALETTE.len() - 1],
            points: line,
            dashed: true,
        });
    }
    draw(
        path,
        &[Panel {
            title: "parameter error ‖Â(t) − A‖ / ‖Â(0) − A‖".into(),
            y_label: "relative error".into(),
            log: true,
            series,
            x_label: None,
        }],
    )
}

/// `realtime.png`: histograms (log-count) of the host's send lag after each period's
/// deadline and of the on-time commands' latency, in µs.
pub fn realtime_figure(
    path: &Path,
    rt: &crate::link::realtime::RealtimeStats,
) -> Result<(), Error> {
    /// Counts of `values` (s) in 100 bins from 0 to their maximum, as `(µs, count)`.
    fn histogram(values: &[f64]) -> Vec<(f64, f64)> {
        let max = values.iter().copied().fold(0.0_f64, f64::max).max(1e-6);
        let bins = 100;
        let mut counts = vec![0u64; bins];
        for &v in values {
            let k = ((v / max) * bins as f64).floor() as usize;
            counts[k.min(bins - 1)] += 1;
        }
        counts
            .iter()
            .enumerate()
            .filter(|(_, &c)| c > 0)
            .map(|(k, &c)| ((k as f64 + 0.5) * max / bins as f64 * 1e6, c as f64))
            .collect()
    }
    let (lag, latency) = (histogram(&rt.send_lags), histogram(&rt.latencies));
    fn panel<'a>(title: String, points: &'a [(f64, f64)], label: &str) -> Panel<'a> {
        Panel {
            title,
            y_label: "periods".into(),
            log: true,
            series: vec![Series {
                label: label.into(),
                color: PALETTE[0],
                points,
                dashed: false,
            }],
            x_label: Some("µs".into()),
        }
    }
    draw(
        path,
        &[
            panel(
                format!(
                    "host send lag after each deadline ({} periods, {} host overruns)",
                    rt.periods, rt.host_overruns
                ),
                &lag,
                "send lag",
            ),
            panel(
                format!(
                    "latency of on-time commands ({} on time, {} missed)",
                    rt.on_time, rt.missed
                ),
                &latency,
                "latency",
            ),
        ],
    )
}
