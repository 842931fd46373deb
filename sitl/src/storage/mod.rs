//! Storage wing: what one vehicle keeps on disk, and the formats it writes.
//!
//! - [`atomic`]: the one crash-safe write (temp file, fsync, rename, directory fsync) and the one
//!   "set a corrupt file aside" rename (`<name>.corrupt-<unix s>`);
//! - [`datadir`]: the per-instance data directory layout (`params`, `log/`, `tlog/`, the signing
//!   record), see `docs/storage.md`;
//! - [`defaults`]: the realtime SITL's parameter defaults (the table's with its overrides);
//! - [`params`]: the parameter file (the changed parameters, checksummed text) and its background
//!   saver, so the real-time loop never waits on a disk;
//! - [`tlog`]: the QGC/MAVProxy telemetry log (u64 big-endian µs + raw frame), bounded;
//! - [`ulog`]: the PX4 ULog writer and Octolink's topics in PX4's names and fields
//!   (`docs/logging.md`).
//!
//! Knows files, not MAVLink messages or sockets: the wings above hand it bytes and plain values.
//! May use [`crate::physics`] (nothing yet), `firmware` (the parameter table, flight modes) and the
//! standard library.
// Files on disk are hostile input like datagrams: code that reads them never indexes, slices
// strings or unwraps (as the MAVLink wing). Tests may.
#![cfg_attr(
    not(test),
    deny(clippy::indexing_slicing, clippy::string_slice, clippy::unwrap_used)
)]

pub mod atomic;
pub mod datadir;
pub mod defaults;
pub mod params;
pub mod tlog;
pub mod ulog;
pub mod writer;

pub use datadir::DataDir;
