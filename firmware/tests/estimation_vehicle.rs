//! The vehicle flying on its own estimate (EKF2_EN = 1) in the closed loop of
//! `common::flight`, with seeded synthetic sensors: pre-arm checks waiting for the estimator,
//! hover accuracy, and PX4's failsafes on a GPS loss (Hold -> Land, Position -> Altitude or Land
//! per COM_POSCTL_NAVL), landing on the baro height.
// The onboard EKF's tests: built with the feature `ekf` (default on).
#![cfg(feature = "ekf")]

mod common;

use common::flight::{params, quad_model, Flight, DT_S};
use common::sensor_sim::{SensorConfig, SensorSim};
use firmware::commander::{Event, FlightMode, ManualInput, Refusal, Request};
use firmware::estimation::EstimatorFail;
use firmware::params::{ParamId, ParamType};
use firmware::{Real, Vec3};

struct EkfFlight {
    f: Flight,
    sim: SensorSim,
    acc: Vec3,
    manual: bool,
}

impl EkfFlight {
    fn new(cfg: SensorConfig, seed: u64, extra: &[(ParamId, Real)]) -> Self {
        let mut pairs = vec![(ParamId::Ekf2En, 1.0)];
        pairs.extend_from_slice(extra);
        Self {
            f: Flight::new(quad_model(), params(&pairs)),
            sim: SensorSim::new(cfg, seed),
            acc: Vec3::zeros(),
            manual: false,
        }
    }
    fn step(&mut self) {
        let v0 = self.f.s.vel_ned_m_s;
        self.f.raw = self.sim.frame(self.f.t, &self.f.s, &self.acc, DT_S);
        if self.manual {
            self.f
                .v
                .set_manual_input(self.f.t, ManualInput::CENTERED)
                .unwrap();
        }
        self.f.step();
        self.acc = (self.f.s.vel_ned_m_s - v0) / DT_S;
    }
    fn run(&mut self, seconds: Real) {
        for _ in 0..(seconds / DT_S).round() as usize {
            self.step();
        }
    }
    fn run_until(
        &mut self,
        timeout_s: Real,
        mut done: impl FnMut(&Flight) -> bool,
    ) -> Option<Real> {
        let t0 = self.f.t;
        while self.f.t - t0 < timeout_s {
            self.step();
            if done(&self.f) {
                return Some(self.f.t - t0);
            }
        }
        None
    }
    fn takeoff(&mut self) {
        self.run(12.5);
        self.f
            .request(Request::Arm { force: false })
            .expect("arms once the EKF converged");
        self.f
            .request(Request::Takeoff {
                altitude_above_home_m: Some(5.0),
            })
            .expect("takes off");
        self.run_until(30.0, |f| f.v.commander().mode() == FlightMode::Hold)
            .expect("takeoff done");
        self.run(3.0);
    }
}

#[test]
fn arming_waits_for_the_estimator_with_px4_texts() {
    let mut e = EkfFlight::new(SensorConfig::noisy(), 1, &[]);
    e.step();
    let r = e.f.request(Request::Arm { force: false });
    assert_eq!(r, Err(Refusal::ArmEstimator(EstimatorFail::MissingData)));
    assert_eq!(r.unwrap_err().reason(), "Preflight Fail: ekf2 missing data");
    // Tilt and heading aligned, GPS checks not passed for 10 s yet: no position.
    e.run(2.0);
    assert_eq!(
        e.f.request(Request::Arm { force: false }),
        Err(Refusal::ArmNoPosition)
    );
    e.run(10.0);
    assert!(e.f.v.estimator_status().converged);
    e.f.request(Request::Arm { force: false })
        .expect("arms after convergence");
    // EKF2_EN is not switched in the air.
    e.f.request(Request::Takeoff {
        altitude_above_home_m: None,
    })
    .unwrap();
    e.run(3.0);
    assert_eq!(
        e.f.v.set_param("EKF2_EN", 0.0, ParamType::I32),
        Err(firmware::params::ParamError::RefusedInFlight)
    );

    // Without a magnetometer the heading never aligns.
    let mut e = EkfFlight::new(SensorConfig::noisy(), 2, &[]);
    e.sim.mag_on = false;
    e.run(2.0);
    let r = e.f.request(Request::Arm { force: false }).unwrap_err();
    assert_eq!(r, Refusal::ArmEstimator(EstimatorFail::NoHeadingReference));
    assert_eq!(r.reason(), "Preflight Fail: no heading reference");
}

#[test]
fn hover_on_the_estimate() {
    let mut e = EkfFlight::new(SensorConfig::noisy(), 3, &[]);
    e.takeoff();
    let (mut sh, mut sv, mut sa, mut st) = (0.0, 0.0, 0.0, 0.0);
    let n = 20_000;
    for _ in 0..n {
        e.step();
        let est = e.f.v.estimate();
        let d = est.pos_ned_m - e.f.s.pos_ned_m;
        sh += d.x * d.x + d.y * d.y;
        sv += d.z * d.z;
        let r = est.rot_frd_to_ned.transpose() * e.f.s.rot_frd_to_ned;
        let a = ((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
        sa += a * a;
        let dt = e.f.s.pos_ned_m - Vec3::new(0.0, 0.0, -5.0);
        st += dt.norm_squared();
    }
    let rms = |s: Real| (s / n as Real).sqrt();
    println!(
        "hover on the EKF: estimate error RMS horizontal {:.3} m, vertical {:.3} m, attitude {:.3} deg; truth from the hold point {:.3} m",
        rms(sh), rms(sv), rms(sa).to_degrees(), rms(st)
    );
    // The targets (with these synthetic sensors, `SensorConfig::noisy`).
    assert!(rms(sh) <= 0.1, "horizontal RMS {}", rms(sh));
    assert!(rms(sv) <= 0.2, "vertical RMS {}", rms(sv));
    assert!(
        rms(sa).to_degrees() <= 0.5,
        "attitude RMS {} deg",
        rms(sa).to_degrees()
    );
    assert!(rms(st) <= 0.5, "hold error {}", rms(st));
}

#[test]
fn gps_loss_in_hold_lands_on_baro_height() {
    let mut e = EkfFlight::new(SensorConfig::noisy(), 4, &[]);
    e.takeoff();
    let lost_at = e.f.s.pos_ned_m;
    e.sim.gps_on = false;
    let t0 = e.f.t;
    let t_fs = e
        .run_until(15.0, |f| f.v.commander().mode() == FlightMode::Land)
        .expect("Land after the GPS loss");
    assert!(e
        .f
        .events
        .iter()
        .any(|(t, ev)| *t >= t0 && *ev == Event::PositionLost));
    e.run_until(30.0, |f| !f.v.commander().armed())
        .expect("lands and disarms");
    let miss = (e.f.s.pos_ned_m - lost_at).xy().norm();
    println!(
        "GPS lost in Hold: Land after {t_fs:.2} s, landed {miss:.2} m from where the GPS was lost"
    );
    assert!((4.5..=7.0).contains(&t_fs), "failsafe after {t_fs} s");
    assert!(e.f.s.pos_ned_m.z.abs() < 0.05, "on the ground");
    assert!(miss < 3.0, "landed {miss} m away");
}

#[test]
fn gps_loss_in_position_mode_follows_com_posctl_navl() {
    for (navl, want) in [(0.0, FlightMode::AltCtl), (1.0, FlightMode::Land)] {
        let mut e = EkfFlight::new(SensorConfig::noisy(), 5, &[(ParamId::ComPosctlNavl, navl)]);
        e.manual = true;
        e.takeoff();
        e.f.request(Request::SetMode(FlightMode::PosCtl))
            .expect("Position mode");
        e.run(2.0);
        e.sim.gps_on = false;
        let t = e
            .run_until(15.0, |f| f.v.commander().mode() != FlightMode::PosCtl)
            .expect("failsafe");
        assert_eq!(e.f.v.commander().mode(), want, "COM_POSCTL_NAVL {navl}");
        assert!((4.5..=7.0).contains(&t), "after {t} s");
        // Altitude mode holds the height on the baro.
        e.run(5.0);
        if want == FlightMode::AltCtl {
            assert!((e.f.alt_m() - 5.0).abs() < 1.0, "altitude {}", e.f.alt_m());
        }
    }
}

#[test]
fn baro_loss_in_flight_holds_altitude_on_gps_height() {
    let mut e = EkfFlight::new(SensorConfig::noisy(), 6, &[]);
    e.takeoff();
    e.sim.baro_on = false;
    let mut worst: Real = 0.0;
    for _ in 0..20_000 {
        e.step();
        worst = worst.max((e.f.alt_m() - 5.0).abs());
    }
    assert!(!e.f.v.estimator_status().baro_ok);
    assert_eq!(
        e.f.v.commander().mode(),
        FlightMode::Hold,
        "no failsafe: the height has a source"
    );
    println!("baro lost in Hold: worst altitude error {worst:.3} m over 20 s");
    assert!(worst < 0.5, "altitude error {worst} m");
}

#[test]
#[cfg(feature = "mission")]
fn gps_loss_mid_mission_lands() {
    use common::mission_sim::wp;
    use firmware::mission::{MissionItem, MissionPlan};
    let mut e = EkfFlight::new(SensorConfig::noisy(), 8, &[]);
    e.takeoff();
    let mut plan = MissionPlan::new();
    for i in [wp(20.0, 0.0, 5.0), wp(20.0, 20.0, 5.0), wp(0.0, 0.0, 5.0)] {
        plan.push(MissionItem::parse(&i).unwrap(), true).unwrap();
    }
    e.f.v.mission_mut().replace(&plan, 1);
    e.f.request(Request::SetMode(FlightMode::Mission))
        .expect("Mission mode");
    e.run(6.0);
    e.sim.gps_on = false;
    let lost_at = e.f.s.pos_ned_m;
    let t = e
        .run_until(15.0, |f| f.v.commander().mode() == FlightMode::Land)
        .expect("Land after the GPS loss");
    let fs_at = e.f.s.pos_ned_m;
    e.run_until(40.0, |f| !f.v.commander().armed())
        .expect("lands and disarms");
    let from_loss = (e.f.s.pos_ned_m - lost_at).xy().norm();
    let from_fs = (e.f.s.pos_ned_m - fs_at).xy().norm();
    println!(
        "GPS lost mid-mission: Land after {t:.2} s; landed {from_loss:.2} m from the loss point, {from_fs:.2} m from where Land started"
    );
    assert!((4.5..=7.0).contains(&t), "failsafe after {t} s");
    assert!(from_fs < 5.0, "landed {from_fs} m from where Land started");
}

/// Seed Ex. 4 on the estimate: the momentum-based wrench estimator (OCT_EST_EN) fed by the EKF's
/// velocities and rates, against the same flight on the true state. Mean and spread of the
/// force estimate over 10 s of a hover pushed by a constant 0.6 N north, -0.4 N east.
#[test]
fn momentum_estimator_on_the_ekf_estimate() {
    let mut out = Vec::new();
    for ekf in [0.0, 1.0] {
        let mut e = EkfFlight::new(
            SensorConfig::noisy(),
            12,
            &[(ParamId::OctEstEn, 1.0), (ParamId::Ekf2En, ekf)],
        );
        e.takeoff();
        e.f.force_ned_n = Vec3::new(0.6, -0.4, 0.0);
        e.run(10.0);
        let (mut sum, mut sq) = (Vec3::zeros(), Vec3::zeros());
        let n = 10_000;
        for _ in 0..n {
            e.step();
            let fz = e.f.v.wrench_estimate().unwrap().force_ned_n;
            sum += fz;
            sq += fz.component_mul(&fz);
        }
        let mean = sum / n as Real;
        let sd = (sq / n as Real - mean.component_mul(&mean)).map(|v| v.max(0.0).sqrt());
        println!(
            "EKF2_EN {ekf}: force estimate mean ({:.3}, {:.3}, {:.3}) N, sd ({:.3}, {:.3}, {:.3}) N",
            mean.x, mean.y, mean.z, sd.x, sd.y, sd.z
        );
        out.push((mean, sd));
    }
    let (truth_mean, _) = out[0];
    let (ekf_mean, ekf_sd) = out[1];
    assert!((truth_mean - Vec3::new(0.6, -0.4, 0.0)).xy().norm() < 0.05);
    assert!(
        (ekf_mean - Vec3::new(0.6, -0.4, 0.0)).xy().norm() < 0.15,
        "EKF-fed mean {ekf_mean:?}"
    );
    assert!(ekf_sd.amax() < 0.2, "EKF-fed spread {ekf_sd:?}");
}

#[test]
fn estimator_failures_block_only_the_modes_that_need_a_position() {
    // No magnetometer: no heading reference. Stabilized (manual attitude) arms anyway, as PX4.
    let mut e = EkfFlight::new(SensorConfig::noisy(), 13, &[]);
    e.sim.mag_on = false;
    e.manual = true;
    e.run(1.0);
    e.f.request(Request::SetMode(FlightMode::Stabilized))
        .expect("mode change disarmed");
    e.f.request(Request::Arm { force: false })
        .expect("Stabilized arms without a heading");
    e.f.request(Request::Disarm { force: false }).unwrap();
    // Before tilt alignment even Stabilized is refused: "ekf2 missing data".
    let mut e = EkfFlight::new(SensorConfig::noisy(), 14, &[]);
    e.manual = true;
    e.step();
    e.f.request(Request::SetMode(FlightMode::Stabilized))
        .unwrap();
    assert_eq!(
        e.f.request(Request::Arm { force: false }),
        Err(Refusal::ArmEstimator(EstimatorFail::MissingData))
    );
}

/// The QEMU example's EKF flight on the host (docs/embedded.md): on the EKF, with the momentum
/// estimator's compensation on (OCT_EST_COMP 1) and the example's 2 N crosswind, Land must end
/// landed and disarmed. Before the fix the landing was never detected: at the touchdown the
/// plant levels the vehicle within one step, which these instantaneous gyro samples do not see,
/// so the estimate stays tilted into the wind; the attitude controller and the compensation
/// (taking the ground's reaction as an external wrench) then kept the rotors at ~0.96 of the
/// weight after allocation, above the land detector's 0.9, although the controller commanded
/// ~0.1 (measured: 12 s on the ground, never landed).
#[test]
fn lands_on_the_ekf_with_the_momentum_compensation_on() {
    for (seed, cfg) in [(5, SensorConfig::ideal()), (6, SensorConfig::noisy())] {
        let mut e = EkfFlight::new(
            cfg,
            seed,
            &[(ParamId::OctEstEn, 1.0), (ParamId::OctEstComp, 1.0)],
        );
        // The example's crosswind (2 N north), held by the ground's friction once down.
        e.f.force_ned_n = Vec3::new(2.0, 0.0, 0.0);
        e.takeoff();
        e.f.request(Request::Land).expect("lands");
        let touchdown = e.run_until(30.0, |f| f.alt_m() <= 0.0);
        let mut contact_before_landed = false;
        let landed = e.run_until(10.0, |f| {
            contact_before_landed |= f.v.commander().ground_contact();
            f.v.commander().landed()
        });
        let disarmed = e.run_until(10.0, |f| !f.v.commander().armed());
        println!(
            "seed {seed}: touchdown after {touchdown:?} s, landed {landed:?} s later, disarmed {disarmed:?} s after that"
        );
        assert!(touchdown.is_some(), "never touched down");
        // Ground contact, then the land detector's 0.5 s (PX4 LNDMC_TRIG_TIME 1 s over its stages).
        assert!(contact_before_landed);
        assert!(
            landed.is_some_and(|t| t < 3.0),
            "landing not detected: {landed:?}"
        );
        // COM_DISARM_LAND 2 s.
        assert!(
            disarmed.is_some_and(|t| t < 2.5),
            "not disarmed after landing: {disarmed:?}"
        );
        assert!(e
            .f
            .v
            .wrench_estimate()
            .is_none_or(|w| w.force_ned_n.norm() < 1e-9));
    }
}
