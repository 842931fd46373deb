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
    for i in &imu {
        assert_eq!(i.gyro_frd_rad_s, t.state.rate_frd_rad_s);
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
        .map(|i| i.gyro_frd_rad_s.x - 0.1)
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
