//! `[sensors]`: the headless loop on the onboard EKF (issue 18). Seeded determinism of the
//! estimator output, the default unchanged, the estimate converging with ideal sensors, and the
//! bad values that name their key.

mod common;

use common::{run, scenario};
use firmware::state::VehicleState;
use sitl::headless::scenario::{Scenario, SensorModelName};

/// Seed Ex. 5 with the PX4-like sensors and the EKF, `seed`, cut to `duration_s`.
fn ex5_ekf(seed: u64, duration_s: f64) -> Scenario {
    let mut sc = scenario("sensors/ex5-geometric-ekf.toml");
    sc.sensors.seed = seed;
    sc.duration_s = duration_s;
    sc.validate().unwrap();
    sc
}

/// Every float of every estimate, as bits.
fn bits(trace: &[VehicleState]) -> Vec<u64> {
    trace
        .iter()
        .flat_map(|s| {
            s.pos_ned_m
                .iter()
                .chain(s.vel_ned_m_s.iter())
                .chain(s.rot_frd_to_ned.iter())
                .chain(s.rate_frd_rad_s.iter())
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn same_seed_gives_bit_identical_estimates_other_seed_differs() {
    let a = run(&ex5_ekf(3, 2.0));
    let b = run(&ex5_ekf(3, 2.0));
    let c = run(&ex5_ekf(4, 2.0));
    assert_eq!(a.estimates.len(), 2001, "one estimate per controller step");
    assert_eq!(bits(&a.estimates), bits(&b.estimates));
    assert_eq!(a.summary.estimation, b.summary.estimation);
    assert_eq!(
        a.summary.final_position_ned_m.map(f64::to_bits),
        b.summary.final_position_ned_m.map(f64::to_bits)
    );
    assert_eq!(a.estimates.len(), c.estimates.len());
    let (ab, cb) = (bits(&a.estimates), bits(&c.estimates));
    let differing = ab.iter().zip(&cb).filter(|(x, y)| x != y).count();
    assert!(
        differing > ab.len() / 2,
        "another seed must give other estimates: {differing} of {} floats differ",
        ab.len()
    );
}

#[test]
fn without_the_table_no_sensor_runs_and_the_seed_figures_stay() {
    let plain = scenario("seed/ex5-geometric.toml");
    assert!(!plain.sensors.ekf);
    let r = run(&plain);
    assert!(r.estimates.is_empty());
    assert!(r.summary.estimation.is_none());
    assert!(!r.summary.to_json_pretty().contains("estimation"));
    // The same scenario with `ekf = false` but noisy sensors named: still the truth, bit for bit.
    let mut named = plain.clone();
    named.sensors.model = SensorModelName::Px4Default;
    named.sensors.seed = 9;
    let n = run(&named);
    assert_eq!(
        n.summary.rms_position_error_m.to_bits(),
        r.summary.rms_position_error_m.to_bits()
    );
    assert_eq!(
        n.summary.final_position_ned_m.map(f64::to_bits),
        r.summary.final_position_ned_m.map(f64::to_bits)
    );
}

#[test]
fn ideal_sensors_estimate_converges_to_the_truth() {
    let mut sc = ex5_ekf(0, 5.0);
    sc.sensors.model = SensorModelName::Ideal;
    let r = run(&sc);
    let e = r.summary.estimation.expect("estimation block");
    assert!(e.converged_at_start, "{e:?}");
    assert!(e.rms_horizontal_error_m < 0.01, "{e:?}");
    assert!(e.rms_vertical_error_m < 0.01, "{e:?}");
    assert!(e.rms_attitude_error_deg < 0.05, "{e:?}");
    let truth = run(&{
        let mut t = sc.clone();
        t.sensors.ekf = false;
        t
    });
    let d = (r.summary.rms_position_error_m - truth.summary.rms_position_error_m).abs();
    assert!(
        d < 0.005,
        "tracking on the ideal EKF {} vs truth {}",
        r.summary.rms_position_error_m,
        truth.summary.rms_position_error_m
    );
}

#[test]
fn noisy_sensors_estimate_is_reported_against_the_truth() {
    let r = run(&ex5_ekf(1, 20.0));
    let e = r.summary.estimation.clone().expect("estimation block");
    assert!(e.converged_at_start, "{e:?}");
    // The pre-flight waits for the GPS checks (10 s, as PX4) after the tilt alignment.
    assert!((10.0..20.0).contains(&e.preflight_s), "{e:?}");
    assert!(
        e.rms_horizontal_error_m > 0.0 && e.rms_horizontal_error_m < 0.1,
        "{e:?}"
    );
    assert!(
        e.rms_vertical_error_m > 0.0 && e.rms_vertical_error_m < 0.2,
        "{e:?}"
    );
    assert!(r.summary.stable);
    // The recorded tracking error is the truth's: the final position error equals the final
    // true position minus the end of the line.
    let end = [1.0, 1.0, 4.0];
    let fin = r.summary.final_position_ned_m;
    let true_err =
        ((fin[0] - end[0]).powi(2) + (fin[1] - end[1]).powi(2) + (fin[2] - end[2]).powi(2)).sqrt();
    assert!((r.summary.final_position_error_m - true_err).abs() < 1e-9);
}

fn err(text: &str) -> String {
    Scenario::from_toml_str(text).unwrap_err().to_string()
}

#[test]
fn bad_values_name_the_key() {
    let e = err("[sensors]\nmodel = \"perfect\"\n");
    assert!(e.contains("perfect") && e.contains("px4-default"), "{e}");
    let e = err("[sensors]\nseed = -1\n");
    assert!(e.contains("seed") || e.contains("line 2"), "{e}");
    let e = err("[sensors]\nekf = 1\n");
    assert!(e.contains("ekf") || e.contains("line 2"), "{e}");
    let e =
        err("[sensors]\nekf = true\n[controller]\nrate_hz = 50\n[output]\nrecord_rate_hz = 50\n");
    assert!(e.contains("sensors.ekf") && e.contains("50"), "{e}");
    let e = err("[sensors]\nnoise = 0\n");
    assert!(e.contains("noise"), "{e}");
}

#[test]
fn cli_bad_sensors_value_exits_2_and_writes_nothing() {
    let r = common::run_file(
        "bad.toml",
        "duration_s = 1.0\n[sensors]\nmodel = \"perfect\"\nekf = true\n",
    );
    assert_eq!(r.code, Some(2));
    assert!(
        r.stderr.contains("perfect") && r.stderr.contains("bad.toml"),
        "{}",
        r.stderr
    );
    assert!(r.stdout.is_empty());
    assert!(!r.wrote_out_dir);
}
