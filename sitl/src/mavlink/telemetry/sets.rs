//! Per-link stream sets: which messages a link streams by default and at what rate, as PX4's
//! `Mavlink::configure_streams` (mavlink_main.cpp) does per MAVLink instance mode.
//!
//! PX4 SITL runs its GCS instance in "Normal" mode and its API (offboard, port 14540) instance in
//! "Onboard" mode; Octolink's GCS link (endpoint 0) uses [`NORMAL`], every other link [`ONBOARD`].
//! Only the messages Octolink produces are listed. Octolink additions, on both links: MISSION_CURRENT
//! at 1 Hz (PX4's mission manager sends it at its own pace) and HIL_STATE_QUATERNION at 10 Hz
//! (ground truth). GPS_RAW_INT, "unlimited" (every GPS update) in PX4's Onboard set, is 10 Hz here
//! (the rate of PX4 SITL's simulated GPS). See docs/streams.md.

use ::mavlink::dialects::common::*;
use ::mavlink::MessageData;

/// PX4 MAVLink instance mode of a link.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkMode {
    /// PX4 "Normal" (ground stations).
    Normal,
    /// PX4 "Onboard" (companion computers, MAVSDK / MAVROS on port 14540).
    Onboard,
}

impl LinkMode {
    /// The mode of link `endpoint` (0 GCS: Normal; others: Onboard).
    pub fn of_endpoint(endpoint: usize) -> Self {
        if endpoint == 0 {
            Self::Normal
        } else {
            Self::Onboard
        }
    }

    /// The default streams of this mode: (message id, rate Hz).
    pub fn defaults(self) -> &'static [(u32, f64)] {
        match self {
            Self::Normal => &NORMAL,
            Self::Onboard => &ONBOARD,
        }
    }
}

/// PX4 "Normal" mode defaults (message id, Hz), for the messages Octolink produces.
pub const NORMAL: [(u32, f64); 19] = [
    (HEARTBEAT_DATA::ID, 1.0),
    (ALTITUDE_DATA::ID, 1.0),
    (ATTITUDE_DATA::ID, 15.0),
    (BATTERY_STATUS_DATA::ID, 0.5),
    (ESTIMATOR_STATUS_DATA::ID, 0.5),
    (EXTENDED_SYS_STATE_DATA::ID, 1.0),
    (GLOBAL_POSITION_INT_DATA::ID, 5.0),
    (GPS_RAW_INT_DATA::ID, 1.0),
    (HOME_POSITION_DATA::ID, 0.5),
    (LOCAL_POSITION_NED_DATA::ID, 1.0),
    (RC_CHANNELS_DATA::ID, 5.0),
    (SERVO_OUTPUT_RAW_DATA::ID, 1.0),
    (SYS_STATUS_DATA::ID, 1.0),
    (VFR_HUD_DATA::ID, 4.0),
    (MISSION_CURRENT_DATA::ID, 1.0),
    (HIL_STATE_QUATERNION_DATA::ID, 10.0),
    // The wrench estimate while the estimator runs (OCT_EST_EN; telemetry::build_all).
    (DEBUG_VECT_DATA::ID, 1.0),
    (NAMED_VALUE_FLOAT_DATA::ID, 1.0),
    // Only in Orbit mode (telemetry/orbit.rs).
    (ORBIT_EXECUTION_STATUS_DATA::ID, 2.0),
];

/// PX4 "Onboard" mode defaults (message id, Hz), for the messages Octolink produces.
pub const ONBOARD: [(u32, f64); 24] = [
    (HEARTBEAT_DATA::ID, 1.0),
    (HIGHRES_IMU_DATA::ID, 50.0),
    (LOCAL_POSITION_NED_DATA::ID, 30.0),
    (ATTITUDE_DATA::ID, 100.0),
    (ALTITUDE_DATA::ID, 10.0),
    (ODOMETRY_DATA::ID, 30.0),
    (ATTITUDE_QUATERNION_DATA::ID, 50.0),
    (BATTERY_STATUS_DATA::ID, 0.5),
    (ESTIMATOR_STATUS_DATA::ID, 1.0),
    (EXTENDED_SYS_STATE_DATA::ID, 5.0),
    (GLOBAL_POSITION_INT_DATA::ID, 50.0),
    (GPS_RAW_INT_DATA::ID, 10.0),
    (HOME_POSITION_DATA::ID, 0.5),
    (RC_CHANNELS_DATA::ID, 20.0),
    (SERVO_OUTPUT_RAW_DATA::ID, 10.0),
    (SYS_STATUS_DATA::ID, 5.0),
    (SYSTEM_TIME_DATA::ID, 1.0),
    (VFR_HUD_DATA::ID, 10.0),
    (MISSION_CURRENT_DATA::ID, 1.0),
    (HIL_STATE_QUATERNION_DATA::ID, 10.0),
    (GPS_GLOBAL_ORIGIN_DATA::ID, 1.0),
    (DEBUG_VECT_DATA::ID, 10.0),
    (NAMED_VALUE_FLOAT_DATA::ID, 10.0),
    // Only in Orbit mode (telemetry/orbit.rs).
    (ORBIT_EXECUTION_STATUS_DATA::ID, 5.0),
];

/// Every message a link can stream (SET_MESSAGE_INTERVAL accepts these): both default sets plus
/// the ones off by default (SCALED_IMU, RAW_IMU, SCALED_PRESSURE, ACTUATOR_OUTPUT_STATUS,
/// FLIGHT_INFORMATION).
pub const STREAMABLE: [u32; 29] = [
    ORBIT_EXECUTION_STATUS_DATA::ID,
    HEARTBEAT_DATA::ID,
    SYS_STATUS_DATA::ID,
    GPS_RAW_INT_DATA::ID,
    ATTITUDE_DATA::ID,
    ATTITUDE_QUATERNION_DATA::ID,
    LOCAL_POSITION_NED_DATA::ID,
    GLOBAL_POSITION_INT_DATA::ID,
    MISSION_CURRENT_DATA::ID,
    VFR_HUD_DATA::ID,
    HIL_STATE_QUATERNION_DATA::ID,
    ALTITUDE_DATA::ID,
    BATTERY_STATUS_DATA::ID,
    HOME_POSITION_DATA::ID,
    EXTENDED_SYS_STATE_DATA::ID,
    HIGHRES_IMU_DATA::ID,
    SCALED_IMU_DATA::ID,
    RAW_IMU_DATA::ID,
    SCALED_PRESSURE_DATA::ID,
    ODOMETRY_DATA::ID,
    SYSTEM_TIME_DATA::ID,
    SERVO_OUTPUT_RAW_DATA::ID,
    ACTUATOR_OUTPUT_STATUS_DATA::ID,
    RC_CHANNELS_DATA::ID,
    ESTIMATOR_STATUS_DATA::ID,
    GPS_GLOBAL_ORIGIN_DATA::ID,
    FLIGHT_INFORMATION_DATA::ID,
    DEBUG_VECT_DATA::ID,
    NAMED_VALUE_FLOAT_DATA::ID,
];
