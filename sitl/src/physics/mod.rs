//! Physics wing: the simulated vehicle and world.
//!
//! Owns the 6-DOF plant (rigid body, rotors with motor lag, ground contact, disturbances: wind
//! through body drag, seeded gust, payload, external wrench; true rotor failures; the preset
//! vehicles), the environment (per-rotor ground and ceiling effect), the battery and the sensor
//! models (IMU, baro, mag, GPS, rangefinder; seeded, with injected sensor failures). May use
//! `firmware` only; never MAVLink, clocks, sockets or files. `core` is the one boundary to the f64
//! or f32 controller core (may use `firmware_f32` too). Units SI, world frame NED, body frame FRD.
pub mod battery;
pub mod core;
pub mod environment;
pub mod plant;
pub mod sensors;
