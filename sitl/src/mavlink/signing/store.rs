//! Where signing keys come from and stay: the `--signing-key` file format ([`parse_key`]) and
//! the record in the vehicle's data dir ([`KeyStore`]: key and last timestamp, mode 0600, written
//! crash-safely by `storage::atomic`; a corrupt record is reported and renamed aside, never
//! used). May use the standard library, `storage::atomic` and the `mavlink` crate's CRC.

use super::KEY_LEN;
use crate::storage::atomic::{set_aside, write_atomic};
use std::fmt;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// Name of the signing record in a data dir.
pub const RECORD_FILE: &str = "mavlink-signing.bin";
/// First bytes of a record (format version 1).
const MAGIC: &[u8; 8] = b"OCTSIGN1";
/// Record length: magic 8, key 32, timestamp u64 LE 8, CRC-16/MCRF4XX of the 48 bytes before it.
const RECORD_LEN: usize = 8 + KEY_LEN + 8 + 2;

/// Why a `--signing-key` file was refused.
#[derive(Debug)]
pub enum KeyError {
    /// The file could not be read.
    Io(PathBuf, io::Error),
    /// Neither 32 raw bytes nor 64 hex characters (length in bytes, whitespace trimmed).
    Length(usize),
    /// 64 characters, but not all hexadecimal (position of the first bad one).
    Hex(usize),
    /// All 32 bytes zero: the blank key means "signing off" in SETUP_SIGNING.
    Blank,
}

impl fmt::Display for KeyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            KeyError::Io(p, e) => write!(f, "cannot read signing key {}: {e}", p.display()),
            KeyError::Length(n) => write!(
                f,
                "signing key file must hold 32 raw bytes or 64 hex characters, it has {n} bytes"
            ),
            KeyError::Hex(i) => write!(f, "signing key: character {i} is not hexadecimal"),
            KeyError::Blank => write!(f, "signing key is all zeros (that means signing off)"),
        }
    }
}

impl std::error::Error for KeyError {}

/// A key from the bytes of a key file: exactly 32 bytes are the raw key; otherwise, whitespace
/// trimmed, 64 hex characters (either case).
pub fn parse_key(bytes: &[u8]) -> Result<[u8; KEY_LEN], KeyError> {
    let key = if bytes.len() == KEY_LEN {
        let mut k = [0u8; KEY_LEN];
        k.copy_from_slice(bytes);
        k
    } else {
        let text = bytes.trim_ascii();
        if text.len() != 2 * KEY_LEN {
            return Err(KeyError::Length(text.len()));
        }
        let nibble = |i: usize| -> Result<u8, KeyError> {
            text.get(i)
                .and_then(|c| (*c as char).to_digit(16))
                .map(|d| d as u8)
                .ok_or(KeyError::Hex(i))
        };
        let mut k = [0u8; KEY_LEN];
        for (j, b) in k.iter_mut().enumerate() {
            *b = (nibble(2 * j)? << 4) | nibble(2 * j + 1)?;
        }
        k
    };
    if key.iter().all(|b| *b == 0) {
        return Err(KeyError::Blank);
    }
    Ok(key)
}

/// Read and parse the key file at `path`.
pub fn load_key_file(path: &Path) -> Result<[u8; KEY_LEN], KeyError> {
    let bytes = fs::read(path).map_err(|e| KeyError::Io(path.to_path_buf(), e))?;
    parse_key(&bytes)
}

/// What a data dir keeps about signing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Record {
    /// The key.
    pub key: [u8; KEY_LEN],
    /// Last timestamp used or seen, 10 us units since 2015-01-01 00:00 UTC.
    pub timestamp: u64,
}

impl Record {
    /// All-zero key and timestamp 0: signing turned off by SETUP_SIGNING.
    pub fn is_blank(&self) -> bool {
        self.timestamp == 0 && self.key.iter().all(|b| *b == 0)
    }

    fn encode(&self) -> [u8; RECORD_LEN] {
        let mut body = Vec::with_capacity(RECORD_LEN);
        body.extend_from_slice(MAGIC);
        body.extend_from_slice(&self.key);
        body.extend_from_slice(&self.timestamp.to_le_bytes());
        let crc = ::mavlink::calculate_crc(&body, 0);
        body.extend_from_slice(&crc.to_le_bytes());
        let mut b = [0u8; RECORD_LEN];
        for (dst, src) in b.iter_mut().zip(&body) {
            *dst = *src;
        }
        b
    }

    fn decode(b: &[u8]) -> Option<Self> {
        if b.len() != RECORD_LEN {
            return None;
        }
        let (magic, rest) = b.split_at_checked(MAGIC.len())?;
        let (key, rest) = rest.split_at_checked(KEY_LEN)?;
        let (ts, crc) = rest.split_at_checked(8)?;
        let body = b.get(..MAGIC.len() + KEY_LEN + 8)?;
        if magic != MAGIC || crc != ::mavlink::calculate_crc(body, 0).to_le_bytes() {
            return None;
        }
        Some(Self {
            key: key.try_into().ok()?,
            timestamp: u64::from_le_bytes(ts.try_into().ok()?),
        })
    }
}

/// The signing record of one vehicle's data dir (created on first write, mode 0700).
#[derive(Clone, Debug)]
pub struct KeyStore {
    dir: PathBuf,
}

impl KeyStore {
    /// The store in `dir`.
    pub fn new(dir: PathBuf) -> Self {
        Self { dir }
    }

    /// Path of the record.
    pub fn path(&self) -> PathBuf {
        self.dir.join(RECORD_FILE)
    }

    /// The stored record, if there is a valid one. A corrupt one is reported on stderr and
    /// renamed to `<name>.corrupt-<unix s>` ([`set_aside`]); an unreadable one is reported and
    /// left alone.
    pub fn load(&self) -> Option<Record> {
        let path = self.path();
        let bytes = match fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return None,
            Err(e) => {
                eprintln!(
                    "octolink: warning: cannot read {}: {e}; signing record not used",
                    path.display()
                );
                return None;
            }
        };
        if let Some(r) = Record::decode(&bytes) {
            return Some(r);
        }
        set_aside(
            &path,
            "signing record",
            &format!("{} bytes, bad magic or CRC", bytes.len()),
        );
        None
    }

    /// Store `record` crash-safely ([`write_atomic`]: temp file mode 0600, fsync, rename, fsync
    /// of the directory, which is created mode 0700).
    pub fn save(&self, record: &Record) -> io::Result<()> {
        write_atomic(&self.path(), &record.encode(), 0o600)
    }
}
