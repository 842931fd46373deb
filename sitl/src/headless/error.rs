//! [`RunError`]: why a headless run or study (runner, `compare`, `sweep`, their figures) failed.
//!
//! Owns the error type and its messages (the CLI prints them after `octolink: error: `, see
//! `sitl/src/main.rs`). May use the error types of [`crate::headless::scenario`],
//! [`crate::headless::plot`], [`crate::physics::plant`] and the firmware's estimator only.

use std::fmt;
use std::path::{Path, PathBuf};

use crate::headless::plot::PlotError;
use crate::headless::scenario::ScenarioError;
use crate::physics::plant::PlantError;
use firmware::control::estimator::EstimatorError;

/// Why a headless run, sweep or comparison failed.
#[derive(Debug)]
pub enum RunError {
    /// The scenario (or one derived from it) is invalid.
    Scenario(ScenarioError),
    /// The plant refused the scenario's parameters or initial state.
    Plant(PlantError),
    /// The control stack could not be built (invalid estimator parameters).
    Control(EstimatorError),
    /// Creating a directory or writing a file failed.
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Drawing a figure failed.
    Plot(PlotError),
    /// A run recorded nothing (a study needs its last sample).
    NoSamples,
}

impl RunError {
    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Scenario(e) => write!(f, "{e}"),
            Self::Plant(e) => write!(f, "plant: {e:?}"),
            Self::Control(e) => write!(f, "estimator: {e}"),
            Self::Io { path, source } => write!(f, "{}: {source}", path.display()),
            Self::Plot(e) => write!(f, "{e}"),
            Self::NoSamples => f.write_str("no samples"),
        }
    }
}

impl std::error::Error for RunError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Scenario(e) => Some(e),
            Self::Plant(e) => Some(e),
            Self::Control(_) | Self::NoSamples => None,
            Self::Io { source, .. } => Some(source),
            Self::Plot(e) => Some(e),
        }
    }
}

impl From<ScenarioError> for RunError {
    fn from(e: ScenarioError) -> Self {
        Self::Scenario(e)
    }
}

impl From<PlantError> for RunError {
    fn from(e: PlantError) -> Self {
        Self::Plant(e)
    }
}

impl From<PlotError> for RunError {
    fn from(e: PlotError) -> Self {
        Self::Plot(e)
    }
}
