//! Drawing: a grid of charts, each with labelled lines against a shared x range; non-finite (and
//! far off-chart) points break a line instead of spoiling it or the axis range.
//!
//! May use `plotters`, `std` and the sibling [`super::style`] and [`super::range`].

use std::path::Path;

use plotters::style::RGBColor;

use super::range::{fit_range, tick_format};
use super::style::{ensure_font, series_color, FigureStyle, FONT, GRID_STYLE};
use super::PlotError;

/// Most points drawn per line by [`draw_grid`] (evenly decimated within the x range).
pub const MAX_POINTS: usize = 1500;

/// One labelled line: (x, y) points in order of x.
#[derive(Clone, Debug, Default)]
pub struct Line {
    /// Legend text.
    pub label: String,
    /// Points; non-finite y values leave a gap.
    pub points: Vec<(f64, f64)>,
    /// Colour; `None` = the chart's series colour ([`super::style::series_color`]).
    pub color: Option<RGBColor>,
    /// Draw a filled circle per point instead of a line.
    pub markers: bool,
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

/// Draw `charts` in a grid of `cols` columns into the PNG `path`, over `x_range` (x label
/// `x_label`) in the [`GRID_STYLE`] (540 x 340 pixels per chart); a line keeps at most
/// [`MAX_POINTS`] points in the range (evenly decimated), which keeps the files small.
pub fn draw_grid(
    path: &Path,
    charts: &[Chart],
    cols: usize,
    x_range: (f64, f64),
    x_label: &str,
) -> Result<(), PlotError> {
    draw_figure(
        path,
        charts,
        cols,
        x_range,
        x_label,
        &GRID_STYLE,
        MAX_POINTS,
    )
}

/// Draw `charts` in a grid of `cols` columns into the PNG `path` with `style`, over `x_range`
/// (x label `x_label`), keeping at most `max_points` points per line in the range.
pub fn draw_figure(
    path: &Path,
    charts: &[Chart],
    cols: usize,
    x_range: (f64, f64),
    x_label: &str,
    style: &FigureStyle,
    max_points: usize,
) -> Result<(), PlotError> {
    ensure_font().map_err(|e| PlotError::new(path, e.to_string()))?;
    let draw = || -> Result<(), String> {
        use plotters::prelude::*;
        let cols = cols.max(1);
        let rows = charts.len().div_ceil(cols).max(1);
        let (w, h) = style.chart_px;
        let root = BitMapBackend::new(path, (w * cols as u32, h * rows as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let areas = root.split_evenly((rows, cols));
        for (area, chart) in areas.iter().zip(charts) {
            let (lo, hi) = chart
                .y_range
                .unwrap_or_else(|| fit_range(chart.lines.iter().flat_map(|l| &l.points), x_range));
            let mut c = ChartBuilder::on(area)
                .caption(&chart.title, (FONT, style.caption))
                .margin(style.margin)
                .x_label_area_size(style.x_label_area)
                .y_label_area_size(style.y_label_area)
                .build_cartesian_2d(x_range.0..x_range.1, lo..hi)
                .map_err(|e| e.to_string())?;
            let fmt = tick_format(lo, hi);
            let mut mesh = c.configure_mesh();
            mesh.x_desc(x_label)
                .y_desc(chart.y_label.as_str())
                .label_style((FONT, style.label))
                .axis_desc_style((FONT, style.axis_desc))
                .light_line_style(style.light_line);
            if style.tick_labels {
                mesh.y_label_formatter(&fmt);
            }
            mesh.draw().map_err(|e| e.to_string())?;
            let n = chart.lines.len();
            for (i, line) in chart.lines.iter().enumerate() {
                let color = line.color.unwrap_or_else(|| series_color(i, n));
                let legend = style.legend_px;
                if line.markers {
                    let pts = line.points.iter().filter(|(_, y)| y.is_finite());
                    c.draw_series(pts.map(|p| Circle::new(*p, 5, color.filled())))
                        .map_err(|e| e.to_string())?
                        .label(line.label.as_str())
                        .legend(move |(x, y)| Circle::new((x + legend / 2, y), 5, color.filled()));
                    continue;
                }
                let mut labelled = false;
                for seg in segments(line, x_range, lo, hi, max_points) {
                    let drawn = c
                        .draw_series(LineSeries::new(seg, color.stroke_width(2)))
                        .map_err(|e| e.to_string())?;
                    if !labelled {
                        drawn.label(line.label.as_str()).legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + legend, y)], color.stroke_width(3))
                        });
                        labelled = true;
                    }
                }
            }
            if n > 0 {
                c.configure_series_labels()
                    .position(SeriesLabelPosition::UpperRight)
                    .label_font((FONT, style.label))
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .draw()
                    .map_err(|e| e.to_string())?;
            }
        }
        root.present().map_err(|e| e.to_string())
    };
    draw().map_err(|m| PlotError::new(path, m))
}

/// The points of `line` drawn in `x_range` with the y range `lo..hi`, split into segments at
/// non-finite values and values more than a range height off the chart (the rest clamped).
fn segments(
    line: &Line,
    x_range: (f64, f64),
    lo: f64,
    hi: f64,
    max: usize,
) -> Vec<Vec<(f64, f64)>> {
    let in_x = |p: &&(f64, f64)| p.0 >= x_range.0 && p.0 <= x_range.1;
    let stride = line
        .points
        .iter()
        .filter(in_x)
        .count()
        .div_ceil(max.max(1))
        .max(1);
    let mut segments: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for &(x, y) in line.points.iter().filter(in_x).step_by(stride) {
        if y.is_finite() && y >= lo - (hi - lo) && y <= hi + (hi - lo) {
            if let Some(s) = segments.last_mut() {
                s.push((x, y.clamp(lo, hi)));
            }
        } else if segments.last().is_some_and(|s| !s.is_empty()) {
            segments.push(Vec::new());
        }
    }
    segments.retain(|s| !s.is_empty());
    segments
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
            ..Line::default()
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

    #[test]
    fn segments_break_at_gaps() {
        let line = Line {
            points: vec![
                (0.0, 0.0),
                (1.0, f64::NAN),
                (2.0, 1.0),
                (3.0, 1.0),
                (4.0, 99.0),
            ],
            ..Line::default()
        };
        let s = segments(&line, (0.0, 4.0), 0.0, 1.0, MAX_POINTS);
        assert_eq!(s, vec![vec![(0.0, 0.0)], vec![(2.0, 1.0), (3.0, 1.0)]]);
    }
}
