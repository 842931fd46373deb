//! Overlay figures for `octolink sweep` and `octolink compare`: a grid of charts, each with
//! several labelled lines against time, drawn with the embedded font of [`crate::headless::output`].
//! Non-finite points break a line instead of spoiling the axis range.

use std::path::Path;

use crate::headless::output::{ensure_font, FONT};

/// One labelled line: (x, y) points in order of x.
#[derive(Clone, Debug, Default)]
pub struct Line {
    /// Legend text.
    pub label: String,
    /// Points; non-finite y values leave a gap.
    pub points: Vec<(f64, f64)>,
}

/// One chart of a figure.
#[derive(Clone, Debug, Default)]
pub struct Chart {
    /// Caption.
    pub title: String,
    /// y-axis description with its unit.
    pub y_label: String,
    /// The lines.
    pub lines: Vec<Line>,
    /// Fixed y range; `None` = fit the finite values (padded by 5 %).
    pub y_range: Option<(f64, f64)>,
}

/// Most points drawn per line.
pub const MAX_POINTS: usize = 1500;

const COLORS: [plotters::style::RGBColor; 6] = [
    plotters::style::RGBColor(214, 39, 40),
    plotters::style::RGBColor(44, 160, 44),
    plotters::style::RGBColor(31, 119, 180),
    plotters::style::RGBColor(255, 127, 14),
    plotters::style::RGBColor(148, 103, 189),
    plotters::style::RGBColor(23, 190, 207),
];

fn fit_range(chart: &Chart, x: (f64, f64)) -> (f64, f64) {
    if let Some(r) = chart.y_range {
        return r;
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (px, py) in chart.lines.iter().flat_map(|l| l.points.iter()) {
        if py.is_finite() && *px >= x.0 && *px <= x.1 {
            lo = lo.min(*py);
            hi = hi.max(*py);
        }
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-12 * lo.abs().max(hi.abs()) || span == 0.0 {
        let pad = if hi.abs() > 0.0 { 0.05 * hi.abs() } else { 1.0 };
        return (lo - pad, hi + pad);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// Draw `charts` in a grid of `cols` columns into the PNG `path`, over `x_range` (x label
/// `x_label`). Each chart is 540 x 340 pixels; a line keeps at most [`MAX_POINTS`] points in the
/// range (evenly decimated), which keeps the files small.
pub fn draw_grid(
    path: &Path,
    charts: &[Chart],
    cols: usize,
    x_range: (f64, f64),
    x_label: &str,
) -> Result<(), String> {
    use plotters::prelude::*;
    ensure_font()?;
    let cols = cols.max(1);
    let rows = charts.len().div_ceil(cols).max(1);
    let root = BitMapBackend::new(path, (540 * cols as u32, 340 * rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let areas = root.split_evenly((rows, cols));
    for (area, chart) in areas.iter().zip(charts) {
        let (lo, hi) = fit_range(chart, x_range);
        let mut c = ChartBuilder::on(area)
            .caption(&chart.title, (FONT, 17))
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(70)
            .build_cartesian_2d(x_range.0..x_range.1, lo..hi)
            .map_err(|e| e.to_string())?;
        c.configure_mesh()
            .x_desc(x_label)
            .y_desc(chart.y_label.as_str())
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 15))
            .light_line_style(WHITE)
            .draw()
            .map_err(|e| e.to_string())?;
        let n = chart.lines.len();
        for (i, line) in chart.lines.iter().enumerate() {
            let color = if n <= COLORS.len() {
                COLORS[i]
            } else {
                let (r, g, b) = Palette99::pick(i).to_rgba().rgb();
                RGBColor(r, g, b)
            };
            let mut segments: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            let in_range = line
                .points
                .iter()
                .filter(|(x, _)| *x >= x_range.0 && *x <= x_range.1)
                .count();
            let stride = in_range.div_ceil(MAX_POINTS).max(1);
            for &(x, y) in line
                .points
                .iter()
                .filter(|(x, _)| *x >= x_range.0 && *x <= x_range.1)
                .step_by(stride)
            {
                // Off-chart values break the line too (a diverging estimate).
                if y.is_finite() && y >= lo - (hi - lo) && y <= hi + (hi - lo) {
                    if let Some(s) = segments.last_mut() {
                        s.push((x, y.clamp(lo, hi)));
                    }
                } else if segments.last().is_some_and(|s| !s.is_empty()) {
                    segments.push(Vec::new());
                }
            }
            let mut labelled = false;
            for seg in segments.into_iter().filter(|s| !s.is_empty()) {
                let drawn = c
                    .draw_series(LineSeries::new(seg, color.stroke_width(2)))
                    .map_err(|e| e.to_string())?;
                if !labelled {
                    drawn.label(line.label.as_str()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
                    });
                    labelled = true;
                }
            }
        }
        if n > 0 {
            c.configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .label_font((FONT, 13))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(|e| e.to_string())?;
        }
    }
    root.present().map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_a_png_with_gaps() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("g.png");
        let line = |k: f64| Line {
            label: format!("k = {k}"),
            points: (0..100)
                .map(|i| {
                    let t = i as f64 * 0.1;
                    (t, if i == 50 { f64::NAN } else { (k * t).sin() })
                })
                .collect(),
        };
        let charts = vec![
            Chart {
                title: "a".into(),
                y_label: "N".into(),
                lines: vec![line(1.0), line(2.0)],
                y_range: None,
            },
            Chart {
                title: "b".into(),
                y_label: "N m".into(),
                lines: vec![line(3.0)],
                y_range: Some((-2.0, 2.0)),
            },
        ];
        draw_grid(&path, &charts, 2, (0.0, 10.0), "time [s]").unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    }
}
