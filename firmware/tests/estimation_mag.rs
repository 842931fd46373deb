//! Magnetometer fusion modes (EKF2_MAG_TYPE, `firmware::estimation` `fuse_mag`): on the ground
//! (automatic) the field corrects the heading only, in the air all three axes correct the tilt
//! too, and a non-finite sample changes nothing.
// The onboard EKF's tests: built with the feature `ekf` (default on).
#![cfg(feature = "ekf")]

use firmware::estimation::Ekf;
use firmware::params::{ParamId, Params};
use firmware::sensors::{ImuSample, MagSample, SensorFrame};
use firmware::{so3, Real, Vec3, GRAVITY_M_S2};

/// Earth field, NED, gauss (inclination ~63 deg).
const B_NED: Vec3 = Vec3::new(0.21, 0.018, 0.42);
const DT: Real = 1e-3;

/// A level vehicle at rest (ideal IMU) seeing the field of a body rolled by `mag_roll_deg`
/// (a magnetometer disagreeing with the accelerometer about the tilt); mag at 50 Hz.
fn frame(k: usize, mag_roll_deg: Real, mag: Option<Vec3>) -> SensorFrame {
    let r = so3::rot_from_euler_zyx(mag_roll_deg.to_radians(), 0.0, 0.0);
    SensorFrame {
        imu: Some(ImuSample {
            dt_s: DT,
            gyro_frd_rad_s: Vec3::zeros(),
            accel_frd_m_s2: Vec3::new(0.0, 0.0, -GRAVITY_M_S2),
        }),
        mag: k.is_multiple_of(20).then(|| MagSample {
            field_frd_gauss: mag.unwrap_or(r.transpose() * B_NED),
        }),
        mag_ref_ned_gauss: Some(B_NED),
        ..SensorFrame::default()
    }
}

/// Aligned at rest for 2 s, then `secs` of the rolled field; returns (roll, yaw) change, deg.
fn roll_and_yaw_after(landed: bool, mag_type: Real, secs: Real) -> (Real, Real) {
    let mut p = Params::new();
    p.set_id(ParamId::Ekf2MagType, mag_type).unwrap();
    let mut ekf = Ekf::new();
    for k in 0..2000 {
        ekf.update(&frame(k, 0.0, None), &p, landed);
    }
    assert!(ekf.tilt_aligned() && ekf.yaw_aligned());
    let before = so3::euler_zyx(&ekf.state().rot_frd_to_ned);
    for k in 0..(secs / DT) as usize {
        ekf.update(&frame(k, 5.0, None), &p, landed);
    }
    let after = so3::euler_zyx(&ekf.state().rot_frd_to_ned);
    (
        (after.x - before.x).to_degrees(),
        so3::wrap_pi(after.z - before.z).to_degrees(),
    )
}

#[test]
fn on_the_ground_the_field_corrects_the_heading_only() {
    // One magnetometer sample (the window ends before the next): its direct correction.
    let one = 0.019;
    let (roll_ground, yaw_ground) = roll_and_yaw_after(true, 0.0, one);
    let (roll_air, _) = roll_and_yaw_after(false, 0.0, one);
    eprintln!(
        "one sample: roll ground {roll_ground:e} air {roll_air:e}, yaw ground {yaw_ground:e} deg"
    );
    // In the air (3-axis with tilt) the magnetometer pulls the roll towards its 5 deg.
    assert!(roll_air > 1e-3, "roll in the air moved {roll_air} deg");
    // On the ground the tilt gains are zero: the roll moves only through the gyro bias the
    // sample corrected (PX4 zeroes the tilt gains only, likewise), integrated over 19 ms.
    assert!(
        roll_ground.abs() < 0.05 * roll_air,
        "ground {roll_ground} deg vs air {roll_air} deg"
    );
    // The heading takes the disagreement instead (a rolled field looks like a heading change).
    assert!(
        yaw_ground.abs() > 1e-3,
        "yaw on the ground moved {yaw_ground} deg"
    );
    // EKF2_MAG_TYPE 2 fuses the tilt on the ground as well, 1 never (in the air either).
    let (roll_type2, _) = roll_and_yaw_after(true, 2.0, one);
    assert!(
        (roll_type2 - roll_air).abs() < 1e-9,
        "type 2 on the ground: {roll_type2} deg"
    );
    let (roll_type1, _) = roll_and_yaw_after(false, 1.0, one);
    assert!(
        (roll_type1 - roll_ground).abs() < 1e-9,
        "type 1 in the air: {roll_type1} deg"
    );
}

#[test]
fn a_nan_field_sample_is_rejected_and_the_state_stays_finite() {
    let p = Params::new();
    let mut ekf = Ekf::new();
    for k in 0..2000 {
        ekf.update(&frame(k, 0.0, None), &p, false);
    }
    let before = ekf.state();
    for k in 0..200 {
        let bad = Vec3::new(Real::NAN, 0.1, Real::INFINITY);
        ekf.update(&frame(k, 0.0, Some(bad)), &p, false);
    }
    let after = ekf.state();
    assert!(after.rot_frd_to_ned.iter().all(|v| v.is_finite()));
    let d = so3::euler_zyx(&(before.rot_frd_to_ned.transpose() * after.rot_frd_to_ned));
    // Rounding only (the f32 core runs this test too: docs/scalar.md).
    let tol: Real = 1e-6 + 100.0 * Real::EPSILON;
    assert!(d.norm() < tol, "attitude moved by {d:?} rad on NaN samples");
}
