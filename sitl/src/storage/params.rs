//! The parameter file of a data directory: the parameters that differ from their defaults (as PX4
//! saves only changed ones), in a checksummed text format, written crash-safely
//! ([`super::atomic::write_atomic`]) and reloaded at start.
//!
//! ```text
//! octolink-params 1
//! MIS_TAKEOFF_ALT f32 10
//! COM_DL_LOSS_T i32 20
//! crc16 3b5a
//! ```
//! Line 1 is the magic and format version; one line per changed parameter (name, wire type, value
//! as Rust prints an `f64`, which reads back exactly); the last line is the CRC-16/MCRF4XX (the
//! MAVLink X.25 CRC, as `mavlink::calculate_crc` with extra byte 0) of every byte before it
//! followed by one 0x00 byte, in four lowercase hex digits. A file without the magic, without a valid checksum or
//! not UTF-8 is corrupt or foreign: reported, renamed aside ([`super::atomic::set_aside`]) and not
//! used. In a valid file, an entry whose name is unknown, whose type differs from the table's or
//! whose value the table refuses is skipped with a warning (a file from another version), as PX4's
//! `param_import` skips what it cannot use.
//!
//! "Defaults" here are the realtime SITL's ([`sitl_defaults`]): the firmware table's, with the
//! SITL's own overrides (as PX4 SITL's startup script sets defaults with `param set-default`);
//! a file written relative to them keeps a value that equals the firmware table's default but
//! not the SITL's (a user's EKF2_EN 0) across restarts.
//!
//! [`ParamSaver`] saves on a thread of its own: the real-time loop hands it the latest values and
//! never waits on the disk; saves coalesce (the latest values win). May use `firmware::params`,
//! the standard library and [`super::atomic`].

use super::atomic::{set_aside, write_atomic};
pub use super::defaults::{sitl_defaults, SITL_DEFAULT_OVERRIDES};
use firmware::params::{ParamType, Params};
use std::fmt::Write as _;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Condvar, Mutex};

/// First line of a parameter file.
pub const MAGIC_LINE: &str = "octolink-params 1";
/// Largest parameter file read, bytes (a file larger than this is foreign).
pub const MAX_FILE_BYTES: u64 = 256 * 1024;

/// One stored parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Stored {
    /// Name (as in the table).
    pub name: String,
    /// Wire type.
    pub ty: ParamType,
    /// Value (unit of the parameter, see `docs/parameters.md`).
    pub value: f64,
}

/// Why a parameter file was not used.
#[derive(Debug)]
pub enum ParamFileError {
    /// Reading failed (the file stays where it is).
    Io(PathBuf, io::Error),
    /// Not a parameter file of this format, or damaged (the file was set aside).
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What was wrong.
        why: String,
    },
}

impl std::fmt::Display for ParamFileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Io(p, e) => write!(f, "cannot read {}: {e}", p.display()),
            Self::Corrupt { path, why } => {
                write!(f, "{} is corrupt or foreign ({why})", path.display())
            }
        }
    }
}

impl std::error::Error for ParamFileError {}

/// The text of a parameter file for `params`: the values that differ from [`sitl_defaults`].
pub fn encode(params: &Params) -> String {
    let defaults = sitl_defaults();
    let mut s = String::new();
    s.push_str(MAGIC_LINE);
    s.push('\n');
    for i in 0..Params::count() {
        let (Some(def), Some(v)) = (Params::def(i), params.get(i)) else {
            continue;
        };
        if defaults.get(i) == Some(v) {
            continue;
        }
        let _ = writeln!(s, "{} {} {}", def.name(), type_name(def.ty), v);
    }
    let crc = ::mavlink::calculate_crc(s.as_bytes(), 0);
    let _ = writeln!(s, "crc16 {crc:04x}");
    s
}

fn type_name(ty: ParamType) -> &'static str {
    match ty {
        ParamType::F32 => "f32",
        ParamType::I32 => "i32",
    }
}

/// The entries of a parameter file's `bytes`, or why it is corrupt.
pub fn decode(bytes: &[u8]) -> Result<Vec<Stored>, String> {
    let text = std::str::from_utf8(bytes).map_err(|_| "not UTF-8 text".to_string())?;
    let body_end = text
        .trim_end_matches('\n')
        .rfind('\n')
        .map(|i| i + 1)
        .ok_or("no checksum line")?;
    let (body, last) = text.split_at(body_end);
    if !body.starts_with(&format!("{MAGIC_LINE}\n")) {
        return Err("no octolink-params 1 header".into());
    }
    let crc = last
        .trim_end()
        .strip_prefix("crc16 ")
        .and_then(|h| u16::from_str_radix(h, 16).ok())
        .ok_or("no checksum line")?;
    if crc != ::mavlink::calculate_crc(body.as_bytes(), 0) {
        return Err("checksum mismatch".into());
    }
    let mut out = Vec::new();
    for (n, line) in body.lines().enumerate().skip(1) {
        let mut f = line.split(' ');
        let (Some(name), Some(ty), Some(v), None) = (f.next(), f.next(), f.next(), f.next()) else {
            return Err(format!("line {}: not NAME TYPE VALUE", n + 1));
        };
        let ty = match ty {
            "f32" => ParamType::F32,
            "i32" => ParamType::I32,
            _ => return Err(format!("line {}: unknown type {ty:?}", n + 1)),
        };
        let value: f64 = v
            .parse()
            .map_err(|_| format!("line {}: bad value {v:?}", n + 1))?;
        out.push(Stored {
            name: name.to_string(),
            ty,
            value,
        });
    }
    Ok(out)
}

/// The parameter file of one data directory.
#[derive(Clone, Debug)]
pub struct ParamStore {
    path: PathBuf,
}

impl ParamStore {
    /// The store at `path` (usually [`super::DataDir::params_path`]).
    pub fn new(path: PathBuf) -> Self {
        Self { path }
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The stored entries; `Ok(empty)` when there is no file. A corrupt or foreign file is set
    /// aside (reported on stderr) and is an error.
    pub fn read(&self) -> Result<Vec<Stored>, ParamFileError> {
        let io_err = |e| ParamFileError::Io(self.path.clone(), e);
        let meta = match std::fs::metadata(&self.path) {
            Ok(m) => m,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Vec::new()),
            Err(e) => return Err(io_err(e)),
        };
        let why = if !meta.is_file() {
            Some("not a regular file".to_string())
        } else if meta.len() > MAX_FILE_BYTES {
            Some(format!("{} bytes, more than {MAX_FILE_BYTES}", meta.len()))
        } else {
            None
        };
        let decoded = match why {
            Some(w) => Err(w),
            None => decode(&std::fs::read(&self.path).map_err(io_err)?),
        };
        decoded.map_err(|why| {
            set_aside(&self.path, "parameter file", &why);
            ParamFileError::Corrupt {
                path: self.path.clone(),
                why,
            }
        })
    }

    /// [`sitl_defaults`] with the stored values applied (PX4 `param_load`: reset, then import).
    /// Entries the table refuses are skipped and reported on stderr. Returns the values and how
    /// many entries were applied.
    pub fn load(&self) -> Result<(Params, usize), ParamFileError> {
        let entries = self.read()?;
        let mut p = sitl_defaults();
        let mut applied = 0;
        for e in &entries {
            match p.set(&e.name, e.value, e.ty) {
                Ok(_) => applied += 1,
                Err(err) => eprintln!(
                    "octolink: warning: {}: {} = {} skipped: {err}",
                    self.path.display(),
                    e.name,
                    e.value
                ),
            }
        }
        Ok((p, applied))
    }

    /// Save `params` now (crash-safe; blocks on the disk).
    pub fn save(&self, params: &Params) -> io::Result<()> {
        write_atomic(&self.path, encode(params).as_bytes(), 0o600)
    }
}

/// What `octolink params --data-dir` prints for the file at `path`: a `# <file>: k stored
/// parameter(s)` line, then `NAME VALUE (default D)` per stored parameter, D the SITL's default
/// ([`sitl_defaults`]). No file: zero stored. A corrupt file is set aside, as at a SITL start.
pub fn listing(path: &Path) -> Result<String, ParamFileError> {
    let entries = ParamStore::new(path.to_path_buf()).read()?;
    let defaults = sitl_defaults();
    let mut s = format!(
        "# {}: {} stored parameter(s)\n",
        path.display(),
        entries.len()
    );
    for e in entries {
        let d = defaults
            .get_by_name(&e.name)
            .map_or("unknown".to_string(), |d| d.to_string());
        let _ = writeln!(s, "{} {} (default {d})", e.name, e.value);
    }
    Ok(s)
}

#[derive(Default)]
struct SaverState {
    pending: Option<Params>,
    busy: bool,
    stop: bool,
    saves: u64,
    errors: u64,
}

/// Saves parameters on its own thread; the latest values handed to [`ParamSaver::save`] win.
pub struct ParamSaver {
    shared: Arc<(Mutex<SaverState>, Condvar)>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl ParamSaver {
    /// Start the saver thread for `store`.
    pub fn spawn(store: ParamStore) -> io::Result<Self> {
        let shared = Arc::new((Mutex::new(SaverState::default()), Condvar::new()));
        let s = shared.clone();
        let thread = std::thread::Builder::new()
            .name("param-saver".into())
            .spawn(move || saver_loop(&store, &s))?;
        Ok(Self {
            shared,
            thread: Some(thread),
        })
    }

    /// Queue a save of `params`; never blocks on the disk.
    pub fn save(&self, params: Params) {
        let (m, cv) = &*self.shared;
        if let Ok(mut st) = m.lock() {
            st.pending = Some(params);
            cv.notify_all();
        }
    }

    /// (saves done, saves failed).
    pub fn counts(&self) -> (u64, u64) {
        let (m, _) = &*self.shared;
        m.lock().map_or((0, 0), |s| (s.saves, s.errors))
    }

    /// Wait until everything queued is on disk.
    pub fn flush(&self) {
        let (m, cv) = &*self.shared;
        let Ok(mut st) = m.lock() else { return };
        while st.pending.is_some() || st.busy {
            st = match cv.wait(st) {
                Ok(s) => s,
                Err(_) => return,
            };
        }
    }
}

impl Drop for ParamSaver {
    fn drop(&mut self) {
        self.flush();
        let (m, cv) = &*self.shared;
        if let Ok(mut st) = m.lock() {
            st.stop = true;
            cv.notify_all();
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn saver_loop(store: &ParamStore, shared: &(Mutex<SaverState>, Condvar)) {
    let (m, cv) = shared;
    loop {
        let params = {
            let Ok(mut st) = m.lock() else { return };
            loop {
                if let Some(p) = st.pending.take() {
                    st.busy = true;
                    break p;
                }
                if st.stop {
                    return;
                }
                st = match cv.wait(st) {
                    Ok(s) => s,
                    Err(_) => return,
                };
            }
        };
        let result = store.save(&params);
        if let Err(e) = &result {
            eprintln!(
                "octolink: warning: cannot save parameters to {}: {e}",
                store.path().display()
            );
        }
        let Ok(mut st) = m.lock() else { return };
        st.busy = false;
        if result.is_ok() {
            st.saves += 1;
        } else {
            st.errors += 1;
        }
        cv.notify_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn changed() -> Params {
        let mut p = sitl_defaults();
        p.set("MIS_TAKEOFF_ALT", 12.5, ParamType::F32).unwrap();
        p.set("MPC_LAND_SPEED", 0.9, ParamType::F32).unwrap();
        p.set("COM_DL_LOSS_T", 20.0, ParamType::I32).unwrap();
        p
    }

    #[test]
    fn round_trip_stores_only_changes() {
        let p = changed();
        let text = encode(&p);
        assert_eq!(text.lines().count(), 5, "{text}");
        let entries = decode(text.as_bytes()).unwrap();
        assert_eq!(entries.len(), 3);
        let dir = tempfile::tempdir().unwrap();
        let store = ParamStore::new(dir.path().join("params"));
        store.save(&p).unwrap();
        assert_eq!(store.load().unwrap(), (p, 3));
        assert_eq!(encode(&sitl_defaults()).lines().count(), 2);
    }

    #[test]
    fn sitl_overrides_are_in_range_and_a_table_default_that_differs_is_kept() {
        let d = sitl_defaults();
        for (id, v) in SITL_DEFAULT_OVERRIDES {
            assert_eq!(d.get_id(id), v, "{id:?} refused by the table");
        }
        assert_eq!(d.get_by_name("EKF2_EN"), Some(1.0));
        // EKF2_EN 0 is the firmware table's default but not the SITL's: it must be written and
        // come back (a file relative to the table's defaults would lose it).
        let mut p = sitl_defaults();
        p.set("EKF2_EN", 0.0, ParamType::I32).unwrap();
        assert_eq!(p, {
            let mut t = Params::new();
            t.set("EKF2_EN", 0.0, ParamType::I32).unwrap();
            t
        });
        let text = encode(&p);
        assert!(text.contains("\nEKF2_EN i32 0\n"), "{text}");
        let dir = tempfile::tempdir().unwrap();
        let store = ParamStore::new(dir.path().join("params"));
        store.save(&p).unwrap();
        assert_eq!(store.load().unwrap(), (p, 1));
        assert!(listing(store.path())
            .unwrap()
            .contains("EKF2_EN 0 (default 1)"));
    }

    #[test]
    fn the_documented_example_is_valid() {
        // docs/storage.md and this module's doc show this file.
        let doc = "octolink-params 1\nMIS_TAKEOFF_ALT f32 7.5\nCOM_DL_LOSS_T i32 20\ncrc16 011e\n";
        assert_eq!(decode(doc.as_bytes()).unwrap().len(), 2);
        let module =
            "octolink-params 1\nMIS_TAKEOFF_ALT f32 10\nCOM_DL_LOSS_T i32 20\ncrc16 3b5a\n";
        assert_eq!(decode(module.as_bytes()).unwrap().len(), 2);
        let mut p = sitl_defaults();
        p.set("MIS_TAKEOFF_ALT", 7.5, ParamType::F32).unwrap();
        p.set("COM_DL_LOSS_T", 20.0, ParamType::I32).unwrap();
        assert_eq!(encode(&p), doc);
    }

    #[test]
    fn missing_file_is_defaults() {
        let dir = tempfile::tempdir().unwrap();
        let store = ParamStore::new(dir.path().join("params"));
        assert_eq!(store.load().unwrap(), (sitl_defaults(), 0));
    }

    #[test]
    fn corrupt_files_are_set_aside_never_used() {
        let good = encode(&changed());
        let mut flipped = good.clone().into_bytes();
        flipped[20] ^= 0x01;
        let cases: Vec<Vec<u8>> = vec![
            b"".to_vec(),
            b"\xff\xfe binary".to_vec(),
            b"PX4 bson params".to_vec(),
            good.as_bytes()[..good.len() - 8].to_vec(),
            flipped,
            good.replace("octolink-params 1", "octolink-params 2")
                .into_bytes(),
        ];
        for bytes in cases {
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("params");
            std::fs::write(&path, &bytes).unwrap();
            let store = ParamStore::new(path.clone());
            assert!(
                matches!(store.load(), Err(ParamFileError::Corrupt { .. })),
                "{bytes:?}"
            );
            assert!(!path.exists());
            let aside: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
            assert_eq!(aside.len(), 1);
            // A second start finds no file: defaults.
            assert_eq!(store.load().unwrap(), (sitl_defaults(), 0));
        }
    }

    #[test]
    fn refused_entries_are_skipped() {
        let mut body = format!("{MAGIC_LINE}\nMIS_TAKEOFF_ALT f32 999\nNO_SUCH f32 1\nMAV_SYS_ID f32 3\nMPC_XY_CRUISE f32 7\n");
        let crc = ::mavlink::calculate_crc(body.as_bytes(), 0);
        body.push_str(&format!("crc16 {crc:04x}\n"));
        let dir = tempfile::tempdir().unwrap();
        let store = ParamStore::new(dir.path().join("params"));
        std::fs::write(store.path(), body).unwrap();
        let (p, n) = store.load().unwrap();
        assert_eq!(n, 1);
        assert_eq!(p.get_by_name("MPC_XY_CRUISE"), Some(7.0));
        assert_eq!(p.get_by_name("MIS_TAKEOFF_ALT"), Some(2.5));
    }

    #[test]
    fn saver_coalesces_and_flushes() {
        let dir = tempfile::tempdir().unwrap();
        let store = ParamStore::new(dir.path().join("params"));
        let saver = ParamSaver::spawn(store.clone()).unwrap();
        let mut p = sitl_defaults();
        for k in 0..50 {
            p.set("MIS_TAKEOFF_ALT", f64::from(k), ParamType::F32)
                .unwrap();
            saver.save(p);
        }
        saver.flush();
        assert_eq!(store.load().unwrap().0, p);
        let (done, failed) = saver.counts();
        assert!((1..=50).contains(&done) && failed == 0);
    }
}
