//! MAVLink wing: the only code that knows MAVLink.
//!
//! Owns the wire types ([`wire`]), the UDP transport and framing ([`transport`]), PX4's encodings
//! of firmware states ([`px4`]), the context a message is handled in ([`context`]), the bridge
//! that maps messages and wire units to firmware requests and back ([`bridge`]: commands,
//! setpoints, parameters), telemetry ([`telemetry`]), the mission protocol ([`mission`]) and
//! PX4's local projection ([`geo`]) and the panic boundary around hostile input ([`guard`]).
//! May use [`crate::physics`] (battery state) and `firmware`; never the headless tools or the
//! real-time loop.
//!
//! Inside the wing: `bridge` -> { `mission`, `telemetry` } -> { `context`, `px4`, `geo`, `wire` };
//! `transport` -> { `wire`, `guard` }; the real-time loop runs `bridge` under `guard`.
//! `transport` and `mission` do not know each other.
pub mod bridge;
pub mod context;
pub mod geo;
pub mod guard;
pub mod mission;
pub mod px4;
pub mod telemetry;
pub mod transport;
pub mod wire;
