//! The logged topics: PX4's uORB names and fields (the subset Octolink has values for, same names,
//! types and units, so Flight Review and PlotJuggler layouts find them) and Octolink's own
//! (`external_wrench_estimate`, `ground_effect`, `allocation`). Fields are packed in the order
//! given (ULog readers use the format, not C alignment). The first field of every topic is
//! `uint64_t timestamp` (µs since boot). Frames as PX4: NED local frame, FRD body, quaternions
//! w-x-y-z body FRD -> NED. [`Rec`] builds one sample; [`Topic::size`] checks it.
//! May use `firmware` (flight modes) and the standard library.

pub use super::topics_estimation::{
    ESTIMATOR_INNOVATIONS, ESTIMATOR_STATUS, SENSOR_COMBINED, VEHICLE_GPS_POSITION,
};

/// One topic: name and fields `(type, name)` (ULog types: `uint8_t` .. `double`, `bool`,
/// `char`; arrays as `float[3]`).
#[derive(Debug)]
pub struct Topic {
    /// uORB topic name.
    pub name: &'static str,
    /// Fields in order.
    pub fields: &'static [(&'static str, &'static str)],
}

fn type_size(ty: &str) -> usize {
    let (base, n) = match ty.split_once('[') {
        Some((b, rest)) => (b, rest.trim_end_matches(']').parse().unwrap_or(0)),
        None => (ty, 1),
    };
    let s = match base {
        "int8_t" | "uint8_t" | "bool" | "char" => 1,
        "int16_t" | "uint16_t" => 2,
        "int32_t" | "uint32_t" | "float" => 4,
        "int64_t" | "uint64_t" | "double" => 8,
        _ => 0,
    };
    s * n
}

impl Topic {
    /// Bytes of one sample.
    pub fn size(&self) -> usize {
        self.fields.iter().map(|(t, _)| type_size(t)).sum()
    }

    /// The 'F' format string: `name:type field;type field;...`.
    pub fn format_string(&self) -> String {
        let mut s = format!("{}:", self.name);
        for (t, n) in self.fields {
            s.push_str(t);
            s.push(' ');
            s.push_str(n);
            s.push(';');
        }
        s
    }
}

/// One sample being built, field by field in format order.
#[derive(Clone, Debug, Default)]
pub struct Rec(Vec<u8>);

impl Rec {
    /// A sample starting with `timestamp_us`.
    pub fn at(timestamp_us: u64) -> Self {
        Self(timestamp_us.to_le_bytes().to_vec())
    }
    /// Append a u64.
    pub fn u64(mut self, v: u64) -> Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// Append a u32.
    pub fn u32(mut self, v: u32) -> Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// Append a u16.
    pub fn u16(mut self, v: u16) -> Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// Append a u8.
    pub fn u8(mut self, v: u8) -> Self {
        self.0.push(v);
        self
    }
    /// Append a bool.
    pub fn bool(self, v: bool) -> Self {
        self.u8(u8::from(v))
    }
    /// Append an f32 (from f64).
    pub fn f32(mut self, v: f64) -> Self {
        self.0.extend_from_slice(&(v as f32).to_le_bytes());
        self
    }
    /// Append an f64.
    pub fn f64(mut self, v: f64) -> Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// Append `N` f32s.
    pub fn f32s<const N: usize>(self, v: [f64; N]) -> Self {
        v.into_iter().fold(self, Rec::f32)
    }
    /// Bytes so far.
    pub fn len(&self) -> usize {
        self.0.len()
    }
    /// No bytes yet.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
    /// The sample's bytes.
    pub fn into_bytes(self) -> Vec<u8> {
        self.0
    }
}

/// PX4 `vehicle_status`: arming (`arming_state` 1 disarmed, 2 armed), navigation state
/// (`nav_state`, PX4's NAVIGATION_STATE_*, see [`nav_state`]), failsafe.
pub static VEHICLE_STATUS: Topic = Topic {
    name: "vehicle_status",
    fields: &[
        ("uint64_t", "timestamp"),
        ("uint64_t", "armed_time"),
        ("uint64_t", "takeoff_time"),
        ("uint8_t", "arming_state"),
        ("uint64_t", "nav_state_timestamp"),
        ("uint8_t", "nav_state_user_intention"),
        ("uint8_t", "nav_state"),
        ("bool", "failsafe"),
        ("uint8_t", "vehicle_type"),
        ("uint8_t", "system_type"),
        ("uint8_t", "system_id"),
        ("uint8_t", "component_id"),
        ("bool", "pre_flight_checks_pass"),
    ],
};

/// PX4 `vehicle_local_position`: NED about the EKF origin (m, m/s, m/s^2), heading rad, origin.
pub static VEHICLE_LOCAL_POSITION: Topic = Topic {
    name: "vehicle_local_position",
    fields: &[
        ("uint64_t", "timestamp"),
        ("uint64_t", "timestamp_sample"),
        ("bool", "xy_valid"),
        ("bool", "z_valid"),
        ("bool", "v_xy_valid"),
        ("bool", "v_z_valid"),
        ("float", "x"),
        ("float", "y"),
        ("float", "z"),
        ("float", "vx"),
        ("float", "vy"),
        ("float", "vz"),
        ("float", "ax"),
        ("float", "ay"),
        ("float", "az"),
        ("float", "heading"),
        ("bool", "xy_global"),
        ("bool", "z_global"),
        ("uint64_t", "ref_timestamp"),
        ("double", "ref_lat"),
        ("double", "ref_lon"),
        ("float", "ref_alt"),
        ("float", "dist_bottom"),
        ("bool", "dist_bottom_valid"),
    ],
};

/// PX4 `vehicle_global_position`: lat/lon deg (double), alt m AMSL.
pub static VEHICLE_GLOBAL_POSITION: Topic = Topic {
    name: "vehicle_global_position",
    fields: &[
        ("uint64_t", "timestamp"),
        ("uint64_t", "timestamp_sample"),
        ("double", "lat"),
        ("double", "lon"),
        ("float", "alt"),
        ("float", "alt_ellipsoid"),
        ("bool", "lat_lon_valid"),
        ("bool", "alt_valid"),
    ],
};

/// PX4 `vehicle_attitude`: q (w, x, y, z) body FRD -> NED.
pub static VEHICLE_ATTITUDE: Topic = Topic {
    name: "vehicle_attitude",
    fields: &[
        ("uint64_t", "timestamp"),
        ("uint64_t", "timestamp_sample"),
        ("float[4]", "q"),
        ("float[4]", "delta_q_reset"),
        ("uint8_t", "quat_reset_counter"),
    ],
};

/// PX4 `vehicle_attitude_setpoint`: q_d (w, x, y, z), thrust_body (FRD, normalised -1..1).
pub static VEHICLE_ATTITUDE_SETPOINT: Topic = Topic {
    name: "vehicle_attitude_setpoint",
    fields: &[
        ("uint64_t", "timestamp"),
        ("float", "yaw_sp_move_rate"),
        ("float[4]", "q_d"),
        ("float[3]", "thrust_body"),
    ],
};

/// PX4 `vehicle_angular_velocity`: xyz body FRD rad/s, its derivative rad/s^2.
pub static VEHICLE_ANGULAR_VELOCITY: Topic = Topic {
    name: "vehicle_angular_velocity",
    fields: &[
        ("uint64_t", "timestamp"),
        ("uint64_t", "timestamp_sample"),
        ("float[3]", "xyz"),
        ("float[3]", "xyz_derivative"),
    ],
};

/// PX4 `vehicle_rates_setpoint`: roll, pitch, yaw rates rad/s (FRD), thrust_body normalised.
pub static VEHICLE_RATES_SETPOINT: Topic = Topic {
    name: "vehicle_rates_setpoint",
    fields: &[
        ("uint64_t", "timestamp"),
        ("float", "roll"),
        ("float", "pitch"),
        ("float", "yaw"),
        ("float[3]", "thrust_body"),
        ("bool", "reset_integral"),
    ],
};

/// PX4 `trajectory_setpoint`: NED position m, velocity m/s, acceleration m/s^2, jerk m/s^3, yaw
/// rad, yawspeed rad/s (NaN: not set).
pub static TRAJECTORY_SETPOINT: Topic = Topic {
    name: "trajectory_setpoint",
    fields: &[
        ("uint64_t", "timestamp"),
        ("float[3]", "position"),
        ("float[3]", "velocity"),
        ("float[3]", "acceleration"),
        ("float[3]", "jerk"),
        ("float", "yaw"),
        ("float", "yawspeed"),
    ],
};

/// PX4 `actuator_motors`: control[12], each motor's command normalised 0..1 (NaN: unused).
pub static ACTUATOR_MOTORS: Topic = Topic {
    name: "actuator_motors",
    fields: &[
        ("uint64_t", "timestamp"),
        ("uint64_t", "timestamp_sample"),
        ("uint16_t", "reversible_flags"),
        ("float[12]", "control"),
    ],
};

/// PX4 `actuator_outputs`: noutputs, output[16] (Octolink: rotor speed commands, rad/s).
pub static ACTUATOR_OUTPUTS: Topic = Topic {
    name: "actuator_outputs",
    fields: &[
        ("uint64_t", "timestamp"),
        ("uint32_t", "noutputs"),
        ("float[16]", "output"),
    ],
};

/// PX4 `battery_status`: voltage V, current A, discharged mAh, remaining 0..1, warning
/// (0 none, 1 low, 2 critical, 3 emergency).
pub static BATTERY_STATUS: Topic = Topic {
    name: "battery_status",
    fields: &[
        ("uint64_t", "timestamp"),
        ("bool", "connected"),
        ("float", "voltage_v"),
        ("float", "current_a"),
        ("float", "discharged_mah"),
        ("float", "remaining"),
        ("uint8_t", "cell_count"),
        ("uint8_t", "warning"),
    ],
};

/// PX4 `vehicle_land_detected`.
pub static VEHICLE_LAND_DETECTED: Topic = Topic {
    name: "vehicle_land_detected",
    fields: &[
        ("uint64_t", "timestamp"),
        ("bool", "freefall"),
        ("bool", "ground_contact"),
        ("bool", "maybe_landed"),
        ("bool", "landed"),
    ],
};

/// PX4 `failsafe_flags` (the conditions Octolink's commander watches).
pub static FAILSAFE_FLAGS: Topic = Topic {
    name: "failsafe_flags",
    fields: &[
        ("uint64_t", "timestamp"),
        ("bool", "home_position_invalid"),
        ("bool", "offboard_control_signal_lost"),
        ("bool", "manual_control_signal_lost"),
        ("bool", "gcs_connection_lost"),
        ("uint8_t", "battery_warning"),
        ("bool", "battery_low_remaining_time"),
        ("bool", "geofence_breached"),
    ],
};

/// Octolink `external_wrench_estimate`: force NED N, torque (generalised, roll/pitch/yaw) N m,
/// estimated mass kg (NaN: no estimator running).
pub static EXTERNAL_WRENCH_ESTIMATE: Topic = Topic {
    name: "external_wrench_estimate",
    fields: &[
        ("uint64_t", "timestamp"),
        ("float[3]", "force_ned_n"),
        ("float[3]", "torque_nm"),
        ("float", "mass_kg"),
        ("bool", "valid"),
    ],
};

/// Octolink `ground_effect`: per-rotor ground/ceiling thrust gain k_i (1 = none), motor order.
pub static GROUND_EFFECT: Topic = Topic {
    name: "ground_effect",
    fields: &[
        ("uint64_t", "timestamp"),
        ("uint8_t", "rotor_count"),
        ("float[8]", "gain"),
        ("float", "effect_thrust_n"),
    ],
};

/// Octolink `allocation`: wrench asked for vs produced ([u_T N, tau_x, tau_y, tau_z N m FRD]),
/// rotor speeds rad/s, saturation.
pub static ALLOCATION: Topic = Topic {
    name: "allocation",
    fields: &[
        ("uint64_t", "timestamp"),
        ("float[4]", "asked"),
        ("float[4]", "produced"),
        ("float[8]", "omega_rad_s"),
        ("bool", "saturated"),
    ],
};

/// Every topic, in msg_id order of the files written.
pub static ALL: [&Topic; 20] = [
    &VEHICLE_STATUS,
    &VEHICLE_LOCAL_POSITION,
    &VEHICLE_GLOBAL_POSITION,
    &VEHICLE_ATTITUDE,
    &VEHICLE_ATTITUDE_SETPOINT,
    &VEHICLE_ANGULAR_VELOCITY,
    &VEHICLE_RATES_SETPOINT,
    &TRAJECTORY_SETPOINT,
    &ACTUATOR_MOTORS,
    &ACTUATOR_OUTPUTS,
    &BATTERY_STATUS,
    &VEHICLE_LAND_DETECTED,
    &FAILSAFE_FLAGS,
    &EXTERNAL_WRENCH_ESTIMATE,
    &GROUND_EFFECT,
    &ALLOCATION,
    &SENSOR_COMBINED,
    &VEHICLE_GPS_POSITION,
    &ESTIMATOR_STATUS,
    &ESTIMATOR_INNOVATIONS,
];

/// PX4 `vehicle_status.nav_state` numbers (NAVIGATION_STATE_*).
pub mod nav_state {
    /// MANUAL.
    pub const MANUAL: u8 = 0;
    /// ALTCTL.
    pub const ALTCTL: u8 = 1;
    /// POSCTL.
    pub const POSCTL: u8 = 2;
    /// AUTO_MISSION.
    pub const AUTO_MISSION: u8 = 3;
    /// AUTO_LOITER.
    pub const AUTO_LOITER: u8 = 4;
    /// AUTO_RTL.
    pub const AUTO_RTL: u8 = 5;
    /// OFFBOARD.
    pub const OFFBOARD: u8 = 14;
    /// STAB.
    pub const STAB: u8 = 15;
    /// AUTO_TAKEOFF.
    pub const AUTO_TAKEOFF: u8 = 17;
    /// AUTO_LAND.
    pub const AUTO_LAND: u8 = 18;
    /// AUTO_FOLLOW_TARGET.
    pub const AUTO_FOLLOW_TARGET: u8 = 19;
    /// ORBIT.
    pub const ORBIT: u8 = 21;
}

/// PX4 `nav_state` of a flight mode.
pub fn nav_state_of(mode: firmware::commander::FlightMode) -> u8 {
    use firmware::commander::FlightMode as M;
    match mode {
        M::Manual => nav_state::MANUAL,
        M::AltCtl => nav_state::ALTCTL,
        M::PosCtl => nav_state::POSCTL,
        M::Stabilized => nav_state::STAB,
        M::Takeoff => nav_state::AUTO_TAKEOFF,
        M::Hold => nav_state::AUTO_LOITER,
        M::Mission => nav_state::AUTO_MISSION,
        M::Rtl => nav_state::AUTO_RTL,
        M::Land => nav_state::AUTO_LAND,
        M::Offboard => nav_state::OFFBOARD,
        M::Orbit => nav_state::ORBIT,
        M::FollowTarget => nav_state::AUTO_FOLLOW_TARGET,
    }
}
