//! Octolink SITL: the simulated world around the `firmware` controller core.
//!
//! The crate is four wings; each may use only the wings below it (see `docs/architecture.md`):
//!
//! ```text
//! main (CLI) -> realtime -> { mavlink, headless } -> storage -> physics -> firmware
//! ```
//!
//! - [`physics`]: the plant (rigid body, rotors, contact), the environment (ground and ceiling
//!   effect), the battery. Knows nothing of MAVLink, clocks or files.
//! - [`mavlink`]: everything that knows MAVLink: wire types, UDP transport, the bridge that maps
//!   messages to firmware requests, telemetry, the parameter and mission protocols, geodesy.
//! - [`headless`]: scenario files, the faster-than-real-time runner, recorder, summary, CSV, plots
//!   and the studies (`compare`, `sweep`).
//! - [`storage`]: the data directory (parameters that persist, crash-safe writes), the tlog and
//!   the ULog writer with its topics.
//! - [`realtime`]: the SITL vehicle (plant + firmware + bridge) and the lockstep real-time loop.
pub mod headless;
pub mod mavlink;
pub mod physics;
pub mod realtime;
pub mod storage;
