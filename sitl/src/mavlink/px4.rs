//! PX4's MAVLink encodings of firmware types: flight mode <-> HEARTBEAT `custom_mode`, system
//! status -> MAV_STATE, landed state -> MAV_LANDED_STATE, mission item errors ->
//! MAV_MISSION_RESULT, mission state -> MISSION_STATE, event severities -> MAV_SEVERITY, and
//! the failure units and types of MAV_CMD_INJECT_FAILURE.
//!
//! The firmware knows what these states mean; only this module knows how PX4 writes them on the
//! wire. May use `firmware` types and the `mavlink` crate's enums; nothing else of the crate.

use ::mavlink::dialects::common::{
    MavLandedState, MavMissionResult, MavSeverity, MavState, MissionState as MavMissionState,
};
use firmware::commander::{FlightMode, LandedState, Severity, SystemStatus};
use firmware::mission::{ItemError, MissionState};

/// PX4 main modes (`PX4_CUSTOM_MAIN_MODE_*` in PX4's `px4_custom_mode.h`).
pub mod main_mode {
    /// MANUAL.
    pub const MANUAL: u8 = 1;
    /// ALTCTL.
    pub const ALTCTL: u8 = 2;
    /// POSCTL.
    pub const POSCTL: u8 = 3;
    /// AUTO (sub mode in [`super::auto_sub_mode`]).
    pub const AUTO: u8 = 4;
    /// OFFBOARD.
    pub const OFFBOARD: u8 = 6;
    /// STABILIZED.
    pub const STABILIZED: u8 = 7;
}

/// PX4 POSCTL sub mode of Orbit (`PX4_CUSTOM_SUB_MODE_POSCTL_ORBIT`).
pub const POSCTL_SUB_MODE_ORBIT: u8 = 1;

/// PX4 AUTO sub modes (`PX4_CUSTOM_SUB_MODE_AUTO_*`).
pub mod auto_sub_mode {
    /// AUTO.TAKEOFF.
    pub const TAKEOFF: u8 = 2;
    /// AUTO.LOITER (Hold).
    pub const LOITER: u8 = 3;
    /// AUTO.MISSION.
    pub const MISSION: u8 = 4;
    /// AUTO.RTL.
    pub const RTL: u8 = 5;
    /// AUTO.LAND.
    pub const LAND: u8 = 6;
    /// AUTO.FOLLOW_TARGET (Follow Me).
    pub const FOLLOW_TARGET: u8 = 8;
}

/// MAV_CMD_INJECT_FAILURE p1: failure units (MAVLink `FAILURE_UNIT`, PX4's
/// `vehicle_command_s::FAILURE_UNIT_*`).
pub mod failure_unit {
    /// Sensors: gyro 0, accel 1, mag 2, baro 3, GPS 4, optical flow 5, VIO 6, distance 7,
    /// airspeed 8 (all of them: `0..=SENSOR_LAST`).
    pub const SENSOR_LAST: u8 = 8;
    /// Battery.
    pub const SYSTEM_BATTERY: u8 = 100;
    /// Motor (instance 1-based, 0 = all).
    pub const SYSTEM_MOTOR: u8 = 101;
    /// Servo.
    pub const SYSTEM_SERVO: u8 = 102;
    /// Avoidance.
    pub const SYSTEM_AVOIDANCE: u8 = 103;
    /// RC signal.
    pub const SYSTEM_RC_SIGNAL: u8 = 104;
    /// MAVLink signal.
    pub const SYSTEM_MAVLINK_SIGNAL: u8 = 105;
}

/// MAV_CMD_INJECT_FAILURE p2: failure types (MAVLink `FAILURE_TYPE`).
pub mod failure_type {
    /// No failure: restores the unit.
    pub const OK: u8 = 0;
    /// The unit is off / gives nothing.
    pub const OFF: u8 = 1;
    /// Stuck at its current value.
    pub const STUCK: u8 = 2;
    /// Garbage data.
    pub const GARBAGE: u8 = 3;
    /// Wrong values.
    pub const WRONG: u8 = 4;
    /// Slow (a motor: half its thrust).
    pub const SLOW: u8 = 5;
    /// Delayed.
    pub const DELAYED: u8 = 6;
    /// Intermittent.
    pub const INTERMITTENT: u8 = 7;
}

/// AUTOPILOT_VERSION `capabilities` (MAV_PROTOCOL_CAPABILITY bits), exactly what works:
/// MISSION_FLOAT 1 (MISSION_ITEM) | PARAM_FLOAT 2 | MISSION_INT 4 | COMMAND_INT 8 |
/// PARAM_ENCODE_BYTEWISE 16 (INT32 values bytewise in PARAM_VALUE's float; PX4 sets 2 and 16) |
/// SET_ATTITUDE_TARGET 64 |
/// SET_POSITION_TARGET_LOCAL_NED 128 | SET_POSITION_TARGET_GLOBAL_INT 256 | FLIGHT_TERMINATION
/// 2048 (MAV_CMD_DO_FLIGHTTERMINATION, `bridge::failure`) | MAVLINK2 8192 | MISSION_FENCE 16384 |
/// MISSION_RALLY 32768 (`mission::fence`, docs/geofence.md), and FTP 32 only when `ftp` (the FTP
/// server has a root, see `mavlink::ftp`). Not set (PX4 sets some): SET_ACTUATOR_TARGET,
/// TERRAIN, COMPASS_CALIBRATION (each gets its bit when it lands; docs/streams.md).
pub fn capabilities(ftp: bool) -> u64 {
    let base = 1 | 2 | 4 | 8 | 16 | 64 | 128 | 256 | 2048 | 8192 | 16384 | 32768;
    if ftp {
        base | CAPABILITY_FTP
    } else {
        base
    }
}

/// MAV_PROTOCOL_CAPABILITY_FTP.
pub const CAPABILITY_FTP: u64 = 32;

/// PX4 (main mode, sub mode) of `mode`; the sub mode is 0 outside AUTO and Orbit.
pub fn main_sub(mode: FlightMode) -> (u8, u8) {
    use auto_sub_mode as s;
    use main_mode as m;
    match mode {
        FlightMode::Manual => (m::MANUAL, 0),
        FlightMode::AltCtl => (m::ALTCTL, 0),
        FlightMode::PosCtl => (m::POSCTL, 0),
        FlightMode::Takeoff => (m::AUTO, s::TAKEOFF),
        FlightMode::Hold => (m::AUTO, s::LOITER),
        FlightMode::Mission => (m::AUTO, s::MISSION),
        FlightMode::Rtl => (m::AUTO, s::RTL),
        FlightMode::Land => (m::AUTO, s::LAND),
        FlightMode::Offboard => (m::OFFBOARD, 0),
        FlightMode::Stabilized => (m::STABILIZED, 0),
        FlightMode::Orbit => (m::POSCTL, POSCTL_SUB_MODE_ORBIT),
        FlightMode::FollowTarget => (m::AUTO, s::FOLLOW_TARGET),
    }
}

/// HEARTBEAT `custom_mode` as PX4 sends it: main mode in bits 16..23, sub mode in bits 24..31,
/// low 16 bits zero.
pub fn custom_mode(mode: FlightMode) -> u32 {
    let (main, sub) = main_sub(mode);
    (u32::from(main) << 16) | (u32::from(sub) << 24)
}

/// Mode from PX4 (main, sub), as in DO_SET_MODE (p2, p3). The sub mode is ignored outside AUTO (as
/// PX4 does); AUTO with sub 0 is Mission (as PX4 does). Modes Octolink does not have (ACRO 5,
/// AUTO.READY, PRECLAND, ...) give `None`; Orbit is entered with DO_ORBIT only.
pub fn mode_from_main_sub(main: u8, sub: u8) -> Option<FlightMode> {
    use auto_sub_mode as s;
    use main_mode as m;
    match main {
        m::MANUAL => Some(FlightMode::Manual),
        m::ALTCTL => Some(FlightMode::AltCtl),
        m::POSCTL => Some(FlightMode::PosCtl),
        m::AUTO => match sub {
            0 | s::MISSION => Some(FlightMode::Mission),
            s::TAKEOFF => Some(FlightMode::Takeoff),
            s::LOITER => Some(FlightMode::Hold),
            s::RTL => Some(FlightMode::Rtl),
            s::LAND => Some(FlightMode::Land),
            s::FOLLOW_TARGET => Some(FlightMode::FollowTarget),
            _ => None,
        },
        m::OFFBOARD => Some(FlightMode::Offboard),
        m::STABILIZED => Some(FlightMode::Stabilized),
        _ => None,
    }
}

/// Mode from a full `custom_mode` (SET_MODE message); the low 16 bits are ignored.
pub fn mode_from_custom_mode(custom_mode: u32) -> Option<FlightMode> {
    mode_from_main_sub(
        ((custom_mode >> 16) & 0xff) as u8,
        (custom_mode >> 24) as u8,
    )
}

/// HEARTBEAT `system_status`: standby, active, critical.
pub fn mav_state(status: SystemStatus) -> MavState {
    match status {
        SystemStatus::Standby => MavState::MAV_STATE_STANDBY,
        SystemStatus::Active => MavState::MAV_STATE_ACTIVE,
        SystemStatus::Critical => MavState::MAV_STATE_CRITICAL,
    }
}

/// EXTENDED_SYS_STATE `landed_state`.
pub fn mav_landed_state(state: LandedState) -> MavLandedState {
    match state {
        LandedState::OnGround => MavLandedState::MAV_LANDED_STATE_ON_GROUND,
        LandedState::InAir => MavLandedState::MAV_LANDED_STATE_IN_AIR,
        LandedState::Takeoff => MavLandedState::MAV_LANDED_STATE_TAKEOFF,
        LandedState::Landing => MavLandedState::MAV_LANDED_STATE_LANDING,
    }
}

/// MISSION_ACK `type` for a refused item or transfer.
pub fn mav_mission_result(e: ItemError) -> MavMissionResult {
    use MavMissionResult as R;
    match e {
        ItemError::Error => R::MAV_MISSION_ERROR,
        ItemError::UnsupportedFrame => R::MAV_MISSION_UNSUPPORTED_FRAME,
        ItemError::Unsupported => R::MAV_MISSION_UNSUPPORTED,
        ItemError::NoSpace => R::MAV_MISSION_NO_SPACE,
        ItemError::InvalidParam(n) => match n.clamp(1, 7) {
            1 => R::MAV_MISSION_INVALID_PARAM1,
            2 => R::MAV_MISSION_INVALID_PARAM2,
            3 => R::MAV_MISSION_INVALID_PARAM3,
            4 => R::MAV_MISSION_INVALID_PARAM4,
            5 => R::MAV_MISSION_INVALID_PARAM5_X,
            6 => R::MAV_MISSION_INVALID_PARAM6_Y,
            _ => R::MAV_MISSION_INVALID_PARAM7,
        },
        ItemError::InvalidSequence => R::MAV_MISSION_INVALID_SEQUENCE,
        ItemError::Cancelled => R::MAV_MISSION_OPERATION_CANCELLED,
    }
}

/// MISSION_CURRENT `mission_state`.
pub fn mav_mission_state(state: MissionState) -> MavMissionState {
    match state {
        MissionState::NoMission => MavMissionState::MISSION_STATE_NO_MISSION,
        MissionState::NotStarted => MavMissionState::MISSION_STATE_NOT_STARTED,
        MissionState::Active => MavMissionState::MISSION_STATE_ACTIVE,
        MissionState::Paused => MavMissionState::MISSION_STATE_PAUSED,
        MissionState::Complete => MavMissionState::MISSION_STATE_COMPLETE,
    }
}

/// STATUSTEXT `severity` of a firmware event severity (same syslog order).
pub fn mav_severity(severity: Severity) -> MavSeverity {
    match severity {
        Severity::Emergency => MavSeverity::MAV_SEVERITY_EMERGENCY,
        Severity::Alert => MavSeverity::MAV_SEVERITY_ALERT,
        Severity::Critical => MavSeverity::MAV_SEVERITY_CRITICAL,
        Severity::Error => MavSeverity::MAV_SEVERITY_ERROR,
        Severity::Warning => MavSeverity::MAV_SEVERITY_WARNING,
        Severity::Notice => MavSeverity::MAV_SEVERITY_NOTICE,
        Severity::Info => MavSeverity::MAV_SEVERITY_INFO,
    }
}

#[cfg(test)]
mod tests;
