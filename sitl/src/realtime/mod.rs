//! Real-time wing: the SITL vehicle and its lockstep loop.
//!
//! Owns what vehicle is flown (preset or `--vehicle` file, [`spec`]), one simulated vehicle
//! (plant + firmware `Vehicle` + MAVLink bridge, [`vehicle`]), the
//! pacing of the lockstep clock against wall time (`--speed-factor`, [`pacing`]), the loop
//! statistics (`--stats`, [`stats`]), the data directory side of a vehicle (parameters that
//! persist, ULogs: [`storage`], fed by [`ulog_topics`]), the loop itself with its UDP links ([`run`]), their port plan ([`ports`]), the ready file
//! ([`ready`]) and its errors
//! ([`error`]), its options ([`options`]) and the parsers of its CLI values ([`cli`]). May use every other wing.
pub mod cli;
pub mod error;
pub mod options;
pub mod pacing;
pub mod ports;
pub mod ready;
pub mod run;
pub mod spec;
pub mod stats;
pub mod storage;
pub mod ulog_estimation;
pub mod ulog_topics;
pub mod vehicle;

pub use error::SitlError;
pub use options::SitlOptions;
pub use run::run_sitl;
