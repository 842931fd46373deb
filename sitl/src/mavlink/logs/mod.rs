//! Log download over MAVLink, as PX4's `MavlinkLogHandler`: LOG_REQUEST_LIST -> LOG_ENTRY,
//! LOG_REQUEST_DATA -> LOG_DATA, LOG_REQUEST_END, LOG_ERASE, over the ULogs (`*.ulg`) in the data
//! directory's `log/` (and its one-level subdirectories, PX4's `log/<date>/`).
//!
//! Ids are 0-based in order of modification time (then path), fixed by the scan a list request
//! with `start` 0 makes; LOG_ENTRY and LOG_DATA stream a few per tick ([`ENTRIES_PER_TICK`],
//! [`DATA_PER_TICK`], within the link's room), each LOG_DATA one 90-byte read, so a download
//! never blocks the loop. Data requested past the end gets one LOG_DATA with `count` 0, PX4's
//! end-of-log. Decisions where PX4 is silent: `docs/log-download.md`. May use the wire types.

use crate::mavlink::wire::{Dest, Inbound, Outbound, AUTOPILOT_COMPONENT_ID};
use ::mavlink::dialects::common::{MavMessage, LOG_DATA_DATA, LOG_ENTRY_DATA};
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// Most logs listed (the oldest beyond are not).
pub const MAX_LOGS: usize = 1024;
/// LOG_ENTRY messages per tick at most.
pub const ENTRIES_PER_TICK: usize = 16;
/// LOG_DATA messages per tick at most.
pub const DATA_PER_TICK: usize = 32;
/// Bytes of one LOG_DATA.
pub const LOG_DATA_LEN: usize = 90;

/// One log found by the scan.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LogEntry {
    /// Its file.
    pub path: PathBuf,
    /// Size at the scan, bytes.
    pub size: u32,
    /// Modification time, s since the Unix epoch (UTC).
    pub time_utc: u32,
}

#[derive(Debug)]
struct Listing {
    next: u16,
    last: u16,
    to: Dest,
}

#[derive(Debug)]
struct Sending {
    id: u16,
    ofs: u32,
    remaining: u32,
    to: Dest,
}

/// The log handler of one vehicle.
#[derive(Debug, Default)]
pub struct LogHandler {
    dir: Option<PathBuf>,
    entries: Option<Vec<LogEntry>>,
    listing: Option<Listing>,
    sending: Option<Sending>,
    open: Option<(u16, File)>,
}

impl LogHandler {
    /// A handler for the ULogs under `log_dir` (`None`: no data dir; lists are empty).
    pub fn new(log_dir: Option<PathBuf>) -> Self {
        Self {
            dir: log_dir,
            ..Self::default()
        }
    }

    /// The logs of the last scan (`None`: no list requested since the last end or erase).
    pub fn entries(&self) -> Option<&[LogEntry]> {
        self.entries.as_deref()
    }

    fn scan(&mut self) -> &[LogEntry] {
        let found = self.dir.as_deref().map(scan).unwrap_or_default();
        self.entries.insert(found)
    }

    fn stop(&mut self) {
        self.listing = None;
        self.sending = None;
        self.open = None;
        self.entries = None;
    }

    /// Handle a LOG_* message from `inb` (others are ignored).
    pub fn handle(&mut self, inb: &Inbound, msg: &MavMessage) {
        let for_us = |c: u8| c == 0 || c == AUTOPILOT_COMPONENT_ID;
        let to = inb.reply_dest();
        match msg {
            MavMessage::LOG_REQUEST_LIST(r) if for_us(r.target_component) => {
                if self.entries.is_none() || r.start == 0 {
                    self.open = None;
                    self.scan();
                }
                self.sending = None;
                let count = self.entries.as_ref().map_or(0, Vec::len);
                let top = u16::try_from(count.saturating_sub(1)).unwrap_or(u16::MAX);
                self.listing = Some(Listing {
                    next: r.start.min(top),
                    last: r.end.min(top),
                    to,
                });
            }
            MavMessage::LOG_REQUEST_DATA(r) if for_us(r.target_component) => {
                if self.entries.is_none() {
                    self.scan();
                }
                self.listing = None;
                let size = self
                    .entries
                    .as_ref()
                    .and_then(|e| e.get(usize::from(r.id)))
                    .map(|e| e.size);
                let remaining = size.map_or(0, |s| s.saturating_sub(r.ofs).min(r.count));
                if self.open.as_ref().map(|(id, _)| *id) != Some(r.id) {
                    self.open = None;
                }
                self.sending = Some(Sending {
                    id: r.id,
                    ofs: r.ofs,
                    remaining,
                    to,
                });
            }
            MavMessage::LOG_REQUEST_END(r) if for_us(r.target_component) => self.stop(),
            MavMessage::LOG_ERASE(r) if for_us(r.target_component) => {
                self.stop();
                if let Some(dir) = &self.dir {
                    erase(dir);
                }
            }
            _ => {}
        }
    }

    /// One tick: LOG_ENTRYs and LOG_DATAs due, at most `room` messages (decremented).
    pub fn tick(&mut self, room: &mut usize, out: &mut Vec<Outbound>) {
        let mut n = 0;
        while n < ENTRIES_PER_TICK && *room > 0 {
            let Some(l) = self.listing.as_mut() else {
                break;
            };
            let entries = self.entries.as_deref().unwrap_or(&[]);
            let e = entries.get(usize::from(l.next));
            let entry = LOG_ENTRY_DATA {
                time_utc: e.map_or(0, |e| e.time_utc),
                size: e.map_or(0, |e| e.size),
                id: l.next,
                num_logs: u16::try_from(entries.len()).unwrap_or(u16::MAX),
                last_log_num: l.last,
            };
            out.push(Outbound::msg(l.to, MavMessage::LOG_ENTRY(entry)));
            *room -= 1;
            n += 1;
            if l.next >= l.last {
                self.listing = None;
            } else {
                l.next += 1;
            }
        }
        let mut n = 0;
        while n < DATA_PER_TICK && *room > 0 {
            let Some(s) = self.sending.as_mut() else {
                break;
            };
            let mut data = [0u8; LOG_DATA_LEN];
            let want = usize::try_from(s.remaining)
                .unwrap_or(LOG_DATA_LEN)
                .min(LOG_DATA_LEN);
            let got = if want == 0 {
                0
            } else {
                read_log(
                    &mut self.open,
                    self.entries.as_deref(),
                    s.id,
                    s.ofs,
                    &mut data,
                    want,
                )
            };
            let msg = LOG_DATA_DATA {
                ofs: s.ofs,
                id: s.id,
                count: got as u8,
                data,
            };
            out.push(Outbound::msg(s.to, MavMessage::LOG_DATA(msg)));
            *room -= 1;
            n += 1;
            s.ofs = s.ofs.saturating_add(got as u32);
            s.remaining = s.remaining.saturating_sub(got as u32);
            if got < LOG_DATA_LEN || s.remaining == 0 {
                self.sending = None;
            }
        }
    }
}

/// Read up to `want` bytes of log `id` at `ofs` into `buf` (opening it if needed); 0 on error.
fn read_log(
    open: &mut Option<(u16, File)>,
    entries: Option<&[LogEntry]>,
    id: u16,
    ofs: u32,
    buf: &mut [u8; LOG_DATA_LEN],
    want: usize,
) -> usize {
    if open.is_none() {
        let path = entries
            .and_then(|e| e.get(usize::from(id)))
            .map(|e| &e.path);
        *open = path.and_then(|p| File::open(p).ok()).map(|f| (id, f));
    }
    let Some((_, f)) = open.as_mut() else {
        return 0;
    };
    if f.seek(SeekFrom::Start(u64::from(ofs))).is_err() {
        return 0;
    }
    let mut got = 0;
    while got < want {
        match f.read(buf.get_mut(got..want).unwrap_or(&mut [])) {
            Ok(0) | Err(_) => break,
            Ok(k) => got += k,
        }
    }
    got
}

fn is_ulog(p: &Path) -> bool {
    p.extension().is_some_and(|e| e == "ulg")
}

/// The regular `*.ulg` files directly in `dir` and in its (real, not linked) subdirectories.
fn ulogs(dir: &Path, depth: u8, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        if out.len() >= MAX_LOGS * 4 {
            return;
        }
        let Ok(ft) = e.file_type() else { continue };
        let p = e.path();
        if ft.is_file() && is_ulog(&p) {
            out.push(p);
        } else if ft.is_dir() && depth > 0 {
            ulogs(&p, depth - 1, out);
        }
    }
}

/// The logs under `dir`, oldest first (by modification time, then path), at most [`MAX_LOGS`].
pub fn scan(dir: &Path) -> Vec<LogEntry> {
    let mut paths = Vec::new();
    ulogs(dir, 1, &mut paths);
    let mut found: Vec<LogEntry> = paths
        .into_iter()
        .filter_map(|path| {
            let m = std::fs::metadata(&path).ok()?;
            let size = u32::try_from(m.len()).ok()?;
            let time_utc = m
                .modified()
                .ok()
                .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
                .map_or(0, |d| u32::try_from(d.as_secs()).unwrap_or(u32::MAX));
            Some(LogEntry {
                path,
                size,
                time_utc,
            })
        })
        .collect();
    found.sort_by(|a, b| (a.time_utc, &a.path).cmp(&(b.time_utc, &b.path)));
    let excess = found.len().saturating_sub(MAX_LOGS);
    found.drain(..excess);
    found
}

/// LOG_ERASE: remove every ULog under `dir` and the subdirectories left empty; nothing else.
fn erase(dir: &Path) {
    let mut paths = Vec::new();
    ulogs(dir, 1, &mut paths);
    for p in &paths {
        if let Err(e) = std::fs::remove_file(p) {
            tracing::warn!("LOG_ERASE: {}: {e}", p.display());
        }
    }
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        if e.file_type().is_ok_and(|t| t.is_dir()) {
            // Fails (and is kept) unless empty.
            let _ = std::fs::remove_dir(e.path());
        }
    }
}

#[cfg(test)]
mod tests;
