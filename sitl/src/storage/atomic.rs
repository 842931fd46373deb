//! The one crash-safe file write of the crate ([`write_atomic`]) and the one way a corrupt or
//! foreign file is put aside ([`set_aside`]). A reader of `path` sees the old bytes or the new
//! bytes, never a mix: the new bytes go to `<path>.tmp`, are fsynced, renamed over `path`, and the
//! directory is fsynced so the rename itself survives a power cut. May use the standard library.

use std::fs;
use std::io::{self, Write};
use std::os::unix::fs::{DirBuilderExt, OpenOptionsExt};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// One atomic write at a time in the process: two writers of one file (the parameter saver and a
/// PREFLIGHT_STORAGE save) would otherwise share its `.tmp` file.
static WRITE_LOCK: Mutex<()> = Mutex::new(());

/// Create `dir` and its parents with mode `mode` (e.g. 0o700) if missing.
pub fn create_dir(dir: &Path, mode: u32) -> io::Result<()> {
    fs::DirBuilder::new().recursive(true).mode(mode).create(dir)
}

/// Write `bytes` to `path` crash-safely, file mode `mode` (e.g. 0o600): `<path>.tmp` (created
/// fresh), write, fsync, rename over `path`, fsync the directory. Creates the directory (mode
/// 0o700) if missing. On error the temporary file is removed and `path` is untouched. Writes of
/// the process are serialised (one data directory belongs to one process, `docs/storage.md`).
pub fn write_atomic(path: &Path, bytes: &[u8], mode: u32) -> io::Result<()> {
    let _one_at_a_time = WRITE_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    create_dir(&dir, 0o700)?;
    let mut tmp_name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "path has no file name"))?
        .to_os_string();
    tmp_name.push(".tmp");
    let tmp = dir.join(tmp_name);
    match fs::remove_file(&tmp) {
        Err(e) if e.kind() != io::ErrorKind::NotFound => return Err(e),
        _ => {}
    }
    let result = (|| {
        let mut f = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .mode(mode)
            .open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        fs::rename(&tmp, path)?;
        fs::File::open(&dir)?.sync_all()
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Seconds since the Unix epoch now (0 if the clock is before it).
pub fn unix_s() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

/// Rename the corrupt or foreign file `path` to `<path>.corrupt-<unix s>` and report it on stderr
/// with `what` (e.g. "parameter file") and `why`. Returns where it went (`None`: the rename
/// failed, which is reported too; the file is then left in place, and still not used).
pub fn set_aside(path: &Path, what: &str, why: &str) -> Option<PathBuf> {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(format!(".corrupt-{}", unix_s()));
    let aside = path.with_file_name(name);
    let moved = fs::rename(path, &aside);
    eprintln!(
        "octolink: warning: {what} {} is corrupt or foreign ({why}); not used, {}",
        path.display(),
        match &moved {
            Ok(()) => format!("renamed to {}", aside.display()),
            Err(e) => format!("could not rename it: {e}"),
        }
    );
    moved.ok().map(|()| aside)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    #[test]
    fn writes_replace_and_leave_no_temp() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("sub").join("f");
        write_atomic(&p, b"one", 0o600).unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"one");
        write_atomic(&p, b"two", 0o600).unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        assert!(!p.with_file_name("f.tmp").exists());
        let mode = fs::metadata(&p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
    }

    #[test]
    fn a_stale_temp_file_is_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f");
        fs::write(dir.path().join("f.tmp"), b"half a write").unwrap();
        write_atomic(&p, b"whole", 0o600).unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"whole");
    }

    #[test]
    fn set_aside_renames() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("params");
        fs::write(&p, b"garbage").unwrap();
        let aside = set_aside(&p, "parameter file", "bad magic").unwrap();
        assert!(!p.exists());
        assert_eq!(fs::read(&aside).unwrap(), b"garbage");
        assert!(aside
            .file_name()
            .unwrap()
            .to_string_lossy()
            .starts_with("params.corrupt-"));
    }
}
