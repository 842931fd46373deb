//! One ULog sample of each topic from a SITL vehicle after its tick: the state the flight
//! software sees (as MAVLink telemetry reports it, so the log and the telemetry of one flight
//! agree), the flight software's decisions of the tick, the plant's rotor and ground-effect
//! state, the battery. Topic formats: [`crate::storage::ulog::topics`]; what each field holds:
//! `docs/logging.md`. May use the vehicle, the storage wing's topics, telemetry's quaternion and
//! geodesy.

use super::vehicle::SimVehicle;
use crate::mavlink::telemetry::quat;
use crate::storage::ulog::topics::{self as t, nav_state_of, Rec, Topic};
use firmware::airframe::MAX_ROTORS;
use firmware::Vec3;

/// Flight facts kept between samples (times of arming, takeoff and mode changes, µs).
#[derive(Clone, Copy, Debug, Default)]
pub struct StatusTimes {
    /// Last arming, µs since boot (0: never).
    pub armed_us: u64,
    /// Last takeoff (left the ground armed), µs (0: never).
    pub takeoff_us: u64,
    /// Last change of nav_state, µs.
    pub nav_state_us: u64,
    /// (armed, nav_state, failsafe) at the last sample.
    pub last: Option<(bool, u8, bool)>,
    /// Landed at the last sample.
    pub landed: bool,
}

impl StatusTimes {
    /// Update with the vehicle at `ts_us`; true when arming, nav_state or failsafe changed.
    pub fn update(&mut self, sim: &SimVehicle, ts_us: u64) -> bool {
        let c = sim.vehicle().commander();
        let now = (c.armed(), nav_state_of(c.mode()), c.failsafe_active());
        let changed = self.last != Some(now);
        if let Some((was_armed, nav, _)) = self.last {
            if now.0 && !was_armed {
                self.armed_us = ts_us;
            }
            if now.1 != nav {
                self.nav_state_us = ts_us;
            }
        } else if now.0 {
            self.armed_us = ts_us;
        }
        if self.landed && !c.landed() && c.armed() {
            self.takeoff_us = ts_us;
        }
        self.landed = c.landed();
        self.last = Some(now);
        changed
    }
}

/// vehicle_status.
pub fn status(sim: &SimVehicle, ts_us: u64, times: &StatusTimes) -> (&'static Topic, Rec) {
    let c = sim.vehicle().commander();
    let nav = nav_state_of(c.mode());
    let rec = Rec::at(ts_us)
        .u64(times.armed_us)
        .u64(times.takeoff_us)
        .u8(if c.armed() { 2 } else { 1 })
        .u64(times.nav_state_us)
        .u8(nav)
        .u8(nav)
        .bool(c.failsafe_active())
        .u8(1)
        .u8(sim.mav_type())
        .u8(sim.bridge().system_id)
        .u8(1)
        .bool(true);
    (&t::VEHICLE_STATUS, rec)
}

/// The slow topics (10 Hz and on change): status, battery, land detector, failsafe flags.
pub fn slow(
    sim: &SimVehicle,
    now_s: f64,
    ts_us: u64,
    times: &StatusTimes,
) -> Vec<(&'static Topic, Rec)> {
    let v = sim.vehicle();
    let c = v.commander();
    let p = v.params();
    let b = sim.battery();
    let rem = b.remaining();
    let warning = if rem <= p.bat_emergen_thr() {
        3
    } else if rem <= p.bat_crit_thr() {
        2
    } else if rem <= p.bat_low_thr() {
        1
    } else {
        0
    };
    let gcs_lost = sim
        .bridge()
        .gcs_heartbeat_s
        .is_none_or(|h| now_s - h > p.com_dl_loss_t_s());
    let of_lost = c
        .offboard_setpoint_age_s(now_s)
        .is_some_and(|a| a > p.com_of_loss_t_s());
    let landed = c.landed();
    vec![
        status(sim, ts_us, times),
        (
            &t::BATTERY_STATUS,
            Rec::at(ts_us)
                .bool(true)
                .f32(b.voltage_v())
                .f32(b.current_a())
                .f32(b.consumed_mah())
                .f32(rem)
                .u8(4)
                .u8(warning),
        ),
        (
            &t::VEHICLE_LAND_DETECTED,
            Rec::at(ts_us)
                .bool(false)
                .bool(sim.plant().on_ground())
                .bool(landed)
                .bool(landed),
        ),
        (
            &t::FAILSAFE_FLAGS,
            Rec::at(ts_us)
                .bool(c.home_ned_m().is_none())
                .bool(of_lost)
                .bool(false)
                .bool(gcs_lost)
                .u8(warning)
                .bool(false)
                .bool(v.geofence_status(&sim.estimate()).breached),
        ),
    ]
}

fn arr8(v: &[f64; MAX_ROTORS], n: usize) -> [f64; 8] {
    let mut a = [f64::NAN; 8];
    for (i, x) in a.iter_mut().enumerate().take(n.min(MAX_ROTORS)) {
        *x = v[i];
    }
    a
}

/// Quaternion [w, x, y, z] of the attitude `rot` (FRD -> NED).
fn quat_of(rot: firmware::Mat3) -> [f64; 4] {
    let st = firmware::state::VehicleState {
        rot_frd_to_ned: rot,
        ..firmware::state::VehicleState::at_rest(Vec3::zeros())
    };
    let q = quat(&st);
    [q[0].into(), q[1].into(), q[2].into(), q[3].into()]
}

/// The fast topics (OCT_LOG_RATE): position, attitude, rates, setpoints, actuators, allocation,
/// ground effect, wrench estimate.
pub fn fast(sim: &SimVehicle, ts_us: u64) -> Vec<(&'static Topic, Rec)> {
    // The flight software's estimate, as the telemetry reports it (the truth with EKF2_EN 0).
    let st = sim.vehicle().estimate();
    let v = sim.vehicle();
    let origin = sim.bridge().origin;
    let (p, vel) = (st.pos_ned_m, st.vel_ned_m_s);
    let a = sim.plant().accel_ned_m_s2();
    let q = quat(&st);
    let q64 = [q[0].into(), q[1].into(), q[2].into(), q[3].into()];
    let yaw = firmware::so3::yaw_of(&st.rot_frd_to_ned);
    let (lat, lon, alt) = origin.to_geodetic(p.x, p.y, p.z);
    let w = st.rate_frd_rad_s;
    let dw = sim.plant().ang_accel_frd_rad_s2();
    let gear = sim.plant().gear_height_m();
    let out = sim.last_output();
    let max_thrust = v.model().airframe.max_thrust_n().max(1e-9);
    let n = v.model().airframe.rotor_count();
    let omega_max = v.model().airframe.omega_max_rad_s.max(1e-9);
    let thrust_n = out.map_or(0.0, |o| o.commanded.thrust_n);
    let thrust_body = [0.0, 0.0, -thrust_n / max_thrust];
    let reference = out.and_then(|o| o.reference);
    let nan3 = [f64::NAN; 3];
    let (sp_pos, sp_vel, sp_acc, sp_jerk, sp_yaw, sp_yawrate) = match reference {
        Some(r) => (
            r.pos_ned_m.into(),
            r.vel_ned_m_s.into(),
            r.acc_ned_m_s2.into(),
            r.jerk_ned_m_s3.into(),
            r.yaw_rad,
            r.yaw_rate_rad_s,
        ),
        None => (nan3, nan3, nan3, nan3, f64::NAN, f64::NAN),
    };
    let (rot_d, rate_d) = out.map_or((None, None), |o| o.attitude_desired);
    let q_d = rot_d.map_or([f64::NAN; 4], quat_of);
    let rate_sp = rate_d.map_or(nan3, Into::into);
    let omega_cmd = out.map_or([0.0; MAX_ROTORS], |o| o.allocation.omega_rad_s);
    let mut motors = [f64::NAN; 12];
    for (i, m) in motors.iter_mut().enumerate().take(n.min(MAX_ROTORS)) {
        *m = (omega_cmd[i] / omega_max).clamp(0.0, 1.0);
    }
    let mut outputs = [0.0; 16];
    for (i, o) in outputs.iter_mut().enumerate().take(n.min(MAX_ROTORS)) {
        *o = omega_cmd[i];
    }
    let wrench4 = |w: &firmware::state::Wrench| {
        [
            w.thrust_n,
            w.torque_frd_nm.x,
            w.torque_frd_nm.y,
            w.torque_frd_nm.z,
        ]
    };
    let asked = out.map_or([0.0; 4], |o| wrench4(&o.commanded));
    let produced = out.map_or([0.0; 4], |o| wrench4(&o.allocation.produced));
    let gains = sim.plant().proximity_gains();
    let effect = sim.plant().proximity_wrench().thrust_n;
    vec![
        (
            &t::VEHICLE_LOCAL_POSITION,
            Rec::at(ts_us)
                .u64(ts_us)
                .bool(true)
                .bool(true)
                .bool(true)
                .bool(true)
                .f32s([p.x, p.y, p.z, vel.x, vel.y, vel.z, a.x, a.y, a.z, yaw])
                .bool(true)
                .bool(true)
                .u64(0)
                .f64(origin.lat_deg)
                .f64(origin.lon_deg)
                .f32(origin.alt_amsl_m)
                .f32(gear.unwrap_or(f64::NAN))
                .bool(gear.is_some()),
        ),
        (
            &t::VEHICLE_GLOBAL_POSITION,
            Rec::at(ts_us)
                .u64(ts_us)
                .f64(lat)
                .f64(lon)
                .f32(alt)
                .f32(alt)
                .bool(true)
                .bool(true),
        ),
        (
            &t::VEHICLE_ATTITUDE,
            Rec::at(ts_us).u64(ts_us).f32s(q64).f32s([0.0; 4]).u8(0),
        ),
        (
            &t::VEHICLE_ATTITUDE_SETPOINT,
            Rec::at(ts_us)
                .f32(if sp_yawrate.is_nan() { 0.0 } else { sp_yawrate })
                .f32s(q_d)
                .f32s(thrust_body),
        ),
        (
            &t::VEHICLE_ANGULAR_VELOCITY,
            Rec::at(ts_us)
                .u64(ts_us)
                .f32s([w.x, w.y, w.z])
                .f32s([dw.x, dw.y, dw.z]),
        ),
        (
            &t::VEHICLE_RATES_SETPOINT,
            Rec::at(ts_us).f32s(rate_sp).f32s(thrust_body).bool(false),
        ),
        (
            &t::TRAJECTORY_SETPOINT,
            Rec::at(ts_us)
                .f32s(sp_pos)
                .f32s(sp_vel)
                .f32s(sp_acc)
                .f32s(sp_jerk)
                .f32(sp_yaw)
                .f32(sp_yawrate),
        ),
        (
            &t::ACTUATOR_MOTORS,
            Rec::at(ts_us).u64(ts_us).u16(0).f32s(motors),
        ),
        (
            &t::ACTUATOR_OUTPUTS,
            Rec::at(ts_us).u32(n as u32).f32s(outputs),
        ),
        (
            &t::EXTERNAL_WRENCH_ESTIMATE,
            match v.wrench_estimate() {
                Some(e) => Rec::at(ts_us)
                    .f32s(e.force_ned_n.into())
                    .f32s(e.torque_rpy_nm.into())
                    .f32(v.estimated_mass_kg().unwrap_or(f64::NAN))
                    .bool(true),
                None => Rec::at(ts_us)
                    .f32s(nan3)
                    .f32s(nan3)
                    .f32(f64::NAN)
                    .bool(false),
            },
        ),
        (
            &t::GROUND_EFFECT,
            Rec::at(ts_us).u8(n as u8).f32s(arr8(&gains, n)).f32(effect),
        ),
        (
            &t::ALLOCATION,
            Rec::at(ts_us)
                .f32s(asked)
                .f32s(produced)
                .f32s(arr8(&omega_cmd, n))
                .bool(out.is_some_and(|o| o.allocation.saturated)),
        ),
    ]
}
