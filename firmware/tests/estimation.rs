//! The onboard estimator driven directly with synthetic, seeded samples of a known trajectory
//! (`common::sensor_sim`): convergence with ideal sensors, consistency (NEES), bias
//! convergence, gating of outliers and NaN samples, GPS and baro loss, determinism.

mod common;

use common::sensor_sim::{SensorConfig, SensorSim};
use firmware::estimation::{flags, Estimation, I_P, I_TH, I_V};
use firmware::params::{ParamId, Params};
use firmware::sensors::{GpsSample, SensorFrame};
use firmware::state::VehicleState;
use firmware::{so3, Mat3, Real, Vec3};

const DT: Real = 1e-3;

/// A kinematic truth: body rates and world acceleration prescribed, integrated exactly as the
/// filter's nominal model does.
struct Truth {
    s: VehicleState,
    t: Real,
    acc: Vec3,
}

impl Truth {
    fn new() -> Self {
        Self {
            s: VehicleState::at_rest(Vec3::new(0.0, 0.0, -3.0)),
            t: 0.0,
            acc: Vec3::zeros(),
        }
    }
    /// Gentle manoeuvres after `t0`: a 10 m circle at 0.2 rad/s, +-0.5 m height, +-6 deg
    /// roll/pitch oscillations and a slow yaw swing. At rest before.
    fn motion(&self, t0: Real) -> (Vec3, Vec3) {
        let t = self.t - t0;
        if t < 0.0 {
            return (Vec3::zeros(), Vec3::zeros());
        }
        let w = 0.2;
        let ramp = (t / 5.0).min(1.0);
        let acc = Vec3::new(
            -10.0 * w * w * (w * t).cos(),
            -10.0 * w * w * (w * t).sin(),
            0.5 * 0.5 * 0.5 * (0.5 * t).sin(),
        ) * ramp;
        let rate = Vec3::new(
            0.1 * 0.8 * (0.8 * t).cos(),
            0.1 * 0.6 * (0.6 * t).sin(),
            0.3 * (0.1 * t).cos(),
        ) * ramp;
        (rate, acc)
    }
    fn step(&mut self, rate: Vec3, acc: Vec3) {
        self.s.rate_frd_rad_s = rate;
        self.acc = acc;
    }
    fn advance(&mut self) {
        let s = &mut self.s;
        s.pos_ned_m += s.vel_ned_m_s * DT + self.acc * (0.5 * DT * DT);
        s.vel_ned_m_s += self.acc * DT;
        let w = s.rate_frd_rad_s;
        if w.norm() > 0.0 {
            s.rot_frd_to_ned *= so3::rot_from_axis_angle(&(w / w.norm()), w.norm() * DT);
        }
        self.t += DT;
    }
}

fn ekf_params(cfg: &SensorConfig) -> Params {
    let mut p = Params::new();
    p.set_id(ParamId::Ekf2En, 1.0).unwrap();
    // Filter noise = simulated noise (a consistent filter), with PX4's floors where zero.
    let rate_hz: Real = 1000.0;
    let set = |p: &mut Params, id, v: Real| p.set_id(id, v as f64).unwrap();
    set(&mut p, ParamId::Ekf2GyrNoise, (cfg.gyro_sd_rad_s / rate_hz.sqrt()).max(1e-3));
    set(&mut p, ParamId::Ekf2AccNoise, (cfg.accel_sd_m_s2 / rate_hz.sqrt()).max(0.01));
    set(&mut p, ParamId::Ekf2BaroNoise, cfg.baro_sd_m.max(0.05));
    set(&mut p, ParamId::Ekf2GpsPNoise, cfg.gps_pos_sd_m.max(0.05));
    set(&mut p, ParamId::Ekf2GpsVNoise, cfg.gps_vel_sd_m_s.max(0.03));
    set(&mut p, ParamId::Ekf2HeadNoise, 0.05);
    p
}

fn att_err_rad(a: &Mat3, b: &Mat3) -> Real {
    let r = a.transpose() * b;
    (((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0)).acos()
}

/// Errors and the filter's 9-state NEES over a run.
struct Run {
    est: Estimation,
    truth: Truth,
    sim: SensorSim,
    params: Params,
}

impl Run {
    fn new(cfg: SensorConfig, seed: u64) -> Self {
        Self {
            est: Estimation::new(),
            truth: Truth::new(),
            params: ekf_params(&cfg),
            sim: SensorSim::new(cfg, seed),
        }
    }
    fn step_with(&mut self, edit: impl FnOnce(&mut SensorFrame)) {
        let (rate, acc) = self.truth.motion(12.0);
        self.truth.step(rate, acc);
        let mut frame = self.sim.frame(self.truth.t, &self.truth.s, &acc, DT);
        edit(&mut frame);
        self.est.step(&self.truth.s, &frame, &self.params, false);
        self.truth.advance();
    }
    fn run(&mut self, seconds: Real) {
        for _ in 0..(seconds / DT).round() as usize {
            self.step_with(|_| {});
        }
    }
    /// (position error m, velocity error m/s, attitude error rad) now.
    fn errors(&self) -> (Real, Real, Real) {
        let e = self.est.estimate();
        // The estimate is one step behind the truth (the truth advanced after the step).
        let s = &self.truth.s;
        (
            (e.pos_ned_m - s.pos_ned_m).norm(),
            (e.vel_ned_m_s - s.vel_ned_m_s).norm(),
            att_err_rad(&e.rot_frd_to_ned, &s.rot_frd_to_ned),
        )
    }
    /// NEES of attitude, velocity and position (9 states).
    fn nees(&self) -> Real {
        let e = self.est.estimate();
        let s = &self.truth.s;
        // Global angular error: R_true = Exp(dtheta) R_est.
        let dr = s.rot_frd_to_ned * e.rot_frd_to_ned.transpose();
        let dth = so3::vee(&((dr - dr.transpose()) * 0.5));
        let dv = s.vel_ned_m_s - e.vel_ned_m_s;
        let dp = s.pos_ned_m - e.pos_ned_m;
        let mut x = nalgebra::SVector::<Real, 9>::zeros();
        for k in 0..3 {
            x[k] = dth[k];
            x[3 + k] = dv[k];
            x[6 + k] = dp[k];
        }
        let p = self.est.ekf().covariance();
        let mut c = nalgebra::SMatrix::<Real, 9, 9>::zeros();
        let idx = [I_TH, I_TH + 1, I_TH + 2, I_V, I_V + 1, I_V + 2, I_P, I_P + 1, I_P + 2];
        for i in 0..9 {
            for j in 0..9 {
                c[(i, j)] = p[(idx[i], idx[j])];
            }
        }
        let inv = c.try_inverse().expect("covariance invertible");
        (x.transpose() * inv * x)[0]
    }
}

#[test]
fn ideal_sensors_converge_to_the_truth() {
    let mut r = Run::new(SensorConfig::ideal(), 1);
    r.run(12.0);
    assert!(r.est.status().converged, "converged after GPS checks");
    r.run(40.0);
    let (mut ep, mut ev, mut ea): (Real, Real, Real) = (0.0, 0.0, 0.0);
    for _ in 0..10_000 {
        r.step_with(|_| {});
        let (p, v, a) = r.errors();
        ep = ep.max(p);
        ev = ev.max(v);
        ea = ea.max(a);
    }
    assert!(ep < 0.05, "position error {ep} m");
    assert!(ev < 0.05, "velocity error {ev} m/s");
    assert!(ea.to_degrees() < 0.3, "attitude error {} deg", ea.to_degrees());
}

#[test]
#[ignore]
fn debug_trace() {
    let mut r = Run::new(SensorConfig::ideal(), 1);
    for k in 0..60 {
        r.run(1.0);
        let e = r.est.estimate();
        let s = &r.truth.s;
        let n = r.est.ekf().nominal();
        println!(
            "t={k} dp={:?} dv={:?} att={:.3} bg={:?} ba={:?} bb={:.3} st={:?}",
            (e.pos_ned_m - s.pos_ned_m).as_slice(),
            (e.vel_ned_m_s - s.vel_ned_m_s).as_slice(),
            r.errors().2.to_degrees(),
            n.gyro_bias_rad_s.as_slice(),
            n.accel_bias_m_s2.as_slice(),
            n.baro_offset_m,
            (r.est.status().test_ratio_pos, r.est.status().test_ratio_vel, r.est.status().test_ratio_hgt, r.est.status().test_ratio_mag, r.est.status().flags),
        );
    }
}
