//! The telemetry log (QGroundControl / MAVProxy `.tlog`): every MAVLink frame in and out, each as
//! a big-endian u64 timestamp (µs since the Unix epoch, wall clock) followed by the raw frame
//! bytes, as `pymavlink`'s `mavutil.mavlink_connection(file)` and `mavlogdump.py` read it.
//!
//! One file per start, `tlog/<YYYY-MM-DD_HH-MM-SS>.tlog`, rotated to a new file (`..._<k>.tlog`)
//! at [`MAX_FILE_BYTES`]; at most [`KEEP_FILES`] files are kept per data directory (the oldest are
//! removed when a new one opens), so a vehicle's tlogs never pass `KEEP_FILES * MAX_FILE_BYTES`.
//! Written by a [`FileWriter`]: the link thread never waits on the disk; frames beyond the
//! writer's queue are dropped and counted. May use [`super::writer`] and [`super::datadir`].

use super::datadir::utc_stamp;
use super::writer::{FileWriter, Prune, WriterStats};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// Largest tlog file, bytes, before rotation.
pub const MAX_FILE_BYTES: u64 = 64 * 1024 * 1024;
/// Tlog files kept per data directory.
pub const KEEP_FILES: usize = 8;

struct State {
    bytes: u64,
    part: u32,
}

/// The tlog of one vehicle (both links).
pub struct Tlog {
    dir: PathBuf,
    stem: String,
    writer: FileWriter,
    state: Mutex<State>,
}

impl Tlog {
    /// Start a tlog in `dir` (the data directory's `tlog/`).
    pub fn start(dir: PathBuf) -> std::io::Result<Self> {
        let stem = utc_stamp(super::atomic::unix_s());
        let writer = FileWriter::spawn("tlog")?;
        let t = Self {
            dir,
            stem,
            writer,
            state: Mutex::new(State { bytes: 0, part: 0 }),
        };
        t.open(0);
        Ok(t)
    }

    fn path(&self, part: u32) -> PathBuf {
        if part == 0 {
            self.dir.join(format!("{}.tlog", self.stem))
        } else {
            self.dir.join(format!("{}_{part}.tlog", self.stem))
        }
    }

    fn open(&self, part: u32) {
        self.writer.open(
            self.path(part),
            Some(Prune {
                dir: self.dir.clone(),
                suffix: ".tlog",
                keep: KEEP_FILES,
            }),
        );
    }

    /// The file being written now.
    pub fn current_path(&self) -> PathBuf {
        self.path(self.state.lock().map_or(0, |s| s.part))
    }

    /// Log one raw MAVLink frame now (wall-clock timestamp).
    pub fn frame(&self, frame: &[u8]) {
        let us = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_micros() as u64);
        self.frame_at(us, frame);
    }

    /// Log one raw MAVLink frame with timestamp `unix_us` (µs since the Unix epoch).
    pub fn frame_at(&self, unix_us: u64, frame: &[u8]) {
        let mut rec = Vec::with_capacity(8 + frame.len());
        rec.extend_from_slice(&unix_us.to_be_bytes());
        rec.extend_from_slice(frame);
        let Ok(mut st) = self.state.lock() else {
            return;
        };
        if st.bytes + rec.len() as u64 > MAX_FILE_BYTES {
            st.part += 1;
            st.bytes = 0;
            self.open(st.part);
        }
        st.bytes += rec.len() as u64;
        self.writer.write(rec);
    }

    /// Flush and fsync what was logged so far (at shutdown), waiting at most 2 s.
    pub fn sync(&self) {
        self.writer.sync(std::time::Duration::from_secs(2));
    }

    /// Writer counters (bytes written, frames dropped, errors).
    pub fn stats(&self) -> &Arc<WriterStats> {
        &self.writer.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_are_timestamp_then_frame() {
        let dir = tempfile::tempdir().unwrap();
        let path;
        {
            let t = Tlog::start(dir.path().to_path_buf()).unwrap();
            path = t.current_path();
            t.frame_at(0x0102030405060708, &[0xFD, 1, 2]);
            t.frame_at(9, &[0xFE]);
        }
        let b = std::fs::read(path).unwrap();
        assert_eq!(
            b,
            [1, 2, 3, 4, 5, 6, 7, 8, 0xFD, 1, 2, 0, 0, 0, 0, 0, 0, 0, 9, 0xFE]
        );
    }
}
