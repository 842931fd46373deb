//! The sensor calibration applied before the estimator (CAL_ACC0_*, CAL_GYRO0_*, CAL_MAG0_*;
//! `firmware::estimation::Calibration`, PX4 `src/lib/sensor_calibration`): the correction itself,
//! the identity that leaves the samples untouched, and the tilt an uncalibrated accelerometer
//! bias puts into the estimate at rest (issue 18, "Why the attitude target is not met").
// The onboard EKF's tests: built with the feature `ekf` (default on).
#![cfg(feature = "ekf")]

use firmware::estimation::{Calibration, Estimation};
use firmware::params::{ParamType, Params};
use firmware::sensors::{ImuSample, MagSample, SensorFrame};
use firmware::so3::euler_zyx;
use firmware::state::VehicleState;
use firmware::{Real, Vec3, GRAVITY_M_S2};

fn set(p: &mut Params, name: &str, v: Real) {
    p.set(name, v, ParamType::F32).expect("in range");
}

fn calibrated(off: Vec3, scale: Vec3) -> Params {
    let mut p = Params::new();
    for (axis, (o, s)) in ["X", "Y", "Z"].iter().zip(off.iter().zip(scale.iter())) {
        set(&mut p, &format!("CAL_ACC0_{axis}OFF"), *o);
        set(&mut p, &format!("CAL_ACC0_{axis}SCALE"), *s);
    }
    p
}

#[test]
fn default_parameters_leave_the_samples_untouched() {
    assert_eq!(Calibration::of(&Params::new()), None);
}

#[test]
fn correction_is_px4s_offset_then_scale() {
    let mut p = calibrated(Vec3::new(0.1, -0.2, 0.3), Vec3::new(1.01, 0.99, 1.0));
    set(&mut p, "CAL_GYRO0_XOFF", 0.01);
    set(&mut p, "CAL_MAG0_ZOFF", 0.05);
    let c = Calibration::of(&p).expect("not the identity");
    let raw = SensorFrame {
        imu: Some(ImuSample {
            dt_s: 0.001,
            gyro_frd_rad_s: Vec3::new(0.51, 0.0, 0.0),
            accel_frd_m_s2: Vec3::new(1.1, 1.8, -9.5),
        }),
        mag: Some(MagSample {
            field_frd_gauss: Vec3::new(0.2, 0.0, 0.45),
        }),
        ..SensorFrame::default()
    };
    let out = c.correct(&raw);
    let imu = out.imu.unwrap();
    let want = Vec3::new(1.0 * 1.01, 2.0 * 0.99, -9.8);
    // F32 parameters: offsets and scales are rounded to f32.
    assert!((imu.accel_frd_m_s2 - want).norm() < 1e-5, "{imu:?}");
    assert!((imu.gyro_frd_rad_s - Vec3::new(0.5, 0.0, 0.0)).norm() < 1e-6);
    let mag = out.mag.unwrap().field_frd_gauss;
    assert!((mag - Vec3::new(0.2, 0.0, 0.4)).norm() < 1e-6);
    assert_eq!(imu.dt_s, 0.001);
    assert_eq!((out.baro, out.gps, out.range), (None, None, None));
}

/// Roll and pitch (deg) the filter estimates after 3 s at rest, level, with the accelerometer
/// bias `bias` (FRD, m/s^2) and the parameters `p` (EKF2_EN set here).
fn tilt_at_rest_deg(bias: Vec3, mut p: Params) -> (Real, Real) {
    p.set("EKF2_EN", 1.0, ParamType::I32).unwrap();
    let truth = VehicleState::at_rest(Vec3::zeros());
    let mut est = Estimation::new();
    let frame = SensorFrame {
        imu: Some(ImuSample {
            dt_s: 0.001,
            gyro_frd_rad_s: Vec3::zeros(),
            accel_frd_m_s2: Vec3::new(0.0, 0.0, -GRAVITY_M_S2) + bias,
        }),
        ..SensorFrame::default()
    };
    for _ in 0..3000 {
        est.step(&truth, &frame, &p, true);
    }
    assert!(est.ekf().tilt_aligned());
    let e = euler_zyx(&est.estimate().rot_frd_to_ned);
    (e[0].to_degrees(), e[1].to_degrees())
}

#[test]
fn the_calibration_removes_the_tilt_of_an_accelerometer_bias() {
    let bias = Vec3::new(0.1, -0.1, 0.05);
    let (roll, pitch) = tilt_at_rest_deg(bias, Params::new());
    // Uncalibrated: the bias reads as a tilt of about b / g (0.58 deg for 0.1 m/s^2).
    println!("uncalibrated: roll {roll:.3} deg, pitch {pitch:.3} deg");
    assert!(roll.abs() > 0.4 && pitch.abs() > 0.4, "{roll} {pitch}");
    let (roll, pitch) = tilt_at_rest_deg(bias, calibrated(bias, Vec3::repeat(1.0)));
    println!("calibrated: roll {roll:.4} deg, pitch {pitch:.4} deg");
    assert!(roll.abs() < 0.01 && pitch.abs() < 0.01, "{roll} {pitch}");
}
