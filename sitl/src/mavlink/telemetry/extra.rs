//! The messages MAVSDK Telemetry and ROS users read beyond the core set: HIGHRES_IMU, SCALED_IMU,
//! RAW_IMU, ODOMETRY, SYSTEM_TIME, SERVO_OUTPUT_RAW, ACTUATOR_OUTPUT_STATUS, ESTIMATOR_STATUS,
//! GPS_GLOBAL_ORIGIN and PROTOCOL_VERSION.
//!
//! The IMU is ideal (no noise, bias or delay) until sensor models exist: specific force is the
//! plant's acceleration minus gravity in body FRD axes, rates are the true body rates, the
//! magnetometer is a fixed earth field ([`EARTH_FIELD_NED_GAUSS`]) rotated into FRD, pressure is
//! the ISA standard atmosphere at the true altitude AMSL. RAW_IMU carries the SCALED_IMU values
//! (an ideal sensor with unit scale). Motor outputs are PWM µs, 1000 + 1000 · ω/ω_max while armed,
//! [`PWM_DISARMED_US`] when disarmed, as PX4's PWM_MAIN_DISn default.
//!
//! May use `context` (the [`Snapshot`]) and `firmware`.

// PROTOCOL_VERSION is deprecated in MAVLink but QGroundControl still asks for it at connect.
#![allow(deprecated)]

use crate::mavlink::context::Snapshot;
use ::mavlink::dialects::common::*;
use ::mavlink::MessageData;
use firmware::GRAVITY_M_S2;
use nalgebra::Vector3;

/// Earth magnetic field used by the ideal magnetometer, NED, gauss (about Zurich, PX4's SITL home).
pub const EARTH_FIELD_NED_GAUSS: [f64; 3] = [0.21, 0.01, 0.43];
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

/// Specific force (what an ideal accelerometer measures), body FRD, m/s^2: -9.81 on z at rest.
pub fn specific_force_frd_m_s2(s: &Snapshot) -> Vector3<f64> {
    let a = s.accel_ned_m_s2;
    let f_ned = Vector3::new(a[0], a[1], a[2] - GRAVITY_M_S2);
    s.state.rot_frd_to_ned.transpose() * f_ned
}

/// Ideal magnetometer, body FRD, gauss.
pub fn mag_frd_gauss(s: &Snapshot) -> Vector3<f64> {
    let m = EARTH_FIELD_NED_GAUSS;
    s.state.rot_frd_to_ned.transpose() * Vector3::new(m[0], m[1], m[2])
}

/// ISA static pressure at altitude `alt_amsl_m` (m), hPa (troposphere formula).
pub fn isa_pressure_hpa(alt_amsl_m: f64) -> f64 {
    1013.25 * (1.0 - 2.255_77e-5 * alt_amsl_m).max(0.0).powf(5.255_88)
}

fn sat_i16(v: f64) -> i16 {
    v.round().clamp(f64::from(i16::MIN), f64::from(i16::MAX)) as i16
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
    let st = s.state;
    let w = st.rate_frd_rad_s;
    Some(match id {
        HIGHRES_IMU_DATA::ID => {
            let f = specific_force_frd_m_s2(s);
            let m = mag_frd_gauss(s);
            let alt = s.origin.alt_amsl_m - st.pos_ned_m.z;
            MavMessage::HIGHRES_IMU(HIGHRES_IMU_DATA {
                time_usec: us(s.now_s),
                xacc: f.x as f32,
                yacc: f.y as f32,
                zacc: f.z as f32,
                xgyro: w.x as f32,
                ygyro: w.y as f32,
                zgyro: w.z as f32,
                xmag: m.x as f32,
                ymag: m.y as f32,
                zmag: m.z as f32,
                abs_pressure: isa_pressure_hpa(alt) as f32,
                diff_pressure: 0.0,
                pressure_alt: alt as f32,
                temperature: 25.0,
                // All 13 fields (acc, gyro, mag, abs/diff pressure, pressure alt, temperature).
                fields_updated: HighresImuUpdatedFlags::from_bits_truncate(0x1fff),
                id: 0,
            })
        }
        SCALED_IMU_DATA::ID => {
            let (acc, gyro, mag) = scaled(s);
            MavMessage::SCALED_IMU(SCALED_IMU_DATA {
                time_boot_ms: ms(s.now_s),
                xacc: acc[0],
                yacc: acc[1],
                zacc: acc[2],
                xgyro: gyro[0],
                ygyro: gyro[1],
                zgyro: gyro[2],
                xmag: mag[0],
                ymag: mag[1],
                zmag: mag[2],
                temperature: 2500,
            })
        }
        RAW_IMU_DATA::ID => {
            let (acc, gyro, mag) = scaled(s);
            MavMessage::RAW_IMU(RAW_IMU_DATA {
                time_usec: us(s.now_s),
                xacc: acc[0],
                yacc: acc[1],
                zacc: acc[2],
                xgyro: gyro[0],
                ygyro: gyro[1],
                zgyro: gyro[2],
                xmag: mag[0],
                ymag: mag[1],
                zmag: mag[2],
                id: 0,
                temperature: 2500,
            })
        }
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
        ESTIMATOR_STATUS_DATA::ID => MavMessage::ESTIMATOR_STATUS(ESTIMATOR_STATUS_DATA {
            time_usec: us(s.now_s),
            vel_ratio: 0.0,
            pos_horiz_ratio: 0.0,
            pos_vert_ratio: 0.0,
            mag_ratio: 0.0,
            hagl_ratio: 0.0,
            tas_ratio: 0.0,
            // As GPS_RAW_INT's h_acc / v_acc.
            pos_horiz_accuracy: 0.5,
            pos_vert_accuracy: 0.8,
            // Attitude, horizontal and vertical velocity, relative and absolute horizontal
            // position, absolute vertical position, predicted relative and absolute position.
            flags: EstimatorStatusFlags::from_bits_truncate(0x33f),
        }),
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

/// SCALED_IMU units: acceleration mG, rates mrad/s, field mgauss (FRD).
fn scaled(s: &Snapshot) -> ([i16; 3], [i16; 3], [i16; 3]) {
    let f = specific_force_frd_m_s2(s) / GRAVITY_M_S2 * 1000.0;
    let w = s.state.rate_frd_rad_s * 1000.0;
    let m = mag_frd_gauss(s) * 1000.0;
    (
        [sat_i16(f.x), sat_i16(f.y), sat_i16(f.z)],
        [sat_i16(w.x), sat_i16(w.y), sat_i16(w.z)],
        [sat_i16(m.x), sat_i16(m.y), sat_i16(m.z)],
    )
}
