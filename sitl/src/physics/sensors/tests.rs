//! Unit tests of the sensor models.

use super::faults::{SensorFault, SensorFaults};
use super::*;
use firmware::{Mat3, GRAVITY_M_S2};

fn truth_at(pos: Vec3) -> Truth {
    let mut state = VehicleState::at_rest(pos);
    state.vel_ned_m_s = Vec3::new(1.0, -2.0, 0.5);
    state.rate_frd_rad_s = Vec3::new(0.1, -0.2, 0.3);
    Truth {
        state,
        accel_ned_m_s2: Vec3::zeros(),
        gravity_m_s2: GRAVITY_M_S2,
        gear_height_m: Some(-pos.z),
    }
}

/// Runs `n` ticks of 1 ms and collects every reading.
fn run(suite: &mut SensorSuite, t: &Truth, n: usize) -> Vec<SensorFrame> {
    (1..=n).map(|k| suite.step(k as f64 * 1e-3, t)).collect()
}

#[test]
fn ideal_sensors_read_the_truth() {
    let t = truth_at(Vec3::new(3.0, -4.0, -10.0));
    let mut s = SensorSuite::new(&SensorConfig::ideal());
    let r = run(&mut s, &t, 1000);
    let imu: Vec<_> = r.iter().filter_map(|x| x.imu).collect();
    assert_eq!(imu.len(), 1000);
    // The first sample is instantaneous; the others the mean over the interval of a truth that
    // does not turn (the attitude is held) or accelerate (the velocity is held).
    assert_eq!(imu[0].gyro_frd_rad_s, t.state.rate_frd_rad_s);
    for i in &imu[1..] {
        assert_eq!(i.gyro_frd_rad_s, Vec3::zeros());
    }
    for i in &imu {
        assert!((i.accel_frd_m_s2 - Vec3::new(0.0, 0.0, -GRAVITY_M_S2)).norm() < 1e-12);
        assert!((i.dt_s - 0.001).abs() < 1e-9);
    }
    let baro: Vec<_> = r.iter().filter_map(|x| x.baro.map(|b| b.alt_m)).collect();
    assert_eq!(baro.len(), 50);
    assert!(baro.iter().all(|b| (b - 10.0).abs() < 1e-12));
    let gps: Vec<_> = r.iter().filter_map(|x| x.gps).collect();
    assert_eq!(gps.len(), 10);
    for g in &gps {
        assert_eq!(g.pos_ned_m, t.state.pos_ned_m);
        assert_eq!(g.vel_ned_m_s, t.state.vel_ned_m_s);
        assert_eq!(g.age_s, 0.0);
        assert_eq!((g.fix_type, g.satellites), (gps::FIX_3D, 10));
    }
    let mag: Vec<_> = r
        .iter()
        .filter_map(|x| x.mag.map(|m| m.field_frd_gauss))
        .collect();
    assert_eq!(mag.len(), 50);
    assert!(mag.iter().all(|m| *m == s.mag_field_ned_gauss()));
}

#[test]
fn specific_force_is_in_body_axes() {
    // Rolled 90 degrees right: gravity's reaction (up) is along body -y... body y points down.
    let mut t = truth_at(Vec3::zeros());
    t.state.rot_frd_to_ned = Mat3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0);
    let mut s = SensorSuite::new(&SensorConfig::ideal());
    let imu = s.step(0.0, &t).imu.unwrap();
    assert!((imu.accel_frd_m_s2 - Vec3::new(0.0, -GRAVITY_M_S2, 0.0)).norm() < 1e-12);
}

#[test]
fn same_seed_same_samples_other_seed_other_samples() {
    let t = truth_at(Vec3::new(0.0, 0.0, -5.0));
    let mut cfg = SensorConfig::px4_default();
    cfg.range = Some(RangeParams::px4_default());
    cfg.seed = 7;
    let a = run(&mut SensorSuite::new(&cfg), &t, 3000);
    let b = run(&mut SensorSuite::new(&cfg), &t, 3000);
    assert_eq!(a, b);
    cfg.seed = 8;
    let c = run(&mut SensorSuite::new(&cfg), &t, 3000);
    assert_ne!(a, c);
}

#[test]
fn white_noise_has_the_configured_sigma() {
    // Only white noise: density / sqrt(h) per sample.
    let mut cfg = SensorConfig::ideal();
    cfg.imu.gyro.noise_density = 1e-3;
    cfg.baro.noise_m = 0.1;
    cfg.seed = 3;
    let t = truth_at(Vec3::zeros());
    let r = run(&mut SensorSuite::new(&cfg), &t, 40_000);
    let gx: Vec<f64> = r
        .iter()
        .filter_map(|x| x.imu)
        .skip(1) // the instantaneous first sample reads the truth's rate
        .map(|i| i.gyro_frd_rad_s.x)
        .collect();
    let sd = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let expected = 1e-3 * 1000f64.sqrt();
    assert!((sd(&gx) / expected - 1.0).abs() < 0.05, "{}", sd(&gx));
    let b: Vec<f64> = r.iter().filter_map(|x| x.baro.map(|b| b.alt_m)).collect();
    assert!((sd(&b) / 0.1 - 1.0).abs() < 0.1, "{}", sd(&b));
}

#[test]
fn gps_is_delivered_late_through_the_delay_line() {
    let mut cfg = SensorConfig::ideal();
    cfg.gps.latency_s = 0.12;
    let mut s = SensorSuite::new(&cfg);
    let mut t = truth_at(Vec3::zeros());
    let mut fixes = Vec::new();
    for k in 1..=2000 {
        let now = k as f64 * 1e-3;
        t.state.pos_ned_m.x = now; // position = time, so the delivered x says when it was taken
        if let Some(g) = s.step(now, &t).gps {
            fixes.push((now, g));
        }
    }
    assert_eq!(fixes.len(), 19);
    for (now, g) in fixes {
        assert!((g.age_s - 0.12).abs() < 1.5e-3, "{}", g.age_s);
        assert!((now - g.pos_ned_m.x - g.age_s).abs() < 1e-9);
    }
}

#[test]
fn imu_saturates_at_its_range() {
    let mut t = truth_at(Vec3::zeros());
    t.state.rate_frd_rad_s = Vec3::new(100.0, -100.0, 0.0);
    t.accel_ned_m_s2 = Vec3::new(1000.0, 0.0, 0.0);
    let mut s = SensorSuite::new(&SensorConfig::ideal());
    let i = s.step(0.0, &t).imu.unwrap();
    assert_eq!(i.gyro_frd_rad_s.x, imu::GYRO_RANGE_RAD_S);
    assert_eq!(i.gyro_frd_rad_s.y, -imu::GYRO_RANGE_RAD_S);
    assert_eq!(i.accel_frd_m_s2.x, imu::ACCEL_RANGE_M_S2);
}

#[test]
fn dipole_field_at_zurich_is_close_to_the_wmm() {
    let b = mag::earth_field_ned_gauss(47.397_742, 8.545_594);
    // WMM 2020 at Zurich: N 0.216, E 0.012, D 0.425 gauss (|B| 0.477, inclination 63.0 deg,
    // declination +3 deg); the dipole: strength within 2 %, inclination within 4 deg,
    // declination -14 deg (see the module docs).
    let wmm = 0.477;
    assert!((b.norm() / wmm - 1.0).abs() < 0.02, "{b}");
    let incl = b.z.atan2(b.xy().norm()).to_degrees();
    assert!((incl - 63.0).abs() < 4.0, "{incl}");
    let decl = b.y.atan2(b.x).to_degrees();
    assert!((decl + 14.0).abs() < 1.0, "{decl}");
    // Southern hemisphere: the field points up.
    assert!(mag::earth_field_ned_gauss(-35.0, 149.0).z < 0.0);
}

#[test]
fn faults_off_stuck_garbage_wrong_slow_and_ok() {
    let t = truth_at(Vec3::new(0.0, 0.0, -10.0));
    let mut s = SensorSuite::new(&SensorConfig::ideal());
    run(&mut s, &t, 200);
    s.set_faults(SensorFaults {
        gps: SensorFault::Off,
        baro: SensorFault::Wrong,
        mag: SensorFault::Garbage,
        accel: SensorFault::Slow,
        ..SensorFaults::default()
    });
    let r = (201..=1200)
        .map(|k| s.step(k as f64 * 1e-3, &t))
        .collect::<Vec<_>>();
    assert!(r.iter().all(|x| x.gps.is_none()));
    assert!(r
        .iter()
        .filter_map(|x| x.baro.map(|b| b.alt_m))
        .all(|b| (b - 30.0).abs() < 1e-9));
    let mags: Vec<_> = r
        .iter()
        .filter_map(|x| x.mag.map(|m| m.field_frd_gauss))
        .collect();
    assert!(mags.iter().any(|m| m.x.is_nan()));
    assert!(mags.iter().any(|m| m.x.is_finite() && m.x != mags[0].x));
    assert_eq!(r.iter().filter(|x| x.imu.is_some()).count(), 500);
    // STUCK: the truth moves, the baro does not; OK restores it.
    s.set_faults(SensorFaults {
        baro: SensorFault::Stuck,
        gyro: SensorFault::Off,
        ..SensorFaults::default()
    });
    let moved = truth_at(Vec3::new(0.0, 0.0, -20.0));
    let r: Vec<_> = (1201..=1400)
        .map(|k| s.step(k as f64 * 1e-3, &moved))
        .collect();
    assert!(r.iter().all(|x| x.imu.is_none()));
    assert!(r
        .iter()
        .filter_map(|x| x.baro.map(|b| b.alt_m))
        .all(|b| (b - 30.0).abs() < 1e-9));
    s.set_faults(SensorFaults::default());
    let r: Vec<_> = (1401..=1600)
        .map(|k| s.step(k as f64 * 1e-3, &moved))
        .collect();
    assert!(r
        .iter()
        .filter_map(|x| x.baro.map(|b| b.alt_m))
        .all(|b| b == 20.0));
    assert!(r.iter().filter_map(|x| x.gps).count() >= 1);
    assert_eq!(r.iter().filter(|x| x.imu.is_some()).count(), 200);
}

#[test]
fn rangefinder_reads_the_slant_distance_within_its_bounds() {
    let mut cfg = SensorConfig::ideal();
    cfg.range = Some(RangeParams {
        noise_m: 0.0,
        ..RangeParams::px4_default()
    });
    let mut s = SensorSuite::new(&cfg);
    let t = truth_at(Vec3::new(0.0, 0.0, -4.0));
    let d = s.step(0.0, &t).range.map(|r| r.dist_m).unwrap();
    assert!((d - 4.0).abs() < 1e-12);
    let mut far = truth_at(Vec3::new(0.0, 0.0, -150.0));
    far.gear_height_m = Some(150.0);
    assert_eq!(s.step(1.0, &far).range.map(|r| r.dist_m), None);
}

/// The truth of a body spinning at the constant body rate `w` (FRD, rad/s) with the constant
/// world acceleration `a` (NED, m/s^2) at time `t_s`: R(t) = Exp(w t), v(t) = a t.
fn spinning(w: &Vec3, a: &Vec3, t_s: f64) -> Truth {
    let mut state = VehicleState::at_rest(Vec3::zeros());
    state.rot_frd_to_ned = nalgebra::Rotation3::from_scaled_axis(w * t_s).into_inner();
    state.rate_frd_rad_s = *w;
    state.vel_ned_m_s = a * t_s;
    Truth {
        state,
        accel_ned_m_s2: *a,
        gravity_m_s2: GRAVITY_M_S2,
        gear_height_m: None,
    }
}

#[test]
fn imu_reads_the_mean_over_the_interval_of_a_smooth_motion() {
    let (w, a) = (Vec3::new(0.3, -0.5, 1.2), Vec3::new(1.0, -2.0, 0.5));
    let mut s = SensorSuite::new(&SensorConfig::ideal());
    for k in 1..=500 {
        let t0 = (k - 1) as f64 * 1e-3;
        let i = s
            .step(k as f64 * 1e-3, &spinning(&w, &a, k as f64 * 1e-3))
            .imu
            .unwrap();
        let r0 = if k == 1 {
            spinning(&w, &a, 1e-3)
        } else {
            spinning(&w, &a, t0)
        };
        let f = r0.state.rot_frd_to_ned.transpose() * (a - Vec3::new(0.0, 0.0, GRAVITY_M_S2));
        assert!(
            (i.gyro_frd_rad_s - w).norm() < 1e-9,
            "{k}: {}",
            i.gyro_frd_rad_s
        );
        assert!(
            (i.accel_frd_m_s2 - f).norm() < 1e-9,
            "{k}: {}",
            i.accel_frd_m_s2
        );
    }
}

#[test]
fn imu_sees_a_velocity_step_and_a_turn_that_come_without_acceleration_or_rate() {
    // What the plant's ground contact does in one projection step: a touchdown removes the
    // velocity and the gear levels a tilted vehicle, with zero acceleration and rate reported.
    let mut s = SensorSuite::new(&SensorConfig::ideal());
    let mut t = truth_at(Vec3::zeros());
    t.state.vel_ned_m_s = Vec3::new(5.0, 2.0, 1.0);
    t.state.rate_frd_rad_s = Vec3::zeros();
    let roll = 0.02; // 20 rad/s over the 1 ms step, within the gyro range
    t.state.rot_frd_to_ned = nalgebra::Rotation3::from_euler_angles(roll, 0.0, 0.0).into_inner();
    let r0 = t.state.rot_frd_to_ned;
    s.step(0.001, &t);
    t.state.vel_ned_m_s = Vec3::zeros();
    t.state.rot_frd_to_ned = Mat3::identity();
    let i = s.step(0.002, &t).imu.unwrap();
    let f_ned = Vec3::new(-5.0, -2.0, -1.0) / 0.001 - Vec3::new(0.0, 0.0, GRAVITY_M_S2);
    let f =
        (r0.transpose() * f_ned).map(|v| v.clamp(-imu::ACCEL_RANGE_M_S2, imu::ACCEL_RANGE_M_S2));
    assert!((i.accel_frd_m_s2 - f).norm() < 1e-9, "{}", i.accel_frd_m_s2);
    assert!((i.gyro_frd_rad_s - Vec3::new(-roll / 0.001, 0.0, 0.0)).norm() < 1e-9);
}

#[test]
fn strapdown_of_the_ideal_imu_follows_a_vehicle_landing_and_stopping_on_its_gear() {
    // The ground wander of issue 18: a vehicle tilted 10 deg, moving 5 m/s, dropping onto the
    // ground, where the contact projection stops it and levels it. Integrating the ideal IMU
    // (the estimator's strapdown, firmware/src/estimation/predict.rs) must give the truth back.
    use crate::physics::plant::{Plant, PlantParams};
    use firmware::airframe::{Airframe, MAX_ROTORS};
    let mut params = PlantParams::new(
        Airframe::quad_x(),
        1.5,
        Mat3::from_diagonal(&Vec3::new(0.029, 0.029, 0.055)),
    );
    params.environment = crate::physics::environment::Environment::ground();
    params.landing_gear_height_m = 0.1;
    let gear = params.landing_gear_height_m;
    let mut start = VehicleState::at_rest(Vec3::new(0.0, 0.0, -gear - 0.3));
    start.vel_ned_m_s = Vec3::new(5.0, 2.0, 0.5);
    start.rot_frd_to_ned = nalgebra::Rotation3::from_euler_angles(0.17, -0.1, 0.4).into_inner();
    let mut plant = Plant::new(params, start).unwrap();
    let g = plant.params().gravity_m_s2;
    let mut s = SensorSuite::new(&SensorConfig::ideal());
    let (mut v, mut r) = (start.vel_ned_m_s, start.rot_frd_to_ned);
    let mut touched = false;
    for k in 1..=3000 {
        let truth = Truth {
            state: plant.state(),
            accel_ned_m_s2: plant.accel_ned_m_s2(),
            gravity_m_s2: plant.params().gravity_m_s2,
            gear_height_m: plant.gear_height_m(),
        };
        let i = s.step(k as f64 * 1e-3, &truth).imu.unwrap();
        if k > 1 {
            v += (r * i.accel_frd_m_s2 + Vec3::new(0.0, 0.0, g)) * i.dt_s;
            r *= nalgebra::Rotation3::from_scaled_axis(i.gyro_frd_rad_s * i.dt_s).into_inner();
        }
        touched |= plant.on_ground();
        plant.step(&[0.0; MAX_ROTORS], 1e-3);
    }
    let end = plant.state();
    assert!(
        touched && end.vel_ned_m_s.norm() < 1e-6,
        "{}",
        end.vel_ned_m_s
    );
    assert!((end.rot_frd_to_ned.m33 - 1.0).abs() < 1e-3, "levelled");
    // Before the fix (instantaneous samples): the strapdown kept ~5 m/s and the tilt.
    assert!(
        (v - end.vel_ned_m_s).norm() < 1e-6,
        "strapdown velocity {v}"
    );
    assert!(
        (r - end.rot_frd_to_ned).norm() < 1e-6,
        "strapdown attitude {r}"
    );
}

#[test]
fn the_start_up_calibration_is_the_turn_on_bias_within_px4s_residual() {
    use super::calibration::AccelCalibration;
    let ideal = SensorSuite::new(&SensorConfig::ideal());
    assert_eq!(*ideal.accel_calibration(), AccelCalibration::identity());
    let cfg = SensorConfig::px4_default();
    let sigma = AccelCalibration::residual_sigma_m_s2(&cfg.imu.accel, cfg.imu.rate_hz);
    // 750 samples per side at 1 kHz, 1.86e-3 m/s^2/sqrt(Hz): 1.52e-3 m/s^2.
    assert!((sigma - 1.86e-3 * (1000.0f64 / 1500.0).sqrt()).abs() < 1e-12);
    let mut worst: f64 = 0.0;
    for seed in 0..20 {
        let s = SensorSuite::new(&SensorConfig { seed, ..cfg });
        let (_, bias) = s.imu_biases();
        let (_, scale_err) = s.imu.scale_errors();
        let c = s.accel_calibration();
        let resid = c.offset_m_s2 - bias;
        worst = worst.max(resid.amax() / sigma);
        // The correction (y - offset) * scale inverts y = (1 + s) x + b up to the residual.
        let x = Vec3::new(0.0, 0.0, -GRAVITY_M_S2);
        let y = x.component_mul(&(Vec3::repeat(1.0) + scale_err)) + bias;
        let corrected = (y - c.offset_m_s2).component_mul(&c.scale);
        // (Offset and scale residuals, each a few sigma.)
        assert!((corrected - x).amax() < 10.0 * sigma, "{corrected:?}");
        // What it removes is far larger than what it leaves (turn-on sigma 0.1 m/s^2).
        assert!(
            bias.amax() > 5.0 * sigma,
            "seed {seed}: bias {bias:?} within the residual"
        );
    }
    assert!(worst > 0.5 && worst < 5.0, "worst residual {worst} sigma");
}
