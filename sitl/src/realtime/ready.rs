//! The ready file (`--ready-file PATH`): JSON telling a test harness where every vehicle listens,
//! written once every vehicle is ready to accept commands (links bound, first tick done), with
//! [`crate::storage::atomic::write_atomic`] (temporary file in the same directory, fsync, rename),
//! so a reader sees no file or the whole file. Schema in `docs/sitl.md` ("Ready file"); fields are
//! only ever added. A stale file at PATH is removed before anything is bound, and the file is
//! removed again when the SITL exits cleanly. May use the standard library, serde and storage.

use serde::Serialize;
use std::io;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

/// One vehicle in the ready file.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ReadyVehicle {
    /// Instance number i.
    pub instance: u32,
    /// MAVLink system id.
    pub sysid: u8,
    /// UDP port a GCS sends to (the swarm port with `--swarm`).
    pub gcs_port: u16,
    /// UDP port an API client (MAVSDK, pymavlink) sends to (the swarm port with `--swarm`).
    pub api_port: u16,
    /// `udp://127.0.0.1:<gcs_port>`: what a GCS connects to.
    pub gcs_url: String,
    /// `udp://127.0.0.1:<api_port>`: what an API client connects to.
    pub api_url: String,
    /// MAVSDK connection string for the API link (`udpout://127.0.0.1:<api_port>`).
    pub mavsdk_url: String,
    /// pymavlink connection string for the API link (`udpout:127.0.0.1:<api_port>`).
    pub pymavlink_url: String,
    /// MAVSDK connection string for the GCS link.
    pub gcs_mavsdk_url: String,
    /// pymavlink connection string for the GCS link.
    pub gcs_pymavlink_url: String,
    /// The instance's data directory, absolute.
    pub data_dir: PathBuf,
    /// Where its ULogs go, absolute.
    pub ulog_dir: PathBuf,
    /// The tlog being written, absolute (`None` with `--no-tlog`).
    pub tlog_path: Option<PathBuf>,
}

/// The swarm endpoint in the ready file.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ReadySwarm {
    /// UDP port.
    pub port: u16,
    /// `udp://HOST:PORT`.
    pub url: String,
    /// MAVSDK connection string (`udpout://HOST:PORT`).
    pub mavsdk_url: String,
    /// pymavlink connection string (`udpout:HOST:PORT`).
    pub pymavlink_url: String,
    /// The system ids served, in instance order.
    pub sysids: Vec<u8>,
}

/// The whole ready file.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ReadyInfo {
    /// The SITL's process id.
    pub pid: u32,
    /// Every vehicle, in instance order.
    pub vehicles: Vec<ReadyVehicle>,
    /// The swarm endpoint, if `--swarm`.
    pub swarm: Option<ReadySwarm>,
    /// Simulated seconds per wall-clock second.
    pub speed_factor: f64,
    /// Physics and control rate, Hz.
    pub rate_hz: f64,
    /// The controller core that flies: "f64" or "f32" (`--core`, docs/scalar.md).
    pub core: &'static str,
}

/// The address a client on this machine sends to for a socket bound at `bound`.
pub fn client_addr(bound: SocketAddr) -> SocketAddr {
    if bound.ip().is_unspecified() {
        let ip = if bound.is_ipv4() {
            std::net::Ipv4Addr::LOCALHOST.into()
        } else {
            std::net::Ipv6Addr::LOCALHOST.into()
        };
        SocketAddr::new(ip, bound.port())
    } else {
        bound
    }
}

/// `(url, mavsdk_url, pymavlink_url)` for a client of the socket bound at `bound`.
pub fn urls(bound: SocketAddr) -> (String, String, String) {
    let a = client_addr(bound);
    (
        format!("udp://{a}"),
        format!("udpout://{a}"),
        format!("udpout:{a}"),
    )
}

/// `path` made absolute against the working directory (not resolving links).
pub fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

/// Refuse a ready file whose directory does not exist (before anything is bound), and remove a
/// stale file left at `path`. The message names the path.
pub fn prepare(path: &Path) -> Result<(), String> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(format!(
            "--ready-file {}: directory {} does not exist",
            path.display(),
            dir.display()
        ));
    }
    if path.file_name().is_none() || path.is_dir() {
        return Err(format!("--ready-file {}: not a file path", path.display()));
    }
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != io::ErrorKind::NotFound => Err(format!(
            "--ready-file {}: cannot remove the old file: {e}",
            path.display()
        )),
        _ => Ok(()),
    }
}

impl ReadyInfo {
    /// The JSON text (pretty, trailing newline).
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).unwrap_or_else(|_| "{}".into());
        s.push('\n');
        s
    }

    /// Write it atomically to `path`, mode 0644.
    pub fn write(&self, path: &Path) -> io::Result<()> {
        crate::storage::atomic::write_atomic(path, self.to_json().as_bytes(), 0o644)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_point_a_local_client_at_the_bound_port() {
        let (u, m, p) = urls("0.0.0.0:40001".parse().unwrap());
        assert_eq!(u, "udp://127.0.0.1:40001");
        assert_eq!(m, "udpout://127.0.0.1:40001");
        assert_eq!(p, "udpout:127.0.0.1:40001");
        let (u, ..) = urls("192.0.2.7:9".parse().unwrap());
        assert_eq!(u, "udp://192.0.2.7:9");
    }

    #[test]
    fn the_file_has_the_documented_keys_and_a_missing_dir_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let info = ReadyInfo {
            pid: 7,
            vehicles: vec![],
            swarm: None,
            speed_factor: 1.0,
            rate_hz: 1000.0,
            core: "f32",
        };
        let path = dir.path().join("ready.json");
        std::fs::write(&path, "stale").unwrap();
        prepare(&path).unwrap();
        assert!(!path.exists(), "a stale file is removed");
        info.write(&path).unwrap();
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        for key in [
            "pid",
            "vehicles",
            "swarm",
            "speed_factor",
            "rate_hz",
            "core",
        ] {
            assert!(v.get(key).is_some(), "{key}");
        }
        assert!(!dir.path().join("ready.json.tmp").exists());
        let e = prepare(&dir.path().join("nope").join("ready.json")).unwrap_err();
        assert!(e.contains("does not exist"), "{e}");
    }
}
