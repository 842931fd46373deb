//! Scenario errors: [`ScenarioError`] names the file, the key and what is wrong with its value
//! (the CLI exits with code 2 on one, before writing anything).
//!
//! May use `std` and [`firmware::airframe::PRESET_NAMES`] only.

use std::fmt;
use std::path::{Path, PathBuf};

use firmware::airframe::PRESET_NAMES;

/// What went wrong with a scenario (or airframe) file.
#[derive(Debug)]
pub enum ScenarioErrorKind {
    /// The file could not be read.
    Read(std::io::Error),
    /// TOML syntax, unknown key or wrong type; the message from `toml` names key and line.
    Parse(String),
    /// An airframe spec that is no preset and no readable file.
    UnknownAirframe {
        /// The spec as written.
        spec: String,
        /// Why it could not be read as a file.
        reason: String,
    },
    /// A value out of range; `key` is the dotted key (`plant.mass_kg`, `controller.kp[2]`).
    Invalid {
        /// Dotted key path.
        key: String,
        /// What is wrong, e.g. "must be > 0, got -1".
        message: String,
    },
}

/// A scenario or airframe file that cannot be used; `Display` gives one clear line (or the
/// multi-line `toml` report), prefixed with the file path when there is one.
#[derive(Debug)]
pub struct ScenarioError {
    /// The file concerned, if the scenario came from a file.
    pub path: Option<PathBuf>,
    /// The problem.
    pub kind: ScenarioErrorKind,
}

impl ScenarioError {
    /// The value of `key` is invalid, with what is wrong in `message`.
    pub fn invalid(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            path: None,
            kind: ScenarioErrorKind::Invalid {
                key: key.into(),
                message: message.into(),
            },
        }
    }

    pub(super) fn with_path(mut self, path: &Path) -> Self {
        if self.path.is_none() {
            self.path = Some(path.to_path_buf());
        }
        self
    }

    /// The dotted key of an out-of-range value, if that is the problem.
    pub fn key(&self) -> Option<&str> {
        match &self.kind {
            ScenarioErrorKind::Invalid { key, .. } => Some(key),
            _ => None,
        }
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(p) = &self.path {
            write!(f, "{}: ", p.display())?;
        }
        match &self.kind {
            ScenarioErrorKind::Read(e) => write!(f, "cannot read file: {e}"),
            ScenarioErrorKind::Parse(m) => write!(f, "{}", m.trim_end()),
            ScenarioErrorKind::Invalid { key, message } => write!(f, "{key} {message}"),
            ScenarioErrorKind::UnknownAirframe { spec, reason } => write!(
                f,
                "\"{spec}\" is neither a preset ({}) nor a readable airframe file: {reason}",
                PRESET_NAMES.join(", ")
            ),
        }
    }
}

impl std::error::Error for ScenarioError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.kind {
            ScenarioErrorKind::Read(e) => Some(e),
            _ => None,
        }
    }
}

impl ScenarioError {
    /// Re-home an airframe-file error under the scenario key that named the airframe.
    pub(super) fn in_key(self, key: &str) -> Self {
        let path = self.path.as_ref().map(|p| p.display().to_string());
        let kind = match self.kind {
            ScenarioErrorKind::Invalid {
                key: inner,
                message,
            } => ScenarioErrorKind::Invalid {
                key: key.to_string(),
                message: match path {
                    Some(p) => format!("(airframe file {p}): {inner} {message}"),
                    None => format!("{inner} {message}"),
                },
            },
            ScenarioErrorKind::Parse(m) => ScenarioErrorKind::Invalid {
                key: key.to_string(),
                message: match path {
                    Some(p) => format!("(airframe file {p}): {}", m.trim_end()),
                    None => m,
                },
            },
            ScenarioErrorKind::Read(e) => ScenarioErrorKind::Invalid {
                key: key.to_string(),
                message: format!(
                    "cannot read airframe file{}: {e}",
                    path.map(|p| format!(" {p}")).unwrap_or_default()
                ),
            },
            ScenarioErrorKind::UnknownAirframe { spec, reason } => ScenarioErrorKind::Invalid {
                key: key.to_string(),
                message: format!(
                    "= \"{spec}\" is neither a preset ({}) nor a readable airframe file: {reason}",
                    PRESET_NAMES.join(", ")
                ),
            },
        };
        Self { path: None, kind }
    }
}
