//! One ULog sample of the sensor and estimator topics from a SITL vehicle after its tick: the
//! last sample of each sensor model (`sensor_combined`, `vehicle_gps_position`) and the flight
//! software's estimator health and innovations (`estimator_status`, `estimator_innovations`).
//! Topic formats: [`crate::storage::ulog::topics_estimation`]. May use the vehicle, the storage
//! wing's topics and geodesy.

use super::vehicle::SimVehicle;
use crate::storage::ulog::topics::{Rec, Topic};
use crate::storage::ulog::topics_estimation as t;

/// The four topics at `ts_us` (µs since boot).
pub fn estimation(sim: &SimVehicle, ts_us: u64) -> Vec<(&'static Topic, Rec)> {
    let raw = sim.sensor_suite().last();
    let imu = raw.imu.unwrap_or_default();
    let dt_us = (imu.dt_s * 1e6).round() as u32;
    let g = raw.gps.unwrap_or_default();
    let origin = sim.bridge().origin;
    let p = g.pos_ned_m;
    let (lat, lon, alt) = origin.to_geodetic(p.x, p.y, p.z);
    let age_us = (g.age_s * 1e6) as u64;
    let e = sim.vehicle().estimator_status();
    let i = &e.innovations;
    vec![
        (
            &t::SENSOR_COMBINED,
            Rec::at(ts_us)
                .f32s(imu.gyro_frd_rad_s.into())
                .u32(dt_us)
                .f32s(imu.accel_frd_m_s2.into())
                .u32(dt_us),
        ),
        (
            &t::VEHICLE_GPS_POSITION,
            Rec::at(ts_us)
                .u64(ts_us.saturating_sub(age_us))
                .f64(lat)
                .f64(lon)
                .f64(alt)
                .f32(g.eph_m)
                .f32(g.epv_m)
                .f32(g.vel_ned_m_s.x)
                .f32(g.vel_ned_m_s.y)
                .f32(g.vel_ned_m_s.z)
                .u8(if raw.gps.is_some() { g.fix_type } else { 0 })
                .u8(g.satellites),
        ),
        (
            &t::ESTIMATOR_STATUS,
            Rec::at(ts_us)
                .f32(e.test_ratio_vel)
                .f32(e.test_ratio_pos)
                .f32(e.test_ratio_hgt)
                .f32(e.test_ratio_mag)
                .f32(e.test_ratio_rng)
                .f32(e.pos_horiz_accuracy_m)
                .f32(e.pos_vert_accuracy_m)
                .u16(e.flags)
                .bool(!e.mag_ok),
        ),
        (
            &t::ESTIMATOR_INNOVATIONS,
            Rec::at(ts_us)
                .f32s([i.gps_vel_ned_m_s.x, i.gps_vel_ned_m_s.y])
                .f32(i.gps_vel_ned_m_s.z)
                .f32s([i.gps_pos_ned_m.x, i.gps_pos_ned_m.y])
                .f32(i.gps_pos_ned_m.z)
                .f32(i.baro_hgt_m)
                .f32(i.heading_rad)
                .f32(i.rng_hgt_m),
        ),
    ]
}
