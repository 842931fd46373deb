//! The data directory of one vehicle instance (PX4 keeps `build/.../rootfs/<i>`): by default
//! `./octolink-data/<instance>` (`--data-dir DIR` moves the root: instance i uses `DIR/<i>`).
//!
//! ```text
//! <root>/<i>/
//!   params                 the changed parameters (storage::params), crash-safe
//!   mavlink-signing.bin    the signing record (mavlink::signing::store)
//!   log/                   ULogs: log/<YYYY-MM-DD_HH-MM-SS>_<n>.ulg (storage::ulog)
//!   tlog/                  telemetry logs: tlog/<YYYY-MM-DD_HH-MM-SS>.tlog (storage::tlog)
//! ```
//! Directories are created mode 0700. Layout and decisions: `docs/storage.md`. May use the
//! standard library and [`super::atomic`].

use super::atomic::create_dir;
use std::io;
use std::path::{Path, PathBuf};

/// Default root of the per-instance data directories (relative to the working directory).
pub const DEFAULT_ROOT: &str = "octolink-data";
/// Name of the parameter file.
pub const PARAMS_FILE: &str = "params";
/// Name of the ULog directory.
pub const LOG_DIR: &str = "log";
/// Name of the telemetry-log directory.
pub const TLOG_DIR: &str = "tlog";

/// One instance's data directory.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DataDir {
    dir: PathBuf,
}

impl DataDir {
    /// The data directory of instance `instance` under `root` (`root/<instance>`).
    pub fn for_instance(root: &Path, instance: u16) -> Self {
        Self {
            dir: root.join(instance.to_string()),
        }
    }

    /// A data directory at exactly `dir`.
    pub fn at(dir: PathBuf) -> Self {
        Self { dir }
    }

    /// The directory itself.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// The parameter file.
    pub fn params_path(&self) -> PathBuf {
        self.dir.join(PARAMS_FILE)
    }

    /// The ULog directory.
    pub fn log_dir(&self) -> PathBuf {
        self.dir.join(LOG_DIR)
    }

    /// The telemetry-log directory.
    pub fn tlog_dir(&self) -> PathBuf {
        self.dir.join(TLOG_DIR)
    }

    /// Create the directory, `log/` and `tlog/` (mode 0700) if missing.
    pub fn create(&self) -> io::Result<()> {
        create_dir(&self.log_dir(), 0o700)?;
        create_dir(&self.tlog_dir(), 0o700)
    }
}

/// UTC calendar time of `unix_s` as `YYYY-MM-DD_HH-MM-SS` (file names; civil-from-days of Howard
/// Hinnant's date algorithms).
pub fn utc_stamp(unix_s: u64) -> String {
    let days = (unix_s / 86_400) as i64;
    let secs = unix_s % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}_{:02}-{:02}-{:02}",
        secs / 3600,
        (secs / 60) % 60,
        secs % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout() {
        let d = DataDir::for_instance(Path::new("octolink-data"), 3);
        assert_eq!(d.path(), Path::new("octolink-data/3"));
        assert_eq!(d.params_path(), Path::new("octolink-data/3/params"));
        assert_eq!(d.log_dir(), Path::new("octolink-data/3/log"));
        assert_eq!(d.tlog_dir(), Path::new("octolink-data/3/tlog"));
    }

    #[test]
    fn stamps() {
        assert_eq!(utc_stamp(0), "1970-01-01_00-00-00");
        // 2024-02-29 12:34:56 UTC.
        assert_eq!(utc_stamp(1_709_210_096), "2024-02-29_12-34-56");
    }
}
