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
                .filter(|p| p.1.is_finite());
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

/// Every `k`-th point so that a curve has at most `max` points.
pub fn thin(points: Vec<(f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    let k = points.len().div_ceil(max.max(1)).max(1);
    points.into_iter().step_by(k).collect()
}
