//! The context one inbound message (or one telemetry pass) is handled in: the time, the flight
//! software, the state it sees, its sensors, and what telemetry needs from outside the vehicle
//! ([`SnapExtra`]: battery, origin, MAV_TYPE, acceleration).
//!
//! Also the telemetry [`Snapshot`] (everything telemetry reads at one instant). Owns no state.
//! May use `firmware`, [`crate::physics`] (battery) and [`geo`](crate::mavlink::geo).

use crate::mavlink::geo::GeoOrigin;
use crate::physics::battery::Battery;
use crate::physics::core::CoreVehicle;
use firmware::sensors::SensorFrame;
use firmware::state::VehicleState;
use firmware::vehicle::Sensors;

/// Everything the bridge and the mission protocol act on while handling one message.
pub struct LinkCtx<'a> {
    /// Simulation time since boot, s.
    pub now_s: f64,
    /// The flight software (requests, parameters, mission).
    pub vehicle: &'a mut CoreVehicle,
    /// The state the flight software sees (local NED about the origin, m, m/s; FRD body).
    pub state: &'a VehicleState,
    /// Its sensors at this instant.
    pub sensors: &'a Sensors,
    /// Battery, origin, MAV_TYPE and acceleration for replies that are telemetry messages.
    pub extra: &'a SnapExtra,
    /// The message being handled arrived signed with a key the vehicle accepts (MAVLink 2
    /// signing). Hook for the signing work: always false until the transport verifies
    /// signatures. A signed link may force-disarm in flight (see `bridge::commands`).
    pub link_is_signed: bool,
}

impl LinkCtx<'_> {
    /// A telemetry snapshot at this instant (for messages requested with a command).
    pub fn snapshot(&self) -> Snapshot<'_> {
        self.extra.snapshot(self.now_s, self.state, self.vehicle)
    }

    /// Home altitude AMSL, m (the origin's altitude without a home).
    pub fn home_amsl_m(&self) -> f64 {
        self.extra.origin.alt_amsl_m - self.home_z_m()
    }

    /// Home's local z (NED, m; 0 without a home).
    pub fn home_z_m(&self) -> f64 {
        self.vehicle.commander().home_ned_m().map_or(0.0, |h| h.z)
    }
}

/// Everything telemetry reads, at one instant.
pub struct Snapshot<'a> {
    /// Simulation time since boot, s.
    pub now_s: f64,
    /// The flight software's state estimate (`Vehicle::estimate`: the EKF's with EKF2_EN = 1,
    /// else the true state it was given): what the position and attitude messages report.
    pub state: VehicleState,
    /// Ground truth (local NED about the origin, FRD body), for HIL_STATE_QUATERNION.
    pub truth: VehicleState,
    /// The last sample of each sensor model (`physics::sensors`), for the sensor messages.
    pub raw: SensorFrame,
    /// Time since the last GPS sample, s (None: none yet).
    pub gps_age_s: Option<f64>,
    /// Acceleration, NED, m/s^2 (for HIL_STATE_QUATERNION).
    pub accel_ned_m_s2: [f64; 3],
    /// The flight software.
    pub vehicle: &'a CoreVehicle,
    /// Battery.
    pub battery: &'a Battery,
    /// Geodetic origin of the local frame (NED origin on the ground at home).
    pub origin: &'a GeoOrigin,
    /// MAV_TYPE to report (2 quad, 13 hexa, 14 octo).
    pub mav_type: u8,
    /// System id (for targets).
    pub system_id: u8,
    /// MAVLink FTP is served (a data directory is the root): AUTOPILOT_VERSION says so.
    pub ftp: bool,
    /// Last rotor speed commands, rad/s, motor order (0 when disarmed), for SERVO_OUTPUT_RAW.
    pub omega_cmd_rad_s: [f64; firmware::airframe::MAX_ROTORS],
}

/// What the bridge needs to build replies outside the vehicle: battery, origin, type, acceleration.
#[derive(Clone, Copy, Debug)]
pub struct SnapExtra {
    /// Battery (a copy of this tick's state).
    pub battery: Battery,
    /// Local origin (geodetic position of local NED (0, 0, 0)).
    pub origin: GeoOrigin,
    /// MAV_TYPE (2 quad, 13 hexa, 14 octo).
    pub mav_type: u8,
    /// System id.
    pub system_id: u8,
    /// Acceleration, NED, m/s^2.
    pub accel_ned_m_s2: [f64; 3],
    /// MAVLink FTP is served (see [`Snapshot::ftp`]).
    pub ftp: bool,
    /// Last rotor speed commands, rad/s (see [`Snapshot::omega_cmd_rad_s`]).
    pub omega_cmd_rad_s: [f64; firmware::airframe::MAX_ROTORS],
    /// The last sample of each sensor (see [`Snapshot::raw`]).
    pub raw: SensorFrame,
    /// Simulation time of the last GPS sample, s (None: none yet).
    pub gps_last_s: Option<f64>,
}

impl SnapExtra {
    /// A telemetry snapshot at `now_s` (s since boot) of the true state `state`; the messages
    /// report the vehicle's estimate.
    pub fn snapshot<'b>(
        &'b self,
        now_s: f64,
        state: &'b VehicleState,
        vehicle: &'b CoreVehicle,
    ) -> Snapshot<'b> {
        Snapshot {
            now_s,
            state: vehicle.estimate(),
            truth: *state,
            raw: self.raw,
            gps_age_s: self.gps_last_s.map(|t| (now_s - t).max(0.0)),
            accel_ned_m_s2: self.accel_ned_m_s2,
            vehicle,
            battery: &self.battery,
            origin: &self.origin,
            mav_type: self.mav_type,
            system_id: self.system_id,
            ftp: self.ftp,
            omega_cmd_rad_s: self.omega_cmd_rad_s,
        }
    }
}
