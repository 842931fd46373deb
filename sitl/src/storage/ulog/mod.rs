//! The PX4 ULog writer (<https://docs.px4.io/main/en/dev_log/ulog_file_format.html>): file header
//! (magic, version 1, start timestamp), flag bits ('B'), information ('I': `sys_name`, `ver_sw`,
//! ...), parameters ('P', the whole table at the start; changes later in the data section),
//! formats ('F', one per topic), then the data section: `add_logged` ('A') per topic, data ('D'),
//! logged strings ('L', STATUSTEXTs) and dropouts ('O').
//!
//! [`format`] encodes the messages; [`topics`] defines the topics in PX4's names and fields (and
//! Octolink's own) with the [`topics::Rec`] builder of one sample; [`UlogWriter`] writes a file
//! through a [`FileWriter`] (own thread, bounded queue, the caller never waits on the disk). The
//! header and definitions wait for room in the queue (they must not be lost); data samples that
//! find the queue full are dropped and counted, and the next sample is preceded by a dropout
//! message, as PX4's logger does. Rates and file policy: `docs/logging.md`. May use
//! [`super::writer`], `firmware::params` and the standard library.

pub mod format;
pub mod topics;
pub mod topics_estimation;

use super::writer::{FileWriter, WriterStats};
use firmware::params::{ParamType, Params};
use format::{msg, MsgType};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use topics::{Rec, Topic};

/// `sys_name` written in the information messages.
pub const SYS_NAME: &str = "Octolink";

/// Severity of a logged string (syslog levels, as ULog 'L' messages carry them).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogLevel {
    /// 0 EMERG.
    Emergency = 0,
    /// 1 ALERT.
    Alert = 1,
    /// 2 CRIT.
    Critical = 2,
    /// 3 ERR.
    Error = 3,
    /// 4 WARNING.
    Warning = 4,
    /// 5 NOTICE.
    Notice = 5,
    /// 6 INFO.
    Info = 6,
    /// 7 DEBUG.
    Debug = 7,
}

/// One open ULog file.
pub struct UlogWriter {
    writer: FileWriter,
    path: PathBuf,
    topics: Vec<&'static Topic>,
    dropped_seen: u64,
    lossless: bool,
}

impl UlogWriter {
    /// Create `path` and write the header, flag bits, information `info` (key "char[len] name" is
    /// built from each (name, value) pair), every parameter of `params`, the formats of `topics`
    /// and their add_logged messages (msg_id = index in `topics`). `start_us`: the timestamp of
    /// the header, µs (the clock the data timestamps use).
    pub fn create(
        path: &Path,
        start_us: u64,
        info: &[(&str, &str)],
        params: &Params,
        topics: &[&'static Topic],
    ) -> std::io::Result<Self> {
        let writer = FileWriter::spawn("ulog")?;
        writer.open(path.to_path_buf(), None);
        let mut head = format::file_header(start_us);
        head.extend(format::flag_bits());
        for (k, v) in info {
            head.extend(format::info_string(k, v));
        }
        for i in 0..Params::count() {
            let (Some(def), Some(v)) = (Params::def(i), params.get(i)) else {
                continue;
            };
            head.extend(format::parameter(def.name(), def.ty == ParamType::I32, v));
        }
        for t in topics {
            head.extend(msg(MsgType::Format, t.format_string().as_bytes()));
        }
        for (id, t) in topics.iter().enumerate() {
            head.extend(format::add_logged(0, id as u16, t.name));
        }
        writer.write_blocking(head);
        Ok(Self {
            writer,
            path: path.to_path_buf(),
            topics: topics.to_vec(),
            dropped_seen: 0,
            lossless: false,
        })
    }

    /// Wait for room in the queue instead of dropping samples (offline writers: `octolink run`).
    pub fn set_lossless(&mut self, lossless: bool) {
        self.lossless = lossless;
    }

    fn put(&self, bytes: Vec<u8>) {
        if self.lossless {
            self.writer.write_blocking(bytes);
        } else {
            self.writer.write(bytes);
        }
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The msg_id of `topic` in this file (`None`: not logged).
    pub fn id_of(&self, topic: &Topic) -> Option<u16> {
        self.topics
            .iter()
            .position(|t| t.name == topic.name)
            .map(|i| i as u16)
    }

    /// Log one sample of `topic` (its first field is the timestamp, µs). A sample whose size
    /// does not match the topic's format is refused (`false`); so is an unlogged topic.
    pub fn data(&mut self, topic: &Topic, rec: Rec) -> bool {
        let Some(id) = self.id_of(topic) else {
            return false;
        };
        if rec.len() != topic.size() {
            debug_assert!(
                false,
                "{}: {} bytes, format {}",
                topic.name,
                rec.len(),
                topic.size()
            );
            return false;
        }
        let dropped = self.writer.stats.dropped.load(Ordering::Relaxed);
        if dropped > self.dropped_seen {
            self.dropped_seen = dropped;
            // Duration unknown to the ms: one period per lost sample would overstate; mark 1 ms.
            self.put(format::dropout(1));
        }
        self.put(format::data(id, &rec.into_bytes()));
        true
    }

    /// Log a string (a STATUSTEXT) at `timestamp_us`.
    pub fn log(&mut self, level: LogLevel, timestamp_us: u64, text: &str) {
        self.put(format::logging(level as u8, timestamp_us, text));
    }

    /// Log a parameter change (a 'P' message in the data section).
    pub fn parameter(&mut self, name: &str, is_int: bool, value: f64) {
        self.put(format::parameter(name, is_int, value));
    }

    /// Writer counters (bytes, dropped samples, errors).
    pub fn stats(&self) -> &Arc<WriterStats> {
        &self.writer.stats
    }

    /// Close the file (flush, fsync; waits for the writer thread).
    pub fn close(self) {
        drop(self.writer);
    }
}

#[cfg(test)]
mod tests;
