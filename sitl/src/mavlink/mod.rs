//! MAVLink wing: the only code that knows MAVLink.
//!
//! Owns the wire types ([`wire`]), the UDP transport and framing ([`transport`]), MAVLink 2
//! message signing ([`signing`]: key, verdicts, SETUP_SIGNING, key store), PX4's encodings
//! of firmware states ([`px4`]), the context a message is handled in ([`context`]), the bridge
//! that maps messages and wire units to firmware requests and back ([`bridge`]: commands,
//! setpoints, parameters), telemetry ([`telemetry`]), the mission protocol ([`mission`]) and
//! PX4's local projection ([`geo`]) and the panic boundary around hostile input ([`guard`]),
//! MAVLink FTP ([`ftp`]: codec, path jail, server) and log download ([`logs`]).
//! May use [`crate::physics`] (battery state), [`crate::storage`] (the tlog, the parameter file,
//! the crash-safe write) and `firmware`; never the headless tools or the real-time loop.
//!
//! Inside the wing: `bridge` -> { `mission`, `telemetry`, `ftp`, `logs` } -> { `context`, `px4`,
//! `geo`, `wire` };
//! `transport` -> { `signing`, `wire`, `guard` }; `signing` -> `wire`; the real-time loop runs
//! `bridge` under `guard`. `transport` and `mission` do not know each other.
// Code that touches wire data never indexes, slices strings or unwraps: hostile bytes must not
// reach a panic (issue 12). Tests may.
#![cfg_attr(
    not(test),
    deny(clippy::indexing_slicing, clippy::string_slice, clippy::unwrap_used)
)]

pub mod bridge;
pub mod context;
pub mod ftp;
pub mod geo;
pub mod guard;
pub mod logs;
pub mod mission;
pub mod px4;
pub mod signing;
pub mod telemetry;
pub mod transport;
pub mod wire;
