//! The sensor and estimator messages: HIGHRES_IMU, SCALED_IMU, RAW_IMU, SCALED_PRESSURE and
//! GPS_RAW_INT report the last samples of the SITL's sensor models (`Snapshot::raw`, what the
//! flight software was given: noise, bias, latency and injected failures included);
//! ESTIMATOR_STATUS the flight software's estimator health (`Vehicle::estimator_status`: real
//! innovation test ratios and flags with EKF2_EN = 1); HIL_STATE_QUATERNION the ground truth
//! (`Snapshot::truth`). The position, attitude and odometry messages report the estimate
//! (`Snapshot::state`) in the parent module and [`super::extra`].
//!
//! A sensor that has delivered nothing yet (or is OFF) repeats its last sample; a GPS without a
//! sample for [`GPS_TIMEOUT_S`] reports no fix and no satellites (PX4's `vehicle_gps_position`
//! times out the same way for its failsafe). Units on the wire: SCALED_IMU mG, mrad/s, mgauss;
//! pressures hPa; GPS 1e-7 deg, mm, cm/s, HDOP/VDOP x100. May use `context` (the [`Snapshot`]),
//! [`crate::physics::sensors`] (the ISA pressure) and `firmware`.

use super::{cm_s, heading_cdeg, ms, quat, us};
use crate::mavlink::context::Snapshot;
use crate::physics::sensors::baro::isa_pressure_pa;
use ::mavlink::dialects::common::*;
use ::mavlink::MessageData;
use firmware::{Vec3, GRAVITY_M_S2};
use num_traits::FromPrimitive;

/// A GPS silent this long reports no fix, s.
pub const GPS_TIMEOUT_S: f64 = 1.0;
/// HDOP and VDOP reported with a fix (PX4's SensorGpsSim: 0.7 and 1.1).
pub const HDOP_VDOP: (f64, f64) = (0.7, 1.1);

fn sat_i16(v: f64) -> i16 {
    if v.is_nan() {
        return 0;
    }
    v.round().clamp(f64::from(i16::MIN), f64::from(i16::MAX)) as i16
}

/// Last IMU sample (specific force m/s^2, rate rad/s, FRD) and field (gauss, FRD).
fn imu(s: &Snapshot) -> (Vec3, Vec3, Vec3) {
    let i = s.raw.imu.unwrap_or_default();
    let m = s.raw.mag.map_or(Vec3::zeros(), |m| m.field_frd_gauss);
    (i.accel_frd_m_s2, i.gyro_frd_rad_s, m)
}

/// Barometric altitude AMSL, m, and its ISA pressure, hPa.
fn baro(s: &Snapshot) -> (f64, f64) {
    let alt = s.origin.alt_amsl_m + s.raw.baro.map_or(0.0, |b| b.alt_m);
    (alt, isa_pressure_pa(alt) / 100.0)
}

/// SCALED_IMU units: mG, mrad/s, mgauss.
fn scaled(s: &Snapshot) -> ([i16; 3], [i16; 3], [i16; 3]) {
    let (f, w, m) = imu(s);
    let v = |x: Vec3, k: f64| [sat_i16(x.x * k), sat_i16(x.y * k), sat_i16(x.z * k)];
    (v(f, 1000.0 / GRAVITY_M_S2), v(w, 1000.0), v(m, 1000.0))
}

/// Build one of this module's messages; `None` for other ids.
pub fn build(id: u32, s: &Snapshot) -> Option<MavMessage> {
    Some(match id {
        HIGHRES_IMU_DATA::ID => {
            let (f, w, m) = imu(s);
            let (alt, p_hpa) = baro(s);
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
                abs_pressure: p_hpa as f32,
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
        SCALED_PRESSURE_DATA::ID => MavMessage::SCALED_PRESSURE(SCALED_PRESSURE_DATA {
            time_boot_ms: ms(s.now_s),
            press_abs: baro(s).1 as f32,
            press_diff: 0.0,
            temperature: 2500,
            temperature_press_diff: 0,
        }),
        GPS_RAW_INT_DATA::ID => gps_raw_int(s),
        ESTIMATOR_STATUS_DATA::ID => {
            let e = s.vehicle.estimator_status();
            MavMessage::ESTIMATOR_STATUS(ESTIMATOR_STATUS_DATA {
                time_usec: us(s.now_s),
                vel_ratio: e.test_ratio_vel as f32,
                pos_horiz_ratio: e.test_ratio_pos as f32,
                pos_vert_ratio: e.test_ratio_hgt as f32,
                mag_ratio: e.test_ratio_mag as f32,
                hagl_ratio: e.test_ratio_rng as f32,
                tas_ratio: 0.0,
                pos_horiz_accuracy: e.pos_horiz_accuracy_m as f32,
                pos_vert_accuracy: e.pos_vert_accuracy_m as f32,
                flags: EstimatorStatusFlags::from_bits_truncate(e.flags),
            })
        }
        HIL_STATE_QUATERNION_DATA::ID => {
            let st = &s.truth;
            let p = st.pos_ned_m;
            let (lat, lon, alt) = s.origin.to_geodetic(p.x, p.y, p.z);
            let a = s.accel_ned_m_s2;
            // Specific force in body axes, milli-g.
            let g = Vec3::new(a[0], a[1], a[2] - GRAVITY_M_S2);
            let f = st.rot_frd_to_ned.transpose() * g / GRAVITY_M_S2 * 1000.0;
            let w = st.rate_frd_rad_s;
            MavMessage::HIL_STATE_QUATERNION(HIL_STATE_QUATERNION_DATA {
                time_usec: us(s.now_s),
                attitude_quaternion: quat(st),
                rollspeed: w.x as f32,
                pitchspeed: w.y as f32,
                yawspeed: w.z as f32,
                lat: (lat * 1e7).round() as i32,
                lon: (lon * 1e7).round() as i32,
                alt: (alt * 1000.0).round() as i32,
                vx: cm_s(st.vel_ned_m_s.x),
                vy: cm_s(st.vel_ned_m_s.y),
                vz: cm_s(st.vel_ned_m_s.z),
                ind_airspeed: 0,
                true_airspeed: 0,
                xacc: sat_i16(f.x),
                yacc: sat_i16(f.y),
                zacc: sat_i16(f.z),
            })
        }
        _ => return None,
    })
}

/// GPS_RAW_INT of the last fix (no fix after [`GPS_TIMEOUT_S`] without one).
fn gps_raw_int(s: &Snapshot) -> MavMessage {
    let fresh = s.gps_age_s.is_some_and(|a| a < GPS_TIMEOUT_S);
    let g = s.raw.gps.filter(|_| fresh).unwrap_or_default();
    let finite = g
        .pos_ned_m
        .iter()
        .chain(g.vel_ned_m_s.iter())
        .all(|v| v.is_finite());
    let (lat, lon, alt) = if fresh && finite {
        let p = g.pos_ned_m;
        let (lat, lon, alt) = s.origin.to_geodetic(p.x, p.y, p.z);
        (
            (lat * 1e7).round() as i32,
            (lon * 1e7).round() as i32,
            (alt * 1000.0).round() as i32,
        )
    } else {
        (0, 0, 0)
    };
    let v = if finite { g.vel_ned_m_s } else { Vec3::zeros() };
    let gs = v.xy().norm();
    let fix = if fresh {
        GpsFixType::from_u8(g.fix_type).unwrap_or(GpsFixType::GPS_FIX_TYPE_NO_FIX)
    } else {
        GpsFixType::GPS_FIX_TYPE_NO_FIX
    };
    let dop = |d: f64| if fresh { (d * 100.0) as u16 } else { u16::MAX };
    let mm = |m: f64| {
        if fresh {
            (m * 1000.0).clamp(0.0, 4e9) as u32
        } else {
            u32::MAX
        }
    };
    MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
        time_usec: us((s.now_s - g.age_s).max(0.0)),
        lat,
        lon,
        alt,
        eph: dop(HDOP_VDOP.0),
        epv: dop(HDOP_VDOP.1),
        vel: (gs * 100.0).min(65_534.0) as u16,
        cog: if gs > 0.1 {
            heading_cdeg(v.y.atan2(v.x))
        } else {
            0
        },
        fix_type: fix,
        satellites_visible: if fresh { g.satellites } else { 0 },
        alt_ellipsoid: alt,
        h_acc: mm(g.eph_m),
        v_acc: mm(g.epv_m),
        vel_acc: if fresh { 250 } else { u32::MAX },
        hdg_acc: 0,
        yaw: 0,
    })
}
