//! Plot style: the embedded font, the series colours and the two figure layouts (run plots with
//! stacked panels, overlay grids of sweep and compare).
//!
//! May use `plotters` and `std` only.

use std::sync::OnceLock;

use plotters::style::RGBColor;

/// The embedded font (no system fonts are needed or used).
static FONT_BYTES: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");

/// Font family registered by [`ensure_font`] (the embedded DejaVu Sans).
pub const FONT: &str = "sans-serif";

/// plotters rejected the embedded font (a corrupt build; never expected).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FontRejected;

impl std::fmt::Display for FontRejected {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("the embedded font DejaVuSans.ttf was rejected")
    }
}

impl std::error::Error for FontRejected {}

/// Register the embedded font with plotters (once per process).
pub fn ensure_font() -> Result<(), FontRejected> {
    static REGISTERED: OnceLock<Result<(), FontRejected>> = OnceLock::new();
    *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, plotters::style::FontStyle::Normal, FONT_BYTES)
            .map_err(|_| FontRejected)
    })
}

/// The first colours of a figure (red, green, blue, orange, purple, cyan).
pub const SERIES_COLORS: [RGBColor; 6] = [
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
];

/// Colour of line `i` of `n` in one chart: [`SERIES_COLORS`] when they suffice, else plotters'
/// 99-colour palette.
pub fn series_color(i: usize, n: usize) -> RGBColor {
    use plotters::style::{Color, Palette, Palette99};
    if n <= SERIES_COLORS.len() {
        SERIES_COLORS[i]
    } else {
        let (r, g, b) = Palette99::pick(i).to_rgba().rgb();
        RGBColor(r, g, b)
    }
}

/// Layout of a figure; sizes in pixels, font sizes in points.
#[derive(Clone, Copy, Debug)]
pub struct FigureStyle {
    /// Size of one chart, (width, height), px.
    pub chart_px: (u32, u32),
    /// Caption font size.
    pub caption: u32,
    /// Margin around a chart, px.
    pub margin: u32,
    /// Height of the x label area, px.
    pub x_label_area: u32,
    /// Width of the y label area, px.
    pub y_label_area: u32,
    /// Tick label font size (also the legend's).
    pub label: u32,
    /// Axis description font size.
    pub axis_desc: u32,
    /// Colour of the light mesh lines.
    pub light_line: RGBColor,
    /// Length of a legend line, px.
    pub legend_px: i32,
    /// Format y tick labels with [`crate::headless::plot::range::tick_format`].
    pub tick_labels: bool,
}

/// Run plots: 1000 x 560 px panels stacked in one column, light grey mesh, fitted tick labels.
pub const PANEL_STYLE: FigureStyle = FigureStyle {
    chart_px: (1000, 560),
    caption: 24,
    margin: 16,
    x_label_area: 48,
    y_label_area: 96,
    label: 15,
    axis_desc: 18,
    light_line: RGBColor(235, 235, 235),
    legend_px: 24,
    tick_labels: true,
};

/// Overlay grids (sweep, compare): 540 x 340 px charts, no light mesh.
pub const GRID_STYLE: FigureStyle = FigureStyle {
    chart_px: (540, 340),
    caption: 17,
    margin: 10,
    x_label_area: 36,
    y_label_area: 70,
    label: 13,
    axis_desc: 15,
    light_line: RGBColor(255, 255, 255),
    legend_px: 20,
    tick_labels: false,
};
