//! Telemetry: builds the MAVLink messages a PX4 autopilot streams, from the simulated vehicle, and
//! schedules them at PX4's per-link default rates ([`sets`]; changeable with SET_MESSAGE_INTERVAL).
//! Positions, attitude and odometry report the flight software's estimate (`Snapshot::state`);
//! the sensor messages, ESTIMATOR_STATUS and the ground truth (HIL_STATE_QUATERNION) are built in
//! [`sensors`]; odometry, outputs and time in [`extra`].
//! One [`Scheduler`] serves one link (PX4 runs one `Mavlink` instance, with its own streams, per
//! link): the bridge keeps one per endpoint. HEARTBEAT's interval cannot be changed (PX4's
//! `MavlinkReceiver::set_message_interval` refuses it), so no peer can make the vehicle go silent.
//! Wire units: lat/lon 1e-7 deg, altitudes mm, velocities cm/s, headings cdeg.
//!
//! May use `context` (the [`Snapshot`] it reads), `px4` (mode, state and landed-state encodings), the mission module (for
//! MISSION_CURRENT), [`crate::physics`] (battery) and `firmware`.

use crate::mavlink::context::Snapshot;
use crate::mavlink::px4;
use ::mavlink::dialects::common::*;
use ::mavlink::MessageData;
use firmware::commander::FlightMode;
use firmware::so3::euler_zyx;
use firmware::state::VehicleState;
use nalgebra::{Rotation3, UnitQuaternion};
use num_traits::FromPrimitive;
pub use sets::LinkMode;

pub mod extra;
pub mod sensors;
pub mod sets;

/// Octolink's version in AUTOPILOT_VERSION (major.minor.patch, reported as PX4-style 1.15.0 so that
/// ground stations' version gates pass).
pub const FLIGHT_SW_VERSION: u32 = (1 << 24) | (15 << 16) | (255);

/// DEBUG_VECT name of the estimated external force (x, y, z = north, east, down, N).
pub const EST_FORCE_NAME: &str = "EST_F";
/// DEBUG_VECT name of the estimated external torque (x, y, z = body FRD axes, N m).
pub const EST_TORQUE_NAME: &str = "EST_T";
/// NAMED_VALUE_FLOAT name of the estimated true mass (kg).
pub const EST_MASS_NAME: &str = "EST_MASS";

/// Whether `id` can be streamed on a link ([`sets::STREAMABLE`]).
pub fn streamable(id: u32) -> bool {
    sets::STREAMABLE.contains(&id)
}

/// Message ids that can be requested once with REQUEST_MESSAGE besides the streamable ones.
#[allow(deprecated)] // PROTOCOL_VERSION: QGroundControl still asks for it.
pub const ON_REQUEST: [u32; 3] = [
    AUTOPILOT_VERSION_DATA::ID,
    PROTOCOL_VERSION_DATA::ID,
    FLIGHT_INFORMATION_DATA::ID,
];

/// HEARTBEAT base_mode for a mode and armed state, as PX4's HEARTBEAT stream derives it from the
/// control mode: CUSTOM_MODE_ENABLED 1, SAFETY_ARMED 128, MANUAL_INPUT 64 for the pilot modes,
/// STABILIZE 16 wherever attitude is controlled, AUTO 4 | GUIDED 8 for the navigator's modes;
/// Offboard is 1 | 16 = 17, Manual (multicopter: attitude stabilised) 81, Position 81, Hold 29.
pub fn base_mode(mode: FlightMode, armed: bool) -> u8 {
    let mut b = 1u8; // custom mode enabled
    if armed {
        b |= 128;
    }
    b |= match mode {
        FlightMode::Manual | FlightMode::Stabilized | FlightMode::AltCtl | FlightMode::PosCtl => {
            64 | 16
        }
        FlightMode::Offboard => 16,
        FlightMode::Takeoff
        | FlightMode::Hold
        | FlightMode::Mission
        | FlightMode::Rtl
        | FlightMode::Land
        | FlightMode::Orbit
        | FlightMode::FollowTarget => 4 | 8 | 16,
    };
    b
}

// Rounded, not truncated: tick k of the 1 kHz loop is k ms (k * 0.001 * 1000 may land just below
// k), the timestamp the ULog gives the same tick.
fn ms(now_s: f64) -> u32 {
    (now_s * 1000.0).round() as u32
}

fn us(now_s: f64) -> u64 {
    (now_s * 1e6).round() as u64
}

/// Attitude quaternion [w, x, y, z] (body FRD -> NED) of `state`, as MAVLink and ULog carry it.
pub fn quat(state: &VehicleState) -> [f32; 4] {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
        state.rot_frd_to_ned,
    ));
    [q.w as f32, q.i as f32, q.j as f32, q.k as f32]
}

fn geodetic(s: &Snapshot) -> (i32, i32, i32) {
    let p = s.state.pos_ned_m;
    let (lat, lon, alt) = s.origin.to_geodetic(p.x, p.y, p.z);
    (
        (lat * 1e7).round() as i32,
        (lon * 1e7).round() as i32,
        (alt * 1000.0).round() as i32,
    )
}

fn cm_s(v: f64) -> i16 {
    (v * 100.0).round().clamp(i16::MIN as f64, i16::MAX as f64) as i16
}

fn heading_cdeg(yaw_rad: f64) -> u16 {
    ((yaw_rad.to_degrees().rem_euclid(360.0)) * 100.0).round() as u16 % 36000
}

fn relative_alt_m(s: &Snapshot) -> f64 {
    let home_z = s.vehicle.commander().home_ned_m().map_or(0.0, |h| h.z);
    home_z - s.state.pos_ned_m.z
}

/// Every message `id` stands for in the current snapshot, appended to `out`: DEBUG_VECT is two
/// messages (EST_F and EST_T), any other id at most one ([`build`]). Nothing while the
/// estimator is off.
pub fn build_all(id: u32, s: &Snapshot, out: &mut Vec<MavMessage>) {
    if id == DEBUG_VECT_DATA::ID {
        if let Some((f, t)) = estimate_vectors(s) {
            out.push(debug_vect(s.now_s, EST_FORCE_NAME, f));
            out.push(debug_vect(s.now_s, EST_TORQUE_NAME, t));
        }
    } else if let Some(m) = build(id, s) {
        out.push(m);
    }
}

/// The estimated external force (NED, N) and torque (FRD, N m), or `None` while the estimator is
/// off. The torque is the estimator's generalized (roll-pitch-yaw) torque mapped to body axes,
/// `tau_b = Q(eta)^-T tau_eta` (seed eq. 17); at the RPY singularity (pitch +-90 deg) it is NaN.
fn estimate_vectors(s: &Snapshot) -> Option<([f64; 3], [f64; 3])> {
    let e = s.vehicle.wrench_estimate()?;
    let eta = euler_zyx(&s.state.rot_frd_to_ned);
    let t = e
        .torque_frd_nm(&eta)
        .unwrap_or_else(|_| firmware::Vec3::repeat(f64::NAN));
    let f = e.force_ned_n;
    Some(([f.x, f.y, f.z], [t.x, t.y, t.z]))
}

fn debug_vect(now_s: f64, name: &str, v: [f64; 3]) -> MavMessage {
    MavMessage::DEBUG_VECT(DEBUG_VECT_DATA {
        time_usec: us(now_s),
        x: v[0] as f32,
        y: v[1] as f32,
        z: v[2] as f32,
        name: name.into(),
    })
}

/// Build message `id` for the current snapshot; `None` if Octolink does not produce it.
pub fn build(id: u32, s: &Snapshot) -> Option<MavMessage> {
    if let Some(m) = sensors::build(id, s) {
        return Some(m);
    }
    let c = s.vehicle.commander();
    let st = &s.state;
    let rpy = euler_zyx(&st.rot_frd_to_ned);
    let w = st.rate_frd_rad_s;
    Some(match id {
        ORBIT_EXECUTION_STATUS_DATA::ID => return orbit::orbit_execution_status(s),
        HEARTBEAT_DATA::ID => MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: px4::custom_mode(c.mode()),
            mavtype: MavType::from_u8(s.mav_type).unwrap_or(MavType::MAV_TYPE_QUADROTOR),
            autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
            base_mode: MavModeFlag::from_bits_truncate(base_mode(c.mode(), c.armed())),
            system_status: px4::mav_state(c.system_status()),
            mavlink_version: 3,
        }),
        SYS_STATUS_DATA::ID => {
            // gyro 1, accel 2, mag 4, abs pressure 8, GPS 32, motor outputs 0x8000,
            // geofence 0x100000 (healthy unless breached), AHRS 0x200000, battery 0x2000000,
            // pre-arm check 0x10000000.
            let sensors =
                0x1 | 0x2 | 0x4 | 0x8 | 0x20 | 0x8000 | 0x10_0000 | 0x20_0000 | 0x200_0000;
            // Health: mag, baro and GPS as the estimator fuses them; pre-arm also waits for it
            // to converge ("ekf2 not ready"), as PX4's health report does.
            let e = s.vehicle.estimator_status();
            let unhealthy = (if e.mag_ok { 0 } else { 0x4 })
                | (if e.baro_ok { 0 } else { 0x8 })
                | (if e.gps_ok { 0 } else { 0x20 });
            let prearm_ok = !c.armed() && c.landed() && s.battery.remaining() > 0.0 && e.converged;
            let mut health = if prearm_ok || c.armed() {
                (sensors & !unhealthy) | 0x1000_0000
            } else {
                sensors & !unhealthy
            };
            if s.vehicle.geofence_status(&s.state).breached {
                health &= !0x10_0000;
            }
            MavMessage::SYS_STATUS(SYS_STATUS_DATA {
                onboard_control_sensors_present: MavSysStatusSensor::from_bits_truncate(
                    sensors | 0x1000_0000,
                ),
                onboard_control_sensors_enabled: MavSysStatusSensor::from_bits_truncate(
                    sensors | 0x1000_0000,
                ),
                onboard_control_sensors_health: MavSysStatusSensor::from_bits_truncate(health),
                load: 100,
                voltage_battery: (s.battery.voltage_v() * 1000.0) as u16,
                current_battery: (s.battery.current_a() * 100.0) as i16,
                battery_remaining: (s.battery.remaining() * 100.0).round() as i8,
                // mavlink-bindgen's Default for a bitflag type is its first flag, not empty.
                onboard_control_sensors_present_extended: MavSysStatusSensorExtended::empty(),
                onboard_control_sensors_enabled_extended: MavSysStatusSensorExtended::empty(),
                onboard_control_sensors_health_extended: MavSysStatusSensorExtended::empty(),
                ..Default::default()
            })
        }
        ATTITUDE_DATA::ID => MavMessage::ATTITUDE(ATTITUDE_DATA {
            time_boot_ms: ms(s.now_s),
            roll: rpy.x as f32,
            pitch: rpy.y as f32,
            yaw: rpy.z as f32,
            rollspeed: w.x as f32,
            pitchspeed: w.y as f32,
            yawspeed: w.z as f32,
        }),
        ATTITUDE_QUATERNION_DATA::ID => {
            let q = quat(st);
            MavMessage::ATTITUDE_QUATERNION(ATTITUDE_QUATERNION_DATA {
                time_boot_ms: ms(s.now_s),
                q1: q[0],
                q2: q[1],
                q3: q[2],
                q4: q[3],
                rollspeed: w.x as f32,
                pitchspeed: w.y as f32,
                yawspeed: w.z as f32,
                repr_offset_q: [0.0; 4],
            })
        }
        LOCAL_POSITION_NED_DATA::ID => MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
            time_boot_ms: ms(s.now_s),
            x: st.pos_ned_m.x as f32,
            y: st.pos_ned_m.y as f32,
            z: st.pos_ned_m.z as f32,
            vx: st.vel_ned_m_s.x as f32,
            vy: st.vel_ned_m_s.y as f32,
            vz: st.vel_ned_m_s.z as f32,
        }),
        GLOBAL_POSITION_INT_DATA::ID => {
            let (lat, lon, alt) = geodetic(s);
            MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                time_boot_ms: ms(s.now_s),
                lat,
                lon,
                alt,
                relative_alt: (relative_alt_m(s) * 1000.0).round() as i32,
                vx: cm_s(st.vel_ned_m_s.x),
                vy: cm_s(st.vel_ned_m_s.y),
                vz: cm_s(st.vel_ned_m_s.z),
                hdg: heading_cdeg(rpy.z),
            })
        }
        MISSION_CURRENT_DATA::ID => crate::mavlink::mission::mission_current(s.vehicle),
        VFR_HUD_DATA::ID => {
            let v = st.vel_ned_m_s;
            let (_, _, alt_mm) = geodetic(s);
            let thrust = s.vehicle.last_thrust_fraction();
            MavMessage::VFR_HUD(VFR_HUD_DATA {
                airspeed: (v.x * v.x + v.y * v.y).sqrt() as f32,
                groundspeed: (v.x * v.x + v.y * v.y).sqrt() as f32,
                alt: alt_mm as f32 / 1000.0,
                climb: -v.z as f32,
                heading: (rpy.z.to_degrees().rem_euclid(360.0)) as i16,
                throttle: (thrust * 100.0).round() as u16,
            })
        }
        ALTITUDE_DATA::ID => {
            let amsl = s.origin.alt_amsl_m - st.pos_ned_m.z;
            MavMessage::ALTITUDE(ALTITUDE_DATA {
                time_usec: us(s.now_s),
                altitude_monotonic: amsl as f32,
                altitude_amsl: amsl as f32,
                altitude_local: -st.pos_ned_m.z as f32,
                altitude_relative: relative_alt_m(s) as f32,
                altitude_terrain: f32::NAN,
                bottom_clearance: (-st.pos_ned_m.z) as f32,
            })
        }
        BATTERY_STATUS_DATA::ID => {
            let b = s.battery;
            let cell_mv = (b.voltage_v() / 4.0 * 1000.0) as u16;
            let mut voltages = [u16::MAX; 10];
            voltages[..4].iter_mut().for_each(|v| *v = cell_mv);
            MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
                current_consumed: b.consumed_mah() as i32,
                energy_consumed: -1,
                temperature: i16::MAX,
                voltages,
                current_battery: (b.current_a() * 100.0) as i16,
                id: 0,
                battery_function: MavBatteryFunction::MAV_BATTERY_FUNCTION_ALL,
                mavtype: MavBatteryType::MAV_BATTERY_TYPE_LIPO,
                battery_remaining: (b.remaining() * 100.0).round() as i8,
                time_remaining: 0,
                charge_state: MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_OK,
                mode: MavBatteryMode::MAV_BATTERY_MODE_UNKNOWN,
                fault_bitmask: MavBatteryFault::empty(),
                voltages_ext: [0; 4],
            })
        }
        AUTOPILOT_VERSION_DATA::ID => MavMessage::AUTOPILOT_VERSION(AUTOPILOT_VERSION_DATA {
            capabilities: MavProtocolCapability::from_bits_truncate(px4::capabilities(s.ftp)),
            uid: 0x4f43_544f_4c49_4e4b + u64::from(s.system_id),
            flight_sw_version: FLIGHT_SW_VERSION,
            vendor_id: 0,
            product_id: 0,
            ..Default::default()
        }),
        HOME_POSITION_DATA::ID => {
            let home = c.home_ned_m()?;
            let (lat, lon, alt) = s.origin.to_geodetic(home.x, home.y, home.z);
            MavMessage::HOME_POSITION(HOME_POSITION_DATA {
                latitude: (lat * 1e7).round() as i32,
                longitude: (lon * 1e7).round() as i32,
                altitude: (alt * 1000.0).round() as i32,
                x: home.x as f32,
                y: home.y as f32,
                z: home.z as f32,
                q: [1.0, 0.0, 0.0, 0.0],
                approach_x: 0.0,
                approach_y: 0.0,
                approach_z: 0.0,
                time_usec: us(s.now_s),
            })
        }
        EXTENDED_SYS_STATE_DATA::ID => MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
            vtol_state: MavVtolState::MAV_VTOL_STATE_UNDEFINED,
            landed_state: px4::mav_landed_state(c.landed_state()),
        }),
        DEBUG_VECT_DATA::ID => {
            let (f, _) = estimate_vectors(s)?;
            debug_vect(s.now_s, EST_FORCE_NAME, f)
        }
        NAMED_VALUE_FLOAT_DATA::ID => MavMessage::NAMED_VALUE_FLOAT(NAMED_VALUE_FLOAT_DATA {
            time_boot_ms: ms(s.now_s),
            value: s.vehicle.estimated_mass_kg()? as f32,
            name: EST_MASS_NAME.into(),
        }),
        _ => return extra::build(id, s),
    })
}

/// The stream phase of the vehicle with MAVLink system id `system_id` (0..1): 0 for system 1,
/// so a single vehicle streams exactly as before, then the fractional parts of multiples of the
/// golden ratio, which spread any number of vehicles evenly over each stream's interval.
pub fn stream_phase(system_id: u8) -> f64 {
    const GOLDEN_FRACTION: f64 = 0.618_033_988_749_894_8;
    (f64::from(system_id.saturating_sub(1)) * GOLDEN_FRACTION).fract()
}

/// One link's streams: per message its interval (s; `None` = off) and next due time (s).
#[derive(Clone, Debug)]
pub struct Scheduler {
    mode: LinkMode,
    streams: Vec<(u32, Option<f64>, f64)>,
}

impl Default for Scheduler {
    /// An Onboard link.
    fn default() -> Self {
        Self::new(LinkMode::Onboard)
    }
}

impl Scheduler {
    /// A link in `mode`, every message at its default ([`LinkMode::defaults`]; others off), each
    /// first due at once (t = 0 s).
    pub fn new(mode: LinkMode) -> Self {
        Self::with_phase(mode, 0.0)
    }

    /// [`Scheduler::new`] with every stream's first send `phase` (0..1, a fraction of its own
    /// interval; clamped) after t = 0 s. Vehicles of one process get different phases
    /// ([`stream_phase`]), so their 1 Hz, 5 Hz... messages do not all fall due on the same tick,
    /// as the streams of PX4 instances started at different times do not.
    pub fn with_phase(mode: LinkMode, phase: f64) -> Self {
        let phase = if phase.is_finite() {
            phase.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let mut s = Self {
            mode,
            streams: Vec::with_capacity(sets::STREAMABLE.len()),
        };
        for id in sets::STREAMABLE {
            let iv = s.default_interval_s(id);
            s.streams.push((id, iv, iv.map_or(0.0, |iv| phase * iv)));
        }
        s
    }

    /// The link's mode.
    pub fn mode(&self) -> LinkMode {
        self.mode
    }

    /// Default interval of `id` on this link, s (`None`: off by default).
    pub fn default_interval_s(&self, id: u32) -> Option<f64> {
        self.mode
            .defaults()
            .iter()
            .find(|d| d.0 == id)
            .map(|d| 1.0 / d.1)
    }

    /// Whether `id` can be streamed.
    pub fn knows(&self, id: u32) -> bool {
        self.streams.iter().any(|s| s.0 == id)
    }

    /// SET_MESSAGE_INTERVAL semantics: `interval_us` -1 stops, 0 restores the default, > 0 sets
    /// (µs; floored at 1 ms). Returns false, changing nothing, for a message that cannot be
    /// streamed and for HEARTBEAT (its 1 s interval is fixed, as PX4's).
    pub fn set_interval(&mut self, id: u32, interval_us: f64, now_s: f64) -> bool {
        if id == HEARTBEAT_DATA::ID || interval_us.is_nan() {
            return false;
        }
        let default = self.default_interval_s(id);
        let Some(s) = self.streams.iter_mut().find(|s| s.0 == id) else {
            return false;
        };
        s.1 = if interval_us < 0.0 {
            None
        } else if interval_us == 0.0 {
            default
        } else {
            Some((interval_us * 1e-6).max(0.001))
        };
        s.2 = now_s;
        true
    }

    /// Current interval of `id`, s (`None` = stopped or unknown).
    pub fn interval_s(&self, id: u32) -> Option<f64> {
        self.streams.iter().find(|s| s.0 == id).and_then(|s| s.1)
    }

    /// Ids due at `now_s`; advances their due times.
    pub fn due(&mut self, now_s: f64, out: &mut Vec<u32>) {
        for s in self.streams.iter_mut() {
            if let Some(iv) = s.1 {
                if now_s + 1e-9 >= s.2 {
                    out.push(s.0);
                    s.2 = if now_s - s.2 > iv {
                        now_s + iv
                    } else {
                        s.2 + iv
                    };
                }
            }
        }
    }
}

mod orbit;
#[cfg(test)]
mod tests;
