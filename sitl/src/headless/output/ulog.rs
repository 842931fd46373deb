//! `flight.ulg` of a headless run (`octolink run`), so a seed reproduction opens in PlotJuggler,
//! pyulog or Flight Review: the recorded rows (every `decimation`-th, at `output.record_rate_hz`)
//! as PX4 topics, written by the storage wing's ULog writer without dropping a sample.
//!
//! A headless run has no commander: `vehicle_status` says armed, OFFBOARD (the scenario's
//! trajectory is the setpoint). What a row does not hold is NaN (velocity, produced wrench,
//! estimated mass); topics without a source in a run (battery, failsafe flags, land detector,
//! attitude and rate setpoints) are not logged. Fields: `docs/logging.md`. May use the sibling
//! [`super::row`] and [`super::recorder`], and the storage wing.

use super::recorder::Recorder;
use super::row::Row;
use crate::storage::ulog::topics::{self as t, nav_state, Rec, Topic};
use crate::storage::ulog::{UlogWriter, SYS_NAME};
use firmware::airframe::MAX_ROTORS;
use firmware::params::Params;
use nalgebra::UnitQuaternion;
use std::path::Path;

/// The topics of a headless log, in msg_id order.
pub static TOPICS: [&Topic; 9] = [
    &t::VEHICLE_STATUS,
    &t::VEHICLE_LOCAL_POSITION,
    &t::VEHICLE_ATTITUDE,
    &t::VEHICLE_ANGULAR_VELOCITY,
    &t::TRAJECTORY_SETPOINT,
    &t::ACTUATOR_OUTPUTS,
    &t::EXTERNAL_WRENCH_ESTIMATE,
    &t::GROUND_EFFECT,
    &t::ALLOCATION,
];

fn rotors8(v: &[f64; MAX_ROTORS], n: usize) -> [f64; 8] {
    let mut a = [f64::NAN; 8];
    for (i, x) in a.iter_mut().enumerate().take(n.min(MAX_ROTORS)) {
        *x = v[i];
    }
    a
}

fn samples(row: &Row, estimator: bool) -> Vec<(&'static Topic, Rec)> {
    let ts = (row.time_s * 1e6).round() as u64;
    let [p0, p1, p2] = row.pos_ned_m;
    let [r, pi, y] = row.euler_rpy_rad;
    let q = UnitQuaternion::from_euler_angles(r, pi, y);
    let n = row.rotor_count;
    let mut outputs = [0.0; 16];
    for (o, w) in outputs.iter_mut().zip(row.rotor_omega_rad_s.iter().take(n)) {
        *o = *w;
    }
    let nan3 = [f64::NAN; 3];
    let mut v = vec![
        (
            &t::VEHICLE_STATUS,
            Rec::at(ts)
                .u64(0)
                .u64(0)
                .u8(2)
                .u64(0)
                .u8(nav_state::OFFBOARD)
                .u8(nav_state::OFFBOARD)
                .bool(false)
                .u8(1)
                .u8(2)
                .u8(1)
                .u8(1)
                .bool(true),
        ),
        (
            &t::VEHICLE_LOCAL_POSITION,
            Rec::at(ts)
                .u64(ts)
                .bool(true)
                .bool(true)
                .bool(false)
                .bool(false)
                .f32s([p0, p1, p2])
                .f32s([f64::NAN; 6])
                .f32(y)
                .bool(false)
                .bool(false)
                .u64(0)
                .f64(f64::NAN)
                .f64(f64::NAN)
                .f32(f64::NAN)
                .f32(row.env.and_then(|e| e.gear_height_m).unwrap_or(f64::NAN))
                .bool(row.env.is_some_and(|e| e.gear_height_m.is_some())),
        ),
        (
            &t::VEHICLE_ATTITUDE,
            Rec::at(ts)
                .u64(ts)
                .f32s([q.w, q.i, q.j, q.k])
                .f32s([0.0; 4])
                .u8(0),
        ),
        (
            &t::VEHICLE_ANGULAR_VELOCITY,
            Rec::at(ts).u64(ts).f32s(row.rate_frd_rad_s).f32s(nan3),
        ),
        (
            &t::TRAJECTORY_SETPOINT,
            Rec::at(ts)
                .f32s(row.pos_des_ned_m)
                .f32s(nan3)
                .f32s(nan3)
                .f32s(nan3)
                .f32(f64::NAN)
                .f32(f64::NAN),
        ),
        (
            &t::ACTUATOR_OUTPUTS,
            Rec::at(ts).u32(n as u32).f32s(outputs),
        ),
        (
            &t::EXTERNAL_WRENCH_ESTIMATE,
            Rec::at(ts)
                .f32s(if estimator { row.est_force_n } else { nan3 })
                .f32s(if estimator { row.est_torque_nm } else { nan3 })
                .f32(f64::NAN)
                .bool(estimator),
        ),
    ];
    if let Some(e) = row.env {
        v.push((
            &t::GROUND_EFFECT,
            Rec::at(ts)
                .u8(n as u8)
                .f32s(rotors8(&e.rotor_gain, n))
                .f32(e.effect_thrust_n),
        ));
    }
    let [tx, ty, tz] = row.torque_frd_nm;
    v.push((
        &t::ALLOCATION,
        Rec::at(ts)
            .f32s([row.thrust_n, tx, ty, tz])
            .f32s([f64::NAN; 4])
            .f32s(rotors8(&row.rotor_omega_rad_s, n))
            .bool(false),
    ));
    v
}

/// Write the recorded rows of `recorder` to `path` (scenario `name`; `estimator`: the run's
/// estimator was active, so its estimate is logged). Blocks until the file is on disk.
pub fn write_ulog(
    recorder: &Recorder,
    path: &Path,
    name: &str,
    estimator: bool,
) -> std::io::Result<()> {
    let info = [
        ("sys_name", SYS_NAME),
        ("ver_sw", env!("CARGO_PKG_VERSION")),
        ("ver_hw", "OCTOLINK_HEADLESS"),
        ("scenario", name),
    ];
    let start_us = recorder
        .output_rows()
        .next()
        .map_or(0, |r| (r.time_s * 1e6).round() as u64);
    let mut w = UlogWriter::create(path, start_us, &info, &Params::new(), &TOPICS)?;
    w.set_lossless(true);
    for row in recorder.output_rows() {
        for (topic, rec) in samples(row, estimator) {
            w.data(topic, rec);
        }
    }
    let failed = w.stats().errors.load(std::sync::atomic::Ordering::Relaxed);
    w.close();
    if failed > 0 {
        return Err(std::io::Error::other(format!(
            "{failed} write error(s) on {}",
            path.display()
        )));
    }
    Ok(())
}
