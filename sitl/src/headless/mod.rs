//! Headless wing: scenario files run faster than real time, and the studies built on them.
//!
//! Owns the scenario schema and validation, the runner, the recorder, `summary.json`, the CSV, the
//! plots (drawn by [`plot`], the one module that draws PNGs), the airframe JSON of
//! `octolink airframe`, the stability bounds and torque check ([`stability`]), the studies (`compare`, `sweep`) and their error type
//! ([`error::RunError`]). May use
//! [`crate::physics`], [`crate::storage`] (the ULog writer of `flight.ulg`) and `firmware`; never
//! MAVLink or the real-time loop.
pub mod airframe_json;
pub mod compare;
pub mod control;
pub mod error;
pub mod output;
pub mod plot;
pub mod runner;
pub mod scenario;
pub mod stability;
pub mod sweep;
