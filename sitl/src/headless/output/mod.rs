//! Results of a headless run: the per-sample [`Recorder`], the time-series CSV, PNG plots like the
//! seed's figures, and `summary.json` ([`Summary`], contract in `docs/architecture.md`).
//!
//! The runner pushes one [`Row`] per controller step. Statistics (max, RMS, final, hover thrust)
//! use every pushed row; the CSV and the plots use every `decimation`-th row (plus the last one).
//!
//! Submodules: [`row`] (the sample), [`recorder`] (rows and statistics), [`summary`]
//! (`summary.json`), [`csv`] (`timeseries.csv`), [`plots`] (the PNGs, drawn by
//! [`crate::headless::plot`]), [`ulog`] (`flight.ulg`, through [`crate::storage::ulog`]). This
//! module owns [`OutputError`]. May use [`crate::headless::plot`], [`crate::storage::ulog`],
//! `serde` and `firmware` only.

pub mod csv;
pub mod plots;
pub mod recorder;
pub mod row;
pub mod summary;
#[cfg(test)]
mod tests;
pub mod ulog;

pub use plots::{ENVIRONMENT_PLOT_FILE, PLOT_FILES};
pub use recorder::{Recorder, HOVER_WINDOW_S};
pub use row::{norm, EnvSample, Row, StepSample};
pub use summary::{EnvironmentSummary, EstimationSummary, RunInfo, Summary, CONTRACT_KEYS};

use std::fmt;
use std::path::{Path, PathBuf};

/// Why writing results failed.
#[derive(Debug)]
pub enum OutputError {
    /// Creating or writing a file failed.
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Drawing a plot failed.
    Plot {
        /// The PNG file.
        path: PathBuf,
        /// What plotters reported.
        message: String,
    },
    /// Nothing was recorded, so there is nothing to plot.
    NoSamples,
}

impl OutputError {
    /// An I/O error on `path`.
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

impl fmt::Display for OutputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io { path, source } => write!(f, "{}: {source}", path.display()),
            Self::Plot { path, message } => {
                write!(f, "{}: cannot draw plot: {message}", path.display())
            }
            Self::NoSamples => write!(f, "no samples recorded"),
        }
    }
}

impl std::error::Error for OutputError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}
