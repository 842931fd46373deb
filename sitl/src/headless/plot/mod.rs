//! Plots: the one place that draws PNG figures (run plots, sweep and compare overlays, the
//! ground-effect study).
//!
//! Owns the embedded DejaVu Sans font and its registration ([`style::ensure_font`]), the colours
//! ([`style::series_color`]), the axis-range fitting and tick labels ([`range`]), and the drawing
//! of a grid of charts of segmented, labelled lines ([`draw::draw_figure`]). Knows nothing of
//! scenarios, rows or runs: callers turn their data into [`Chart`]s of [`Line`]s.
//!
//! May use `plotters` and `std` only.

pub mod draw;
pub mod range;
pub mod style;

pub use draw::{draw_figure, draw_grid, Chart, Line, MAX_POINTS};
pub use style::{ensure_font, FigureStyle, FONT, GRID_STYLE, PANEL_STYLE};

use std::fmt;
use std::path::{Path, PathBuf};

/// Drawing a figure failed: the font was rejected or plotters reported an error.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlotError {
    /// The PNG file being drawn.
    pub path: PathBuf,
    /// What went wrong (plotters' message, or the font's).
    pub message: String,
}

impl PlotError {
    /// An error drawing `path`.
    pub fn new(path: &Path, message: impl Into<String>) -> Self {
        Self {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
}

impl fmt::Display for PlotError {
    /// The message alone (the callers name the file where they need to).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for PlotError {}
