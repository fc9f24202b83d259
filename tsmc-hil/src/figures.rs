//! The paper's Figures 2–4 from a trace, and the comparison overlays.

use std::path::{Path, PathBuf};

use crate::plots::{draw, thin, Panel, Series, PALETTE};
use crate::report::ReportError;
use crate::runner::Row;

const MAX_POINTS: usize = 4000;

fn joint<'a>(data: &'a [Vec<(f64, f64)>; 2], name: &str) -> Vec<Series<'a>> {
    (0..2)
        .map(|i| Series {
            label: format!("{name}{}", i + 1),
            color: PALETTE[i],
            points: &data[i],
            dashed: false,
        })
        .collect()
}

fn per_joint<'a>(
    names: &[String],
    data: &'a [[Vec<(f64, f64)>; 2]],
    what: &str,
    unit: &str,
    log: bool,
) -> Vec<Panel<'a>> {
    (0..2)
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
                    color: PALETTE[k % 7],
                    points: &d[j],
                    dashed: false,
                })
                .collect(),
            x_label: None,
        })
        .collect()
}

fn column(rows: &[Row], f: impl Fn(&Row) -> f64) -> Vec<(f64, f64)> {
    thin(rows.iter().map(|r| (r.t, f(r))).collect(), MAX_POINTS)
}

/// Writes `fig2_tracking_errors.png`, `fig3_torques.png`, `fig4_parameters.png` into
/// `dir` and returns their paths.
pub fn paper_figures(
    dir: &Path,
    rows: &[Row],
    a_true: &[f64; 7],
) -> Result<Vec<PathBuf>, ReportError> {
    let e = [column(rows, |r| r.e[0]), column(rows, |r| r.e[1])];
    let tau = [column(rows, |r| r.tau[0]), column(rows, |r| r.tau[1])];
    let fig2 = dir.join("fig2_tracking_errors.png");
    draw(
        &fig2,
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
    )?;
    let fig3 = dir.join("fig3_torques.png");
    draw(
        &fig3,
        &[Panel {
            title: "Figure 3: control torques".into(),
            y_label: "τ (N m)".into(),
            log: false,
            series: joint(&tau, "τ"),
            x_label: None,
        }],
    )?;
    let est: Vec<Vec<(f64, f64)>> = (0..7).map(|i| column(rows, |r| r.a[i])).collect();
    let truth: Vec<Vec<(f64, f64)>> = (0..7)
        .map(|i| {
            let (t0, t1) = (
                rows.first().map_or(0.0, |r| r.t),
                rows.last().map_or(1.0, |r| r.t),
            );
            vec![(t0, a_true[i]), (t1, a_true[i])]
        })
        .collect();
    let mut series = Vec::new();
    for i in 0..7 {
        series.push(Series {
            label: format!("â{}", i + 1),
            color: PALETTE[i],
            points: &est[i],
            dashed: false,
        });
        series.push(Series {
            label: format!("a{} true", i + 1),
            color: PALETTE[i],
            points: &truth[i],
            dashed: true,
        });
    }
    let fig4 = dir.join("fig4_parameters.png");
    draw(
        &fig4,
        &[Panel {
            title: "Figure 4: estimated parameters (dashed: true A)".into(),
            y_label: "Â".into(),
            log: false,
            series,
            x_label: None,
        }],
    )?;
    Ok(vec![fig2, fig3, fig4])
}

/// Overlays of several runs: `compare_errors.png` (log |e| per joint) and
/// `compare_torques.png`.
pub fn compare_figures(dir: &Path, runs: &[(String, &[Row])]) -> Result<Vec<PathBuf>, ReportError> {
    let e: Vec<[Vec<(f64, f64)>; 2]> = runs
        .iter()
        .map(|(_, r)| [column(r, |x| x.e[0]), column(r, |x| x.e[1])])
        .collect();
    let tau: Vec<[Vec<(f64, f64)>; 2]> = runs
        .iter()
        .map(|(_, r)| [column(r, |x| x.tau[0]), column(r, |x| x.tau[1])])
        .collect();
    let names: Vec<String> = runs.iter().map(|(n, _)| n.clone()).collect();
    let fe = dir.join("compare_errors.png");
    draw(&fe, &per_joint(&names, &e, "tracking error", "e", true))?;
    let ft = dir.join("compare_torques.png");
    draw(&ft, &per_joint(&names, &tau, "torque", "τ (N m)", false))?;
    Ok(vec![fe, ft])
}
