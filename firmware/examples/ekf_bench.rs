//! Cost of the onboard estimator per control step on this machine, and its memory.
//!
//! `cargo run --release -p firmware --example ekf_bench` runs 60 s of 1 kHz steps (IMU every
//! step, baro and mag at 50 Hz, GPS at 10 Hz, a slow circle) through
//! [`firmware::estimation::Estimation`] and prints the mean, median and upper percentiles of the
//! step time (one step in ten has a covariance prediction), and the sizes of `Estimation` and
//! `Vehicle`.
//! The instruction count on the Cortex-M4 (QEMU) is measured by the embedded example.

use firmware::estimation::Estimation;
use firmware::params::{ParamId, Params};
use firmware::sensors::{BaroSample, GpsSample, ImuSample, MagSample, SensorFrame};
use firmware::state::VehicleState;
use firmware::{Real, Vec3, GRAVITY_M_S2};
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let mut p = Params::new();
    p.set_id(ParamId::Ekf2En, 1.0).unwrap();
    let mag = Vec3::new(0.21, 0.018, 0.42);
    let steps = 60_000;
    let truth = VehicleState::at_rest(Vec3::zeros());
    let mut est = Estimation::new();
    let mut frames = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as Real * 1e-3;
        // A 10 m circle at 0.2 rad/s, level (a kinematic stand-in; the cost does not depend on it).
        let w: Real = 0.2;
        let acc = Vec3::new(-0.4 * (w * t).cos(), -0.4 * (w * t).sin(), 0.0);
        let mut f = SensorFrame {
            imu: Some(ImuSample {
                dt_s: 1e-3,
                gyro_frd_rad_s: Vec3::zeros(),
                accel_frd_m_s2: acc - Vec3::new(0.0, 0.0, GRAVITY_M_S2),
            }),
            mag_ref_ned_gauss: Some(mag),
            ..SensorFrame::default()
        };
        if k % 20 == 0 {
            f.baro = Some(BaroSample { alt_m: 0.0 });
        }
        if k % 20 == 10 {
            f.mag = Some(MagSample {
                field_frd_gauss: mag,
            });
        }
        if k % 100 == 50 {
            f.gps = Some(GpsSample {
                pos_ned_m: Vec3::new(10.0 * (w * t).cos() - 10.0, 10.0 * (w * t).sin(), 0.0),
                vel_ned_m_s: Vec3::new(-2.0 * (w * t).sin(), 2.0 * (w * t).cos(), 0.0),
                eph_m: 0.8,
                epv_m: 1.2,
                fix_type: 3,
                satellites: 12,
                age_s: 0.0,
            });
        }
        frames.push(f);
    }
    let mut times = Vec::with_capacity(steps);
    for (k, f) in frames.iter().enumerate() {
        let t0 = Instant::now();
        est.step(black_box(&truth), black_box(f), &p, false);
        let dt = t0.elapsed().as_secs_f64();
        black_box(est.estimate());
        if k >= 1000 {
            times.push(dt * 1e6);
        }
    }
    let mean = times.iter().sum::<f64>() / times.len() as f64;
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let q = |f: f64| times[((times.len() - 1) as f64 * f) as usize];
    println!(
        "EKF per 1 kHz step: mean {mean:.2} us, median {:.2} us, 95th percentile {:.2} us (the 10 % of steps with a covariance prediction), 99th {:.2} us",
        q(0.5),
        q(0.95),
        q(0.99)
    );
    println!(
        "size_of Estimation = {} B, Vehicle = {} B (Real = {} B)",
        core::mem::size_of::<Estimation>(),
        core::mem::size_of::<firmware::vehicle::Vehicle>(),
        core::mem::size_of::<Real>()
    );
    println!("converged: {}", est.status().converged);
}
