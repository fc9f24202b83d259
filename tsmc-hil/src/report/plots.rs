//! The paper's Figures 2–4 and the comparison overlays, as PNG files.
//!
//! Text is drawn with a font shipped in the repository (DejaVu Sans, `assets/`), through
//! plotters' pure-Rust `ab_glyph` backend, so no system font library is needed.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

use crate::report::Error;

const FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
const SIZE: (u32, u32) = (1200, 800);

/// One curve.
pub struct Series<'a> {
    /// Legend label.
    pub label: String,
    /// Colour.
    pub color: RGBColor,
    /// Points `(t, value)`.
    pub points: &'a [(f64, f64)],
    /// Dashed (for reference values).
    pub dashed: bool,
}

/// One panel: title, axis labels, log scale, curves.
pub struct Panel<'a> {
    /// Title.
    pub title: String,
    /// Y axis label.
    pub y_label: String,
    /// Plot `log10 |value|` instead of the value.
    pub log: bool,
    /// Curves.
    pub series: Vec<Series<'a>>,
    /// X axis label (default `t (s)`).
    pub x_label: Option<String>,
}

/// The colours used for joints, parameters and laws.
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

/// Registers the shipped font with plotters (once).
pub fn ensure_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The shipped font is a valid TrueType file; if registration failed, text would
        // be missing from the plots, not the run.
        let _ = register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

fn err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Output(format!("{}: {e}", path.display()))
}

/// The per-column envelope of `points` (x ascending): `[x0, x1]` split into `columns`
/// equal columns, each column's lowest and highest point kept, in the order they come.
/// A line through them reaches every column's extremes, so the drawing shows every peak
/// a plot of all the points would show at that width.
pub fn envelope(points: &[(f64, f64)], x0: f64, x1: f64, columns: usize) -> Vec<(f64, f64)> {
    if points.len() <= 2 * columns || x1 <= x0 || columns == 0 {
        return points.to_vec();
    }
    let col = |x: f64| (((x - x0) / (x1 - x0) * columns as f64) as usize).min(columns - 1);
    let mut out = Vec::with_capacity(2 * columns);
    let mut i = 0;
    while i < points.len() {
        let c = col(points[i].0);
        let (mut lo, mut hi) = (i, i);
        let mut j = i + 1;
        while j < points.len() && col(points[j].0) == c {
            if points[j].1 < points[lo].1 {
                lo = j;
            }
            if points[j].1 > points[hi].1 {
                hi = j;
            }
            j += 1;
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(points[a]);
        if b != a {
            out.push(points[b]);
        }
        i = j;
    }
    out
}

/// Draws `panels` stacked vertically into a PNG at `path`.
pub fn draw(path: &Path, panels: &[Panel<'_>]) -> Result<(), Error> {
    ensure_font();
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(path, e))?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let tr = |v: f64| {
            if panel.log {
                v.abs().max(1e-12).log10()
            } else {
                v
            }
        };
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for s in &panel.series {
            for &(x, y) in s.points {
                let y = tr(y);
                if x.is_finite() && y.is_finite() {
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
            }
        }
        if x0 > x1 {
            (x0, x1, y0, y1) = (0.0, 1.0, -1.0, 1.0);
        }
        let pad = ((y1 - y0) * 0.05).max(1e-9);
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 24))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
            .map_err(|e| err(path, e))?;
        let y_label = if panel.log {
            format!("log10 |{}|", panel.y_label)
        } else {
            panel.y_label.clone()
        };
        chart
            .configure_mesh()
            .x_desc(panel.x_label.clone().unwrap_or_else(|| "t (s)".into()))
            .y_desc(y_label)
            .label_style(("sans-serif", 16))
            .draw()
            .map_err(|e| err(path, e))?;
        for s in &panel.series {
            let color = s.color;
            let pts = s
                .points
                .iter()
                .map(|&(x, y)| (x, tr(y)))
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect::<Vec<_>>();
            // what the eye sees at this width: each pixel column's lowest and highest
            // sample (a series of 60,000 points is drawn from at most 2 × SIZE.0)
            let pts = envelope(&pts, x0, x1, SIZE.0 as usize);
            let style = color.stroke_width(if s.dashed { 1 } else { 2 });
            if s.dashed {
                chart
                    .draw_series(DashedLineSeries::new(pts, 8, 6, style))
                    .map_err(|e| err(path, e))?
                    .label(s.label.clone())
                    .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color));
            } else {
                chart
                    .draw_series(LineSeries::new(pts, style))
                    .map_err(|e| err(path, e))?
                    .label(s.label.clone())
                    .legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 20, y)], color.stroke_width(3))
                    });
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 16))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| err(path, e))?;
    }
    root.present().map_err(|e| err(path, e))
}

#[cfg(test)]
mod tests {
    use super::envelope;

    /// Every column's extremes survive, whatever the signal (a chattering torque, a
    /// single-sample spike), and nothing is invented.
    #[test]
    fn the_envelope_keeps_every_columns_extremes() {
        let n = 60_000;
        let pts: Vec<(f64, f64)> = (0..n)
            .map(|i| {
                let t = i as f64 * 1e-3;
                let spike = if i == 31_337 { 50.0 } else { 0.0 };
                (
                    t,
                    (t * 7.0).sin() + if i % 2 == 0 { 0.3 } else { -0.3 } + spike,
                )
            })
            .collect();
        let (x0, x1, cols) = (0.0, (n - 1) as f64 * 1e-3, 1200);
        let env = envelope(&pts, x0, x1, cols);
        assert!(env.len() <= 2 * cols);
        assert!(env.iter().all(|p| pts.contains(p)));
        assert!(env.windows(2).all(|w| w[0].0 <= w[1].0), "time order kept");
        let col = |x: f64| (((x - x0) / (x1 - x0) * cols as f64) as usize).min(cols - 1);
        for c in 0..cols {
            let mine: Vec<f64> = pts.iter().filter(|p| col(p.0) == c).map(|p| p.1).collect();
            let kept: Vec<f64> = env.iter().filter(|p| col(p.0) == c).map(|p| p.1).collect();
            let max = |v: &[f64]| v.iter().copied().fold(f64::MIN, f64::max);
            let min = |v: &[f64]| v.iter().copied().fold(f64::MAX, f64::min);
            assert_eq!(
                (max(&mine), min(&mine)),
                (max(&kept), min(&kept)),
                "column {c}"
            );
        }
        assert!(
            env.iter().any(|p| p.1 > 49.0),
            "the one-sample spike is drawn"
        );
    }
}
