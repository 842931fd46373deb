//! The messages MAVSDK Telemetry and ROS users read beyond the core set: ODOMETRY (the estimate),
//! SYSTEM_TIME, SERVO_OUTPUT_RAW, ACTUATOR_OUTPUT_STATUS, GPS_GLOBAL_ORIGIN and PROTOCOL_VERSION
//! (the IMU, pressure, GPS and estimator messages are in [`super::sensors`]). Motor outputs are PWM µs, 1000 + 1000 · ω/ω_max while armed,
//! [`PWM_DISARMED_US`] when disarmed, as PX4's PWM_MAIN_DISn default.
//!
//! May use `context` (the [`Snapshot`]) and `firmware`.

// PROTOCOL_VERSION is deprecated in MAVLink but QGroundControl still asks for it at connect.
#![allow(deprecated)]

use crate::mavlink::context::Snapshot;
use ::mavlink::dialects::common::*;
use ::mavlink::MessageData;

/// PWM sent for a motor while disarmed, µs (PX4's PWM_MAIN_DISn default).
pub const PWM_DISARMED_US: u16 = 900;
/// MAVLink protocol version served in PROTOCOL_VERSION (2.0 = 200; 1.0 = 100 is the minimum).
pub const PROTOCOL_VERSION_CURRENT: u16 = 200;

fn ms(now_s: f64) -> u32 {
    (now_s * 1000.0) as u32
}

fn us(now_s: f64) -> u64 {
    (now_s * 1e6) as u64
}

/// Motor outputs, PWM µs, motor order; 0 beyond the rotor count.
pub fn motor_pwm_us(s: &Snapshot) -> [u16; 16] {
    let af = &s.vehicle.model().airframe;
    let n = af.rotor_count().min(16);
    let armed = s.vehicle.commander().armed();
    let mut out = [0u16; 16];
    for (i, o) in out.iter_mut().enumerate().take(n) {
        *o = if armed {
            let w = s.omega_cmd_rad_s.get(i).copied().unwrap_or(0.0);
            let u = (w / af.omega_max_rad_s).clamp(0.0, 1.0);
            (1000.0 + 1000.0 * u).round() as u16
        } else {
            PWM_DISARMED_US
        };
    }
    out
}

/// Build one of this module's messages; `None` for other ids.
pub fn build(id: u32, s: &Snapshot) -> Option<MavMessage> {
    let st = &s.state;
    let w = st.rate_frd_rad_s;
    Some(match id {
        ODOMETRY_DATA::ID => {
            // As PX4's ODOMETRY stream: pose in LOCAL_NED, velocity in BODY_FRD.
            let v_frd = st.rot_frd_to_ned.transpose() * st.vel_ned_m_s;
            let mut pose_cov = [0.0f32; 21];
            let mut vel_cov = [0.0f32; 21];
            // Diagonal of the upper-right triangle, row-major: indices 0, 6, 11, 15, 18, 20.
            for i in [0usize, 6, 11, 15, 18, 20] {
                if let Some(c) = pose_cov.get_mut(i) {
                    *c = 1e-4;
                }
                if let Some(c) = vel_cov.get_mut(i) {
                    *c = 1e-4;
                }
            }
            MavMessage::ODOMETRY(ODOMETRY_DATA {
                time_usec: us(s.now_s),
                x: st.pos_ned_m.x as f32,
                y: st.pos_ned_m.y as f32,
                z: st.pos_ned_m.z as f32,
                q: super::quat(st),
                vx: v_frd.x as f32,
                vy: v_frd.y as f32,
                vz: v_frd.z as f32,
                rollspeed: w.x as f32,
                pitchspeed: w.y as f32,
                yawspeed: w.z as f32,
                pose_covariance: pose_cov,
                velocity_covariance: vel_cov,
                frame_id: MavFrame::MAV_FRAME_LOCAL_NED,
                child_frame_id: MavFrame::MAV_FRAME_BODY_FRD,
                reset_counter: 0,
                estimator_type: MavEstimatorType::MAV_ESTIMATOR_TYPE_AUTOPILOT,
                quality: 100,
            })
        }
        SYSTEM_TIME_DATA::ID => {
            let unix_us = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_micros() as u64);
            MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA {
                time_unix_usec: unix_us,
                time_boot_ms: ms(s.now_s),
            })
        }
        SERVO_OUTPUT_RAW_DATA::ID => {
            let p = motor_pwm_us(s);
            MavMessage::SERVO_OUTPUT_RAW(SERVO_OUTPUT_RAW_DATA {
                time_usec: us(s.now_s) as u32,
                servo1_raw: p[0],
                servo2_raw: p[1],
                servo3_raw: p[2],
                servo4_raw: p[3],
                servo5_raw: p[4],
                servo6_raw: p[5],
                servo7_raw: p[6],
                servo8_raw: p[7],
                port: 0,
                servo9_raw: p[8],
                servo10_raw: p[9],
                servo11_raw: p[10],
                servo12_raw: p[11],
                servo13_raw: p[12],
                servo14_raw: p[13],
                servo15_raw: p[14],
                servo16_raw: p[15],
            })
        }
        ACTUATOR_OUTPUT_STATUS_DATA::ID => {
            let p = motor_pwm_us(s);
            let n = s.vehicle.model().airframe.rotor_count().min(16);
            let mut actuator = [0.0f32; 32];
            for (a, v) in actuator.iter_mut().zip(p.iter()).take(n) {
                *a = f32::from(*v);
            }
            MavMessage::ACTUATOR_OUTPUT_STATUS(ACTUATOR_OUTPUT_STATUS_DATA {
                time_usec: us(s.now_s),
                active: n as u32,
                actuator,
            })
        }
        GPS_GLOBAL_ORIGIN_DATA::ID => MavMessage::GPS_GLOBAL_ORIGIN(GPS_GLOBAL_ORIGIN_DATA {
            latitude: (s.origin.lat_deg * 1e7).round() as i32,
            longitude: (s.origin.lon_deg * 1e7).round() as i32,
            altitude: (s.origin.alt_amsl_m * 1000.0).round() as i32,
            time_usec: us(s.now_s),
        }),
        PROTOCOL_VERSION_DATA::ID => MavMessage::PROTOCOL_VERSION(PROTOCOL_VERSION_DATA {
            version: PROTOCOL_VERSION_CURRENT,
            min_version: 100,
            max_version: PROTOCOL_VERSION_CURRENT,
            spec_version_hash: [0; 8],
            library_version_hash: [0; 8],
        }),
        _ => return None,
    })
}
