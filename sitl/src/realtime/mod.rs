//! Real-time wing: the SITL vehicle and its lockstep loop.
//!
//! Owns one simulated vehicle (plant + firmware `Vehicle` + MAVLink bridge), the pacing of the
//! lockstep clock against wall time (`--speed-factor`) and the loop statistics (`--stats`). May use
//! every other wing.
pub mod vehicle;
