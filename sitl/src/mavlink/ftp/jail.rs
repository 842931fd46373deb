//! The path jail: the one place a client's path becomes a path on disk, inside the FTP root.
//!
//! A client path is bytes up to the first NUL, UTF-8, `/`-separated; a leading `/` means the root
//! (as PX4 prefixes its root to every path), empty and `.` components name nothing. `..` is
//! refused outright (it is never resolved). Every component before the last is resolved through
//! the file system (`canonicalize`, so symlinks are followed) and must stay under the canonical
//! root; the last one is followed too when the operation opens it ([`Follow::Target`]), and must
//! then also land under the root (a dangling link is refused, since opening it could create a
//! file elsewhere). Operations on the entry itself (remove, rename, mkdir) do not follow it
//! ([`Follow::Entry`]): they act on the link inside the root, never on what it points to.
//! Refusals are [`Nak::FailErrno`] with EACCES; see `docs/ftp.md`. The signing record
//! ([`HIDDEN`]: the MAVLink 2 secret key) is not served at all: any path that lands on it (or its
//! temporary copy) is [`Nak::FileProtected`], and listings leave it out.
//!
//! The threat is hostile bytes from the network, not a local user racing the checks: the data
//! directory is the vehicle's own.

use super::codec::{errno, Nak};
use std::io;
use std::path::{Path, PathBuf};

/// Top-level names of the data dir FTP never serves (prefixes: `<name>.tmp` too): the signing
/// record, which holds the secret key.
pub const HIDDEN: &[&str] = &[crate::mavlink::signing::store::RECORD_FILE];

/// `name` (a top-level entry of the root) is one of the [`HIDDEN`] ones.
pub fn is_hidden(name: &std::ffi::OsStr) -> bool {
    name.to_str()
        .is_some_and(|n| HIDDEN.iter().any(|h| n.starts_with(h)))
}

/// Most path components a client path may have.
pub const MAX_COMPONENTS: usize = 32;

/// Whether the last component is followed when it is a symlink.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Follow {
    /// The operation opens what the path names (read, write, truncate, CRC, list).
    Target,
    /// The operation acts on the directory entry itself (remove, rename, mkdir).
    Entry,
}

/// A path the jail let through.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Resolved {
    /// Absolute path on disk, under the root.
    pub path: PathBuf,
    /// The client named the root itself.
    pub is_root: bool,
}

/// The FTP root (canonical, existing directory).
#[derive(Clone, Debug)]
pub struct Jail {
    root: PathBuf,
}

const DENIED: Nak = Nak::FailErrno(errno::EACCES);

impl Jail {
    /// The jail rooted at `root`, created if missing (mode as the process umask gives).
    pub fn new(root: &Path) -> io::Result<Self> {
        std::fs::create_dir_all(root)?;
        Ok(Self {
            root: root.canonicalize()?,
        })
    }

    /// The canonical root.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The components of client path `raw` (bytes up to the first NUL).
    pub fn components(raw: &[u8]) -> Result<Vec<&str>, Nak> {
        let end = raw.iter().position(|b| *b == 0).unwrap_or(raw.len());
        let text = std::str::from_utf8(raw.get(..end).unwrap_or(&[]))
            .map_err(|_| Nak::FailErrno(errno::EINVAL))?;
        let mut out = Vec::new();
        for c in text.split('/') {
            match c {
                "" | "." => {}
                ".." => return Err(DENIED),
                name => {
                    if out.len() >= MAX_COMPONENTS {
                        return Err(Nak::FailErrno(errno::EINVAL));
                    }
                    out.push(name);
                }
            }
        }
        Ok(out)
    }

    /// Resolve client path `raw` under the root, following its last component or not.
    pub fn resolve(&self, raw: &[u8], follow: Follow) -> Result<Resolved, Nak> {
        let comps = Self::components(raw)?;
        let Some((last, dirs)) = comps.split_last() else {
            return Ok(Resolved {
                path: self.root.clone(),
                is_root: true,
            });
        };
        let mut parent = self.root.clone();
        parent.extend(dirs.iter());
        let parent = parent.canonicalize().map_err(|e| Nak::from_io(&e))?;
        if !parent.starts_with(&self.root) {
            return Err(DENIED);
        }
        let mut path = parent.join(last);
        if follow == Follow::Target {
            if let Ok(meta) = std::fs::symlink_metadata(&path) {
                if meta.file_type().is_symlink() {
                    path = match path.canonicalize() {
                        Ok(target) if target.starts_with(&self.root) && target != self.root => {
                            target
                        }
                        _ => return Err(DENIED),
                    };
                }
            }
        }
        let top = path
            .strip_prefix(&self.root)
            .ok()
            .and_then(|r| r.iter().next());
        if top.is_some_and(is_hidden) {
            return Err(Nak::FileProtected);
        }
        Ok(Resolved {
            path,
            is_root: false,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jail() -> (tempfile::TempDir, Jail) {
        let d = tempfile::tempdir().unwrap();
        let j = Jail::new(&d.path().join("root")).unwrap();
        (d, j)
    }

    #[test]
    fn leading_slash_and_dots_stay_in_the_root() {
        let (_d, j) = jail();
        let r = j.resolve(b"/./a//b\0garbage", Follow::Entry);
        assert_eq!(r, Err(Nak::FileNotFound), "parent a does not exist");
        std::fs::create_dir(j.root().join("a")).unwrap();
        let r = j.resolve(b"/./a//b\0garbage", Follow::Entry).unwrap();
        assert_eq!(r.path, j.root().join("a/b"));
        assert!(j.resolve(b"/", Follow::Target).unwrap().is_root);
        assert!(j.resolve(b"", Follow::Target).unwrap().is_root);
    }

    #[test]
    fn dot_dot_anywhere_is_refused() {
        let (_d, j) = jail();
        for p in [&b"../x"[..], b"/..", b"a/../b", b"/../../etc/passwd"] {
            assert_eq!(j.resolve(p, Follow::Target), Err(DENIED), "{p:?}");
        }
    }

    #[test]
    fn absolute_paths_are_root_relative() {
        let (_d, j) = jail();
        // "/etc/passwd" names <root>/etc/passwd, which does not exist.
        assert_eq!(
            j.resolve(b"/etc/passwd", Follow::Target),
            Err(Nak::FileNotFound)
        );
    }

    #[test]
    fn symlinks_out_are_refused_links_in_are_followed() {
        let (d, j) = jail();
        let outside = d.path().join("outside");
        std::fs::create_dir(&outside).unwrap();
        std::fs::write(outside.join("secret"), b"x").unwrap();
        std::os::unix::fs::symlink(&outside, j.root().join("out")).unwrap();
        std::os::unix::fs::symlink(outside.join("secret"), j.root().join("s")).unwrap();
        std::os::unix::fs::symlink(outside.join("new"), j.root().join("dangling")).unwrap();
        std::fs::write(j.root().join("in"), b"y").unwrap();
        std::os::unix::fs::symlink(j.root().join("in"), j.root().join("lin")).unwrap();
        assert_eq!(j.resolve(b"/out/secret", Follow::Target), Err(DENIED));
        assert_eq!(j.resolve(b"/out/secret", Follow::Entry), Err(DENIED));
        assert_eq!(j.resolve(b"/s", Follow::Target), Err(DENIED));
        assert_eq!(j.resolve(b"/dangling", Follow::Target), Err(DENIED));
        assert_eq!(
            j.resolve(b"/s", Follow::Entry).unwrap().path,
            j.root().join("s")
        );
        assert_eq!(
            j.resolve(b"/lin", Follow::Target).unwrap().path,
            j.root().join("in")
        );
    }

    #[test]
    fn the_signing_record_is_never_served() {
        let (_d, j) = jail();
        std::fs::write(j.root().join(HIDDEN[0]), b"key").unwrap();
        std::os::unix::fs::symlink(j.root().join(HIDDEN[0]), j.root().join("k")).unwrap();
        let tmp = format!("/{}.tmp", HIDDEN[0]);
        for p in [format!("/{}", HIDDEN[0]), tmp, "/k".to_string()] {
            for f in [Follow::Target, Follow::Entry] {
                let r = j.resolve(p.as_bytes(), f);
                if p == "/k" && f == Follow::Entry {
                    assert!(r.is_ok(), "the link itself may be removed");
                } else {
                    assert_eq!(r, Err(Nak::FileProtected), "{p} {f:?}");
                }
            }
        }
    }

    #[test]
    fn non_utf8_is_invalid() {
        let (_d, j) = jail();
        assert_eq!(
            j.resolve(&[b'/', 0xff, 0xfe], Follow::Target),
            Err(Nak::FailErrno(errno::EINVAL))
        );
    }
}
