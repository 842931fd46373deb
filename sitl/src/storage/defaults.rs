//! The realtime SITL's parameter defaults: the firmware table's, with the SITL's own overrides,
//! as PX4 SITL's startup script sets defaults with `param set-default`. The parameter file
//! ([`super::params`]) is written relative to them. May use `firmware::params`.

use firmware::params::{ParamId, Params};

/// The realtime SITL's defaults that differ from the firmware table's (the table's stay those of
/// the headless runs and the firmware tests): (parameter, value in its unit).
/// - EKF2_EN 1: PX4 flies on EKF2 (its EKF2_EN defaults to 1), so the SITL's vehicle flies, arms and
///   reports telemetry on its onboard estimate from the sensor models (`docs/estimation.md`).
pub const SITL_DEFAULT_OVERRIDES: [(ParamId, f64); 1] = [(ParamId::Ekf2En, 1.0)];

/// The realtime SITL's parameter defaults: the firmware table's with [`SITL_DEFAULT_OVERRIDES`].
/// What a SITL vehicle starts with before its data directory's file is applied, what
/// MAV_CMD_PREFLIGHT_STORAGE's reset restores, and what the file is written relative to.
pub fn sitl_defaults() -> Params {
    let mut p = Params::new();
    for (id, v) in SITL_DEFAULT_OVERRIDES {
        // In range by construction (tested).
        let _ = p.set_id(id, v);
    }
    p
}
