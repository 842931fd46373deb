//! `octolink batch`: Monte Carlo campaigns over a base scenario (docs/batch.md).
//!
//! A campaign file ([`spec::Spec`]) names a base scenario, fixed overrides, per-key dispersions
//! (uniform, normal, list), an optional grid, N samples, a master seed and pass thresholds.
//! Sample k's values are a pure function of (seed, k) ([`sample`]); the samples run on all cores
//! with rayon ([`run`]); `results.csv` holds one row per sample ([`results`]); `report.md` and the
//! PNGs ([`report`]) give histograms, the worst cases with the command that replays each alone
//! ([`replay`]) and the pass rate. [`shard`] splits a campaign for a cluster engine (`plan`,
//! `run --shard i/n`) and merges shards into the bytes a single run writes. [`cli`] is the
//! `octolink batch` command line.
//!
//! May use [`crate::headless::scenario`], [`crate::headless::runner`],
//! [`crate::headless::output`], [`crate::headless::plot`], [`crate::headless::progress`] and
//! `firmware` only.

pub mod cli;
pub mod replay;
pub mod report;
pub mod results;
pub mod run;
pub mod sample;
pub mod shard;
pub mod spec;
#[cfg(test)]
mod tests;

use std::fmt;
use std::path::{Path, PathBuf};

pub use sample::Campaign;
pub use shard::Shard;
pub use spec::{Dispersion, Spec, Threshold};

/// Why a campaign could not be planned, run, merged or written.
#[derive(Debug)]
pub enum BatchError {
    /// The campaign file is not TOML or has an unknown or mistyped top-level key.
    Parse(String),
    /// A key of the campaign is wrong: `key` is its dotted name (`dispersion.plant.mass_kg`,
    /// `samples`, `threshold[0]`, `scenario`).
    Spec {
        /// Dotted key.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// Shards that do not make one campaign (different specs, gaps, overlaps, bad files).
    Merge(String),
    /// Reading or writing `results.csv` failed.
    Csv {
        /// The file.
        path: PathBuf,
        /// What the csv crate reported.
        message: String,
    },
    /// Creating a directory or reading or writing a file failed.
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Drawing a figure or writing a replayed run failed.
    Output(String),
}

impl BatchError {
    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// Bad input (exit code 2) rather than a failure while running or writing (exit code 1).
    pub fn is_bad_input(&self) -> bool {
        matches!(self, Self::Parse(_) | Self::Spec { .. } | Self::Merge(_))
    }
}

impl fmt::Display for BatchError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Parse(m) => write!(f, "{}", m.trim_end()),
            Self::Spec { key, message } => write!(f, "{key} {message}"),
            Self::Merge(m) => write!(f, "merge: {m}"),
            Self::Csv { path, message } => write!(f, "{}: {message}", path.display()),
            Self::Io { path, source } => write!(f, "{}: {source}", path.display()),
            Self::Output(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for BatchError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}
