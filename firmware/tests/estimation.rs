//! The onboard estimator driven directly with synthetic, seeded samples of a known trajectory
//! (`common::sensor_sim`): convergence with ideal sensors, consistency (NEES), bias
//! convergence, gating of outliers and NaN samples, GPS and baro loss, determinism.
// The onboard EKF's tests: built with the feature `ekf` (default on).
#![cfg(feature = "ekf")]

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
            // Keep the truth orthonormal (f32 builds drift otherwise).
            let q = nalgebra::UnitQuaternion::from_matrix(&s.rot_frd_to_ned);
            s.rot_frd_to_ned = *q.to_rotation_matrix().matrix();
        }
        self.t += DT;
    }
}

fn ekf_params(cfg: &SensorConfig) -> Params {
    let mut p = Params::new();
    p.set_id(ParamId::Ekf2En, 1.0).unwrap();
    // Filter noise = simulated noise (a consistent filter), with PX4's floors where zero.
    // PX4 convention: the noise of the rate averaged over the 10 ms update (10 samples).
    let rate_hz: Real = 10.0;
    let set = |p: &mut Params, id, v: Real| p.set_id(id, v).unwrap();
    set(
        &mut p,
        ParamId::Ekf2GyrNoise,
        (cfg.gyro_sd_rad_s / rate_hz.sqrt()).max(1e-3),
    );
    set(
        &mut p,
        ParamId::Ekf2AccNoise,
        (cfg.accel_sd_m_s2 / rate_hz.sqrt()).max(0.01),
    );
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
        let idx = [
            I_TH,
            I_TH + 1,
            I_TH + 2,
            I_V,
            I_V + 1,
            I_V + 2,
            I_P,
            I_P + 1,
            I_P + 2,
        ];
        for i in 0..9 {
            for j in 0..9 {
                c[(i, j)] = p[(idx[i], idx[j])];
            }
        }
        let inv = c.try_inverse().expect("covariance invertible");
        (x.transpose() * inv * x)[0]
    }
    /// NEES of the attitude, velocity and position blocks separately (3 states each).
    fn nees_blocks(&self) -> [Real; 3] {
        let e = self.est.estimate();
        let s = &self.truth.s;
        let dr = s.rot_frd_to_ned * e.rot_frd_to_ned.transpose();
        let errs = [
            so3::vee(&((dr - dr.transpose()) * 0.5)),
            s.vel_ned_m_s - e.vel_ned_m_s,
            s.pos_ned_m - e.pos_ned_m,
        ];
        let p = self.est.ekf().covariance();
        let mut out = [0.0; 3];
        for (b, i0) in [I_TH, I_V, I_P].iter().enumerate() {
            let c: Mat3 = p.fixed_view::<3, 3>(*i0, *i0).into();
            out[b] = (errs[b].transpose() * c.try_inverse().unwrap() * errs[b])[0];
        }
        out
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
    assert!(
        ea.to_degrees() < 0.3,
        "attitude error {} deg",
        ea.to_degrees()
    );
}

/// Chi-square 99 % quantile for 9 degrees of freedom.
const CHI2_9_99: Real = 21.67;

#[test]
fn nees_is_consistent_on_a_seeded_noisy_run() {
    let mut r = Run::new(SensorConfig::noisy(), 7);
    r.run(20.0);
    let mut nees = Vec::new();
    for _ in 0..60 {
        r.run(0.5);
        nees.push(r.nees());
        if std::env::var("EKF_DEBUG").is_ok() {
            println!("{:?}", r.nees_blocks());
        }
    }
    let mean = nees.iter().sum::<Real>() / nees.len() as Real;
    let inside = nees.iter().filter(|e| **e <= CHI2_9_99).count() as Real / nees.len() as Real;
    println!(
        "mean NEES {mean:.2} (9 states), {:.0} % below the 99 % bound",
        inside * 100.0
    );
    // A consistent filter: the mean NEES near the number of states (neither over- nor
    // under-confident by more than 3x), and at most a few samples above the 99 % quantile.
    assert!((3.0..=27.0).contains(&mean), "mean NEES {mean}");
    assert!(
        inside >= 0.9,
        "only {inside} of the samples within the 99 % bound"
    );
}

#[test]
fn gyro_and_accel_biases_converge() {
    let cfg = SensorConfig {
        gyro_bias_rad_s: Vec3::new(0.01, -0.02, 0.015),
        accel_bias_m_s2: Vec3::new(0.0, 0.0, 0.2),
        ..SensorConfig::noisy()
    };
    let mut r = Run::new(cfg, 3);
    r.run(90.0);
    let n = r.est.ekf().nominal();
    let eg = n.gyro_bias_rad_s - cfg.gyro_bias_rad_s;
    let ea = n.accel_bias_m_s2.z - cfg.accel_bias_m_s2.z;
    println!(
        "gyro bias error {:?} rad/s, accel z bias error {ea} m/s^2",
        eg.as_slice()
    );
    assert!(eg.amax() < 2e-3, "gyro bias error {eg:?}");
    assert!(ea.abs() < 0.03, "accel z bias error {ea}");
    let (_, _, att) = r.errors();
    assert!(
        att.to_degrees() < 1.0,
        "attitude error {} deg",
        att.to_degrees()
    );
}

#[test]
fn gating_rejects_an_outlier_and_nan_samples() {
    let mut r = Run::new(SensorConfig::noisy(), 11);
    r.run(30.0);
    // Wait for a step with a GPS sample, then replace it by one 50 m off.
    let before = *r.est.estimate();
    let mut injected = false;
    while !injected {
        r.step_with(|f| {
            if let Some(g) = f.gps.as_mut() {
                g.pos_ned_m.x += 50.0;
                injected = true;
            }
        });
    }
    let st = *r.est.status();
    assert!(
        st.test_ratio_pos > 1.0,
        "outlier test ratio {}",
        st.test_ratio_pos
    );
    assert!(st.flags & flags::GPS_GLITCH != 0);
    let moved = (r.est.estimate().pos_ned_m - before.pos_ned_m).norm();
    assert!(
        moved < 0.5,
        "estimate moved {moved} m on a rejected outlier"
    );
    // NaN and infinite samples of every sensor for 2 s: the estimate stays finite and close.
    for k in 0..2000 {
        r.step_with(|f| {
            let bad = if k % 2 == 0 {
                Real::NAN
            } else {
                Real::INFINITY
            };
            if let Some(i) = f.imu.as_mut() {
                if k % 3 == 0 {
                    i.gyro_frd_rad_s.x = bad;
                }
            }
            if let Some(b) = f.baro.as_mut() {
                b.alt_m = bad;
            }
            if let Some(m) = f.mag.as_mut() {
                m.field_frd_gauss.y = bad;
            }
            if let Some(g) = f.gps.as_mut() {
                *g = GpsSample {
                    eph_m: bad,
                    vel_ned_m_s: Vec3::new(bad, 0.0, 0.0),
                    ..*g
                };
            }
            f.range = Some(firmware::sensors::RangeSample { dist_m: bad });
            f.mag_ref_ned_gauss = Some(Vec3::new(bad, 0.0, 0.0));
        });
        let e = r.est.estimate();
        assert!(
            e.pos_ned_m
                .iter()
                .chain(e.vel_ned_m_s.iter())
                .chain(e.rot_frd_to_ned.iter())
                .all(|v| v.is_finite()),
            "estimate not finite"
        );
    }
    assert!(r.est.ekf().covariance().iter().all(|v| v.is_finite()));
    let (p, _, a) = r.errors();
    assert!(
        p < 2.0 && a.to_degrees() < 2.0,
        "after 2 s of garbage: {p} m, {} deg",
        a.to_degrees()
    );
}

#[test]
fn gps_loss_keeps_attitude_and_height_and_invalidates_the_position() {
    let mut r = Run::new(SensorConfig::noisy(), 5);
    r.run(30.0);
    assert!(r.est.position_valid());
    r.sim.gps_on = false;
    let t0 = r.truth.t;
    let mut invalid_after = None;
    let (mut worst_att, mut worst_hgt): (Real, Real) = (0.0, 0.0);
    for _ in 0..20_000 {
        r.step_with(|_| {});
        if invalid_after.is_none() && !r.est.position_valid() {
            invalid_after = Some(r.truth.t - t0);
        }
        let (_, _, a) = r.errors();
        worst_att = worst_att.max(a);
        worst_hgt = worst_hgt.max((r.est.estimate().pos_ned_m.z - r.truth.s.pos_ned_m.z).abs());
    }
    let t = invalid_after.expect("position invalid after the GPS loss");
    println!("position invalid {t:.2} s after the GPS loss; worst attitude {:.2} deg, height {worst_hgt:.2} m", worst_att.to_degrees());
    assert!(
        (4.5..=6.5).contains(&t),
        "invalid after {t} s (EKF2_NOAID_TOUT 5 s)"
    );
    assert!(r.est.status().flags & flags::CONST_POS_MODE != 0);
    assert!(
        worst_att.to_degrees() < 3.0,
        "attitude {} deg",
        worst_att.to_degrees()
    );
    assert!(worst_hgt < 1.0, "height error {worst_hgt} m");
    // The GPS returns: the position is reset to it and valid again.
    r.sim.gps_on = true;
    r.run(5.0);
    assert!(r.est.position_valid());
    let (p, _, _) = r.errors();
    assert!(p < 1.5, "position error {p} m after the GPS returned");
}

#[test]
fn baro_loss_falls_back_to_gps_height() {
    let mut r = Run::new(SensorConfig::noisy(), 9);
    r.run(30.0);
    r.sim.baro_on = false;
    let mut worst: Real = 0.0;
    for _ in 0..30_000 {
        r.step_with(|_| {});
        worst = worst.max((r.est.estimate().pos_ned_m.z - r.truth.s.pos_ned_m.z).abs());
    }
    assert!(!r.est.status().baro_ok);
    assert!(
        r.est.status().flags & flags::POS_VERT_ABS != 0,
        "height still aided (GPS)"
    );
    assert!(worst < 1.0, "height error {worst} m on GPS height");
}

#[test]
fn same_seed_gives_bit_identical_output() {
    let run = |seed| {
        let mut r = Run::new(SensorConfig::noisy(), seed);
        let mut out = Vec::new();
        for _ in 0..40 {
            r.run(0.5);
            let e = r.est.estimate();
            out.extend(
                e.pos_ned_m
                    .iter()
                    .chain(e.vel_ned_m_s.iter())
                    .chain(e.rot_frd_to_ned.iter())
                    .map(|v| v.to_bits()),
            );
            out.extend(r.est.ekf().covariance().iter().map(|v| v.to_bits()));
        }
        out
    };
    assert_eq!(run(42), run(42));
    assert_ne!(run(42), run(43));
}

#[test]
fn landing_far_from_the_held_position_rests_instead_of_wandering() {
    // Issue 18's ground wander: the GPS is lost, the vehicle flies on 60 m in the constant
    // position mode (10 m fake-position noise in the air), stops at touchdown and rests. On the
    // ground the fake position's noise is 0.5 m: without a gate it dragged the estimate back
    // towards the point held in the air; gated (3 sd) and reset after 0.4 s of rejection (PX4
    // fake_pos_control.cpp), the estimate rests where it is.
    let mut r = Run::new(SensorConfig::noisy(), 11);
    let go = |r: &mut Run, seconds: Real, acc: Vec3, landed: bool| {
        let mut worst: Real = 0.0;
        for _ in 0..(seconds / DT).round() as usize {
            r.truth.step(Vec3::zeros(), acc);
            let frame = r.sim.frame(r.truth.t, &r.truth.s, &acc, DT);
            r.est.step(&r.truth.s, &frame, &r.params, landed);
            r.truth.advance();
            worst = worst.max(r.est.estimate().vel_ned_m_s.xy().norm());
        }
        worst
    };
    go(&mut r, 15.0, Vec3::zeros(), false);
    assert!(r.est.position_valid());
    r.sim.gps_on = false;
    go(&mut r, 5.0, Vec3::new(1.0, 0.0, 0.0), false);
    go(&mut r, 10.0, Vec3::zeros(), false);
    assert!(r.est.status().flags & flags::CONST_POS_MODE != 0);
    go(&mut r, 0.2, Vec3::new(-25.0, 0.0, 0.0), false);
    // Stopped (to round-off: 5 m/s summed in 1 ms steps leaves ~1e-4 m/s in f32); rest exactly.
    assert!(r.truth.s.vel_ned_m_s.norm() < 1e4 * Real::EPSILON);
    r.truth.s.vel_ned_m_s = Vec3::zeros();
    go(&mut r, 3.0, Vec3::zeros(), true);
    let worst = go(&mut r, 5.0, Vec3::zeros(), true);
    println!("resting after the touchdown: estimated horizontal speed at most {worst:.3} m/s");
    assert!(worst < 0.3, "estimate wanders on the ground at {worst} m/s");
}

/// EKF2_EN 1 -> 0: the status is the ideal one again and the estimate is the true state (the
/// status is written only at the hand-over, not every step, docs/embedded.md).
#[test]
fn switching_the_filter_off_reports_the_ideal_status_again() {
    use firmware::estimation::EstimatorStatus;
    let truth = VehicleState::at_rest(Vec3::new(1.0, 2.0, -3.0));
    let mut est = Estimation::new();
    let mut on = Params::new();
    on.set_id(ParamId::Ekf2En, 1.0).unwrap();
    let off = Params::new();
    let none = SensorFrame::default();
    assert_eq!(*est.status(), EstimatorStatus::ideal());
    for _ in 0..10 {
        est.step(&truth, &none, &on, true);
    }
    assert_ne!(
        *est.status(),
        EstimatorStatus::ideal(),
        "the filter's own status"
    );
    for _ in 0..3 {
        est.step(&truth, &none, &off, true);
        assert_eq!(*est.status(), EstimatorStatus::ideal());
        assert_eq!(*est.estimate(), truth);
        assert!(!est.enabled());
    }
}
