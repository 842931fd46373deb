//! MAVLink wing: the only code that knows MAVLink.
//!
//! Owns the UDP transport and framing ([`transport`]), the bridge that maps messages and wire units
//! to firmware requests and back ([`bridge`]), telemetry ([`telemetry`]), the mission protocol
//! ([`mission`]) and PX4's local projection ([`geo`]). May use [`crate::physics`] (battery state)
//! and `firmware`; never the headless tools or the real-time loop.
pub mod bridge;
pub mod geo;
pub mod mission;
pub mod telemetry;
pub mod transport;
