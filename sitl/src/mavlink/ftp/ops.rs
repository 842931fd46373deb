//! The FTP operations that touch the disk, one function per opcode, each bounded: a listing
//! reads at most [`MAX_LIST_ENTRIES`] entries, a read at most [`MAX_DATA_LEN`] bytes, the quota
//! walk at most [`USAGE_MAX_ENTRIES`] entries; the CRC32 of a whole file is computed by
//! [`CrcJob`] a chunk per tick. Every path goes through the [`Jail`]. May use the codec and jail.

use super::codec::{errno, Nak, Payload, MAX_DATA_LEN};
use super::jail::{Follow, Jail};
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::Path;

/// Most directory entries one listing considers (sorted by name; the rest are not listed).
pub const MAX_LIST_ENTRIES: usize = 4096;
/// Most entries the quota walk visits; a tree larger than this counts as full.
pub const USAGE_MAX_ENTRIES: usize = 20_000;
/// What one directory costs against the quota, bytes.
pub const DIR_COST_BYTES: u64 = 4096;
/// Bytes of a file the CRC32 job reads per tick.
pub const CRC_BYTES_PER_TICK: usize = 256 * 1024;
/// The recorders' directories at the top of the data dir (ULogs, tlogs): FTP reads them and
/// removes files in them, but does not write, truncate, create or rename anything into them, and
/// they do not count against the quota (the recorders fill them as the vehicle runs).
pub const RECORDER_DIRS: &[&str] = &["log", "tlog"];

/// The top-level entry of the data dir that `path` (absolute, under the root) is in.
fn top_entry<'p>(jail: &Jail, path: &'p Path) -> Option<&'p std::ffi::OsStr> {
    let rel = path.strip_prefix(jail.root()).ok()?;
    rel.components().next().map(|c| c.as_os_str())
}

/// `path` is a recorder directory or inside one.
pub fn in_recorder(jail: &Jail, path: &Path) -> bool {
    top_entry(jail, path).is_some_and(|t| RECORDER_DIRS.iter().any(|d| t == *d))
}

/// `path` is a recorder directory itself.
fn is_recorder_dir(jail: &Jail, path: &Path) -> bool {
    in_recorder(jail, path) && path.parent() == Some(jail.root())
}

/// An open file of a session.
#[derive(Debug)]
pub struct Session {
    /// The file.
    pub file: File,
    /// Its size when opened, bytes (reads and bursts end there, as PX4).
    pub size: u64,
    /// Opened for writing (CreateFile / OpenFileWO) rather than reading.
    pub write: bool,
    /// Bytes this session may still add to the tree (quota minus usage at open).
    pub quota_left: u64,
}

/// Bytes the data dir counts against the quota: [`tree_bytes`] of the root without the
/// [`RECORDER_DIRS`].
pub fn usage(root: &Path) -> u64 {
    tree_bytes(root, true)
}

/// Bytes the tree under `top` holds: file lengths plus [`DIR_COST_BYTES`] per directory, symlinks
/// not followed (`skip_recorders`: without the [`RECORDER_DIRS`] directly under `top`).
/// `u64::MAX` when the walk passes [`USAGE_MAX_ENTRIES`] entries.
pub fn tree_bytes(top: &Path, skip_recorders: bool) -> u64 {
    let mut total = 0u64;
    let mut seen = 0usize;
    let mut stack = vec![top.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in rd.flatten() {
            seen += 1;
            if seen > USAGE_MAX_ENTRIES {
                return u64::MAX;
            }
            let Ok(ft) = e.file_type() else { continue };
            let recorder =
                skip_recorders && dir == top && RECORDER_DIRS.iter().any(|d| e.file_name() == *d);
            if recorder {
                continue;
            }
            if ft.is_dir() {
                total = total.saturating_add(DIR_COST_BYTES);
                stack.push(e.path());
            } else if ft.is_file() {
                total = total.saturating_add(e.metadata().map_or(0, |m| m.len()));
            }
        }
    }
    total
}

fn io(e: std::io::Error) -> Nak {
    Nak::from_io(&e)
}

/// ListDirectory: entries from index `req.offset`, as many as fit ("F<name>\t<size>", "D<name>",
/// "S" for anything else, each NUL-terminated), sorted by name.
pub fn list(jail: &Jail, req: &Payload) -> Result<Payload, Nak> {
    let dir = jail.resolve(req.bytes(), Follow::Target)?.path;
    let meta = std::fs::metadata(&dir).map_err(io)?;
    if !meta.is_dir() {
        return Err(Nak::FailErrno(errno::ENOTDIR));
    }
    let mut entries: Vec<(String, Vec<u8>)> = Vec::new();
    let at_root = dir == jail.root();
    for e in std::fs::read_dir(&dir).map_err(io)?.flatten() {
        if entries.len() >= MAX_LIST_ENTRIES {
            break;
        }
        if at_root && super::jail::is_hidden(&e.file_name()) {
            continue;
        }
        let name = e.file_name().to_string_lossy().into_owned();
        let ft = e.file_type().ok();
        let text = match (e.file_name().to_str(), ft) {
            (Some(n), Some(t)) if t.is_file() => {
                let size = e.metadata().map_or(0, |m| m.len());
                format!("F{n}\t{size}")
            }
            (Some(n), Some(t)) if t.is_dir() => format!("D{n}"),
            _ => "S".to_string(),
        };
        let mut bytes = text.into_bytes();
        if bytes.len() + 1 > MAX_DATA_LEN {
            bytes = b"S".to_vec();
        }
        bytes.push(0);
        entries.push((name, bytes));
    }
    entries.sort();
    let start = usize::try_from(req.offset).unwrap_or(usize::MAX);
    let mut data = Vec::with_capacity(MAX_DATA_LEN);
    for (_, bytes) in entries.iter().skip(start) {
        if data.len() + bytes.len() > MAX_DATA_LEN {
            break;
        }
        data.extend_from_slice(bytes);
    }
    if data.is_empty() && req.offset != 0 {
        return Err(Nak::Eof);
    }
    let mut r = req.ack();
    r.set_data(&data);
    Ok(r)
}

/// A regular file under the root for `raw` (following a last symlink inside the root).
fn regular_file(jail: &Jail, raw: &[u8]) -> Result<std::path::PathBuf, Nak> {
    let r = jail.resolve(raw, Follow::Target)?;
    if r.is_root {
        return Err(Nak::FailErrno(errno::EISDIR));
    }
    let meta = std::fs::metadata(&r.path).map_err(io)?;
    if meta.is_dir() {
        return Err(Nak::FailErrno(errno::EISDIR));
    }
    Ok(r.path)
}

/// OpenFileRO: a read session on an existing regular file; the reply carries its size (u32).
pub fn open_read(jail: &Jail, req: &Payload) -> Result<(Session, Payload), Nak> {
    let path = regular_file(jail, req.bytes())?;
    let file = File::open(&path).map_err(io)?;
    let size = file.metadata().map_err(io)?.len();
    let size32 = u32::try_from(size).map_err(|_| Nak::FailErrno(errno::EFBIG))?;
    let mut r = req.ack();
    r.session = 0;
    r.set_u32(size32);
    let s = Session {
        file,
        size,
        write: false,
        quota_left: 0,
    };
    Ok((s, r))
}

/// CreateFile (`truncate`: emptied, as PX4's O_TRUNC) or OpenFileWO: a write session, created
/// if missing; the reply carries the size at open (u32).
pub fn open_write(
    jail: &Jail,
    req: &Payload,
    truncate: bool,
    quota_bytes: u64,
) -> Result<(Session, Payload), Nak> {
    let r = jail.resolve(req.bytes(), Follow::Target)?;
    if r.is_root || std::fs::metadata(&r.path).is_ok_and(|m| m.is_dir()) {
        return Err(Nak::FailErrno(errno::EISDIR));
    }
    if in_recorder(jail, &r.path) {
        return Err(Nak::FileProtected);
    }
    let used = usage(jail.root());
    let old_len = std::fs::metadata(&r.path).map_or(0, |m| m.len());
    let used_after = if truncate {
        used.saturating_sub(old_len)
    } else {
        used
    };
    let file = OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(truncate)
        .open(&r.path)
        .map_err(io)?;
    let size = file.metadata().map_err(io)?.len();
    let mut reply = req.ack();
    reply.session = 0;
    reply.set_u32(u32::try_from(size).unwrap_or(u32::MAX));
    let s = Session {
        file,
        size,
        write: true,
        quota_left: quota_bytes.saturating_sub(used_after),
    };
    Ok((s, reply))
}

/// Read up to `max` bytes (at most [`MAX_DATA_LEN`]) of `s` at `offset` into `out`'s data.
pub fn read_at(s: &mut Session, offset: u64, max: usize, out: &mut Payload) -> Result<(), Nak> {
    if s.write {
        return Err(Nak::FailErrno(errno::EBADF));
    }
    if offset >= s.size {
        return Err(Nak::Eof);
    }
    s.file.seek(SeekFrom::Start(offset)).map_err(io)?;
    let mut buf = [0u8; MAX_DATA_LEN];
    let want = max.clamp(1, MAX_DATA_LEN);
    let n = s
        .file
        .read(buf.get_mut(..want).unwrap_or(&mut []))
        .map_err(io)?;
    if n == 0 {
        return Err(Nak::Eof);
    }
    out.set_data(buf.get(..n).unwrap_or(&[]));
    Ok(())
}

/// WriteFile: the request's data at its offset, if the quota allows; replies the bytes written.
pub fn write(s: &mut Session, req: &Payload) -> Result<Payload, Nak> {
    if !s.write {
        return Err(Nak::FailErrno(errno::EBADF));
    }
    let data = req.bytes();
    let len_now = s.file.metadata().map_err(io)?.len();
    let end = u64::from(req.offset) + data.len() as u64;
    let growth = end.saturating_sub(len_now);
    if growth > s.quota_left {
        return Err(Nak::FailErrno(errno::ENOSPC));
    }
    s.file
        .seek(SeekFrom::Start(u64::from(req.offset)))
        .map_err(io)?;
    s.file.write_all(data).map_err(io)?;
    s.quota_left -= growth;
    let mut r = req.ack();
    r.set_u32(data.len() as u32);
    Ok(r)
}

/// RemoveFile.
pub fn remove_file(jail: &Jail, req: &Payload) -> Result<Payload, Nak> {
    let r = jail.resolve(req.bytes(), Follow::Entry)?;
    if r.is_root {
        return Err(Nak::FailErrno(errno::EACCES));
    }
    std::fs::remove_file(&r.path).map_err(io)?;
    Ok(req.ack())
}

/// CreateDirectory (counts [`DIR_COST_BYTES`] against the quota).
pub fn create_dir(jail: &Jail, req: &Payload, quota_bytes: u64) -> Result<Payload, Nak> {
    let r = jail.resolve(req.bytes(), Follow::Entry)?;
    if r.is_root {
        return Err(Nak::FileExists);
    }
    if in_recorder(jail, &r.path) {
        return Err(Nak::FileProtected);
    }
    if usage(jail.root()).saturating_add(DIR_COST_BYTES) > quota_bytes {
        return Err(Nak::FailErrno(errno::ENOSPC));
    }
    std::fs::create_dir(&r.path).map_err(io)?;
    Ok(req.ack())
}

/// RemoveDirectory (empty directories only, as rmdir; not the recorders' own).
pub fn remove_dir(jail: &Jail, req: &Payload) -> Result<Payload, Nak> {
    let r = jail.resolve(req.bytes(), Follow::Entry)?;
    if r.is_root {
        return Err(Nak::FailErrno(errno::EACCES));
    }
    if is_recorder_dir(jail, &r.path) {
        return Err(Nak::FileProtected);
    }
    std::fs::remove_dir(&r.path).map_err(io)?;
    Ok(req.ack())
}

/// TruncateFile: set the length of a regular file to `req.offset`, if the quota allows.
pub fn truncate(jail: &Jail, req: &Payload, quota_bytes: u64) -> Result<Payload, Nak> {
    let path = regular_file(jail, req.bytes())?;
    if in_recorder(jail, &path) {
        return Err(Nak::FileProtected);
    }
    let len_now = std::fs::metadata(&path).map_err(io)?.len();
    let growth = u64::from(req.offset).saturating_sub(len_now);
    if growth > 0 && usage(jail.root()).saturating_add(growth) > quota_bytes {
        return Err(Nak::FailErrno(errno::ENOSPC));
    }
    let f = OpenOptions::new().write(true).open(&path).map_err(io)?;
    f.set_len(u64::from(req.offset)).map_err(io)?;
    let mut r = req.ack();
    r.offset = req.offset;
    Ok(r)
}

/// Rename: data is "old\0new\0". Nothing is renamed into a recorder's directory; what leaves
/// one must fit the quota.
pub fn rename(jail: &Jail, req: &Payload, quota_bytes: u64) -> Result<Payload, Nak> {
    let bytes = req.bytes();
    let cut = bytes.iter().position(|b| *b == 0);
    let (old, new) = match cut {
        Some(i) => (
            bytes.get(..i).unwrap_or(&[]),
            bytes.get(i + 1..).unwrap_or(&[]),
        ),
        None => return Err(Nak::FailErrno(errno::EINVAL)),
    };
    let new_end = new.iter().position(|b| *b == 0).unwrap_or(new.len());
    let new = new.get(..new_end).unwrap_or(&[]);
    if old.is_empty() || new.is_empty() {
        return Err(Nak::FailErrno(errno::EINVAL));
    }
    let from = jail.resolve(old, Follow::Entry)?;
    let to = jail.resolve(new, Follow::Entry)?;
    if from.is_root || to.is_root {
        return Err(Nak::FailErrno(errno::EACCES));
    }
    std::fs::symlink_metadata(&from.path).map_err(io)?;
    if in_recorder(jail, &to.path) || is_recorder_dir(jail, &from.path) {
        return Err(Nak::FileProtected);
    }
    if in_recorder(jail, &from.path) {
        // Out of a recorder's directory: it starts counting against the quota.
        let moved = match std::fs::symlink_metadata(&from.path) {
            Ok(m) if m.is_dir() => tree_bytes(&from.path, false).saturating_add(DIR_COST_BYTES),
            Ok(m) if m.is_file() => m.len(),
            _ => 0,
        };
        if usage(jail.root()).saturating_add(moved) > quota_bytes {
            return Err(Nak::FailErrno(errno::ENOSPC));
        }
    }
    std::fs::rename(&from.path, &to.path).map_err(io)?;
    Ok(req.ack())
}

/// PX4's file CRC32 (NuttX `crc32part` from 0: the reflected 0xEDB88320 table, initial value 0,
/// no final inversion), computed incrementally.
#[derive(Clone, Debug, Default)]
pub struct Crc32 {
    // crc32fast keeps the inverted register: PX4's register r from 0 is !state from !0.
    hasher: Option<crc32fast::Hasher>,
}

impl Crc32 {
    /// Add `bytes`.
    pub fn update(&mut self, bytes: &[u8]) {
        self.hasher
            .get_or_insert_with(|| crc32fast::Hasher::new_with_initial(u32::MAX))
            .update(bytes);
    }

    /// The CRC of everything added (0 for nothing).
    pub fn value(&self) -> u32 {
        self.hasher.clone().map_or(0, |h| !h.finalize())
    }
}

/// CalcFileCRC32 in progress: the file, the CRC so far and the request it answers.
#[derive(Debug)]
pub struct CrcJob {
    file: File,
    crc: Crc32,
    /// The request.
    pub req: Payload,
}

impl CrcJob {
    /// Start the CRC of the regular file `req` names.
    pub fn start(jail: &Jail, req: &Payload) -> Result<Self, Nak> {
        let path = regular_file(jail, req.bytes())?;
        let file = File::open(path).map_err(io)?;
        Ok(Self {
            file,
            crc: Crc32::default(),
            req: req.clone(),
        })
    }

    /// Read up to [`CRC_BYTES_PER_TICK`] bytes; the reply once the file is read.
    pub fn step(&mut self) -> Option<Result<Payload, Nak>> {
        let mut buf = vec![0u8; 16 * 1024];
        let mut done = 0usize;
        while done < CRC_BYTES_PER_TICK {
            match self.file.read(&mut buf) {
                Ok(0) => {
                    let mut r = self.req.ack();
                    r.set_u32(self.crc.value());
                    return Some(Ok(r));
                }
                Ok(n) => {
                    self.crc.update(buf.get(..n).unwrap_or(&[]));
                    done += n;
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Some(Err(io(e))),
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// NuttX crc32part, bit by bit.
    fn reference(bytes: &[u8]) -> u32 {
        let mut r = 0u32;
        for b in bytes {
            r ^= u32::from(*b);
            for _ in 0..8 {
                r = if r & 1 != 0 {
                    (r >> 1) ^ 0xEDB8_8320
                } else {
                    r >> 1
                };
            }
        }
        r
    }

    #[test]
    fn crc_is_px4s_crc32part_in_any_chunking() {
        let data: Vec<u8> = (0..10_000u32).map(|i| (i * 31 % 251) as u8).collect();
        let mut c = Crc32::default();
        for chunk in data.chunks(777) {
            c.update(chunk);
        }
        assert_eq!(c.value(), reference(&data));
        assert_ne!(c.value(), crc32fast::hash(&data), "not the zlib CRC-32");
        assert_eq!(Crc32::default().value(), 0);
    }
}
