//! Seed Exercise 5 (geometric SE(3) control, seed eq. 47-60) through the headless runner, on the
//! shipped scenario files: tracking figures of the quintic and septic lines, recovery from a large
//! initial error, the Ex. 5 flight with real rotors, and the summary contract.
//!
//! Figures measured when these bounds were set (docs/geometric-control.md): quintic max ||e_p||
//! 1.57e-5 m, max ||e_R|| 7.0e-5, final ||e_p|| 8.5e-8 m; septic 7.4e-8 m and 4.7e-8; recovery
//! final 2.2e-5 m after 30 s; real rotors max 1.6e-2 m (rotor spin-up at t = 0), 5.3e-5 m after 1 s.

use sitl::headless::output::Summary;

/// m g of the seed vehicle, N.
const WEIGHT_N: f64 = 1.5 * 9.81;

mod common;
use common::{norm, run, scenario};

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    norm(&[a[0] - b[0], a[1] - b[1], a[2] - b[2]])
}

/// Every numeric field of the summary that the runner fills in without an estimator.
fn numeric_fields(s: &Summary) -> Vec<(&'static str, f64)> {
    let mut v = vec![
        ("max_position_error_m", s.max_position_error_m),
        ("rms_position_error_m", s.rms_position_error_m),
        ("final_position_error_m", s.final_position_error_m),
        ("max_attitude_error", s.max_attitude_error),
        ("max_velocity_error_m_s", s.max_velocity_error_m_s),
        ("sim_time_s", s.sim_time_s),
        ("wall_time_s", s.wall_time_s),
        ("hover_thrust_n", s.hover_thrust_n),
        (
            "max_angular_velocity_error_rad_s",
            s.max_angular_velocity_error_rad_s,
        ),
        ("final_thrust_n", s.final_thrust_n),
    ];
    if let Some(rtf) = s.real_time_factor {
        v.push(("real_time_factor", rtf));
    }
    for (k, x) in s.final_position_ned_m.iter().enumerate() {
        v.push((
            ["final_position_n", "final_position_e", "final_position_d"][k],
            *x,
        ));
    }
    v
}

/// (a) Seed Ex. 5 as shipped: the seed reports position errors of order 1e-6 m and attitude errors
/// of order 1e-5; we measure 1.57e-5 m (the start transient of the quintic's jerk jump, see the
/// docs) and 7.0e-5.
#[test]
fn ex5_quintic_tracks_the_line_to_seed_accuracy() {
    let sc = scenario("seed/ex5-geometric.toml");
    assert_eq!(sc.duration_s, 20.0);
    let r = run(&sc);
    let s = &r.summary;
    assert!(s.stable, "{}", s.to_json_pretty());
    assert!(
        (s.sim_time_s - 20.0).abs() < 1e-9,
        "sim time {}",
        s.sim_time_s
    );
    assert!(
        s.max_position_error_m <= 2.5e-5,
        "max ||e_p|| = {} m",
        s.max_position_error_m
    );
    assert!(
        s.max_attitude_error <= 1e-4,
        "max ||e_R|| = {}",
        s.max_attitude_error
    );
    // The run ends where the line does; the final recorded row is the one at t = 20 s.
    let last = r.recorder.last().expect("rows recorded");
    assert!((last.time_s - 20.0).abs() < 1e-9);
    let end = [1.0, 1.0, 4.0];
    assert!(
        dist(&last.pos_ned_m, &end) <= 1e-6,
        "final position {:?}",
        last.pos_ned_m
    );
    assert!(
        dist(&s.final_position_ned_m, &end) <= 1e-6,
        "summary final position {:?}",
        s.final_position_ned_m
    );
    assert!(s.final_position_error_m <= 1e-6);
    // At rest at the end: u_T = m g (the seed's Fig. 5a).
    assert!(
        (last.thrust_n - WEIGHT_N).abs() <= 1e-3,
        "final u_T = {} N, m g = {WEIGHT_N} N",
        last.thrust_n
    );
    // The error is a tracking error, not a frozen reference: the vehicle flew the 3.3 m line.
    let first = r.recorder.rows().first().expect("rows recorded");
    assert!(dist(&first.pos_ned_m, &last.pos_ned_m) > 3.3);
}

/// (b) Septic time law (zero jerk at both ends): no start transient, 1e-6 throughout.
#[test]
fn ex5_septic_tracks_within_a_micrometre_the_whole_flight() {
    let sc = scenario("seed/ex5-geometric-septic.toml");
    assert_eq!(
        sc.trajectory.time_law,
        sitl::headless::scenario::TimeLaw::Septic,
        "the file must select the septic law"
    );
    let r = run(&sc);
    let s = &r.summary;
    assert!(s.stable);
    assert!((s.sim_time_s - 20.0).abs() < 1e-9);
    assert!(
        s.max_position_error_m <= 1e-6,
        "max ||e_p|| = {} m",
        s.max_position_error_m
    );
    assert!(
        s.max_attitude_error <= 1e-6,
        "max ||e_R|| = {}",
        s.max_attitude_error
    );
    // Every recorded row, not only the statistics (which use every step anyway).
    for row in r.recorder.output_rows() {
        assert!(norm(&row.pos_err_m) <= 1e-6, "t = {}", row.time_s);
        assert!(norm(&row.att_err) <= 1e-6, "t = {}", row.time_s);
    }
    assert!(dist(&s.final_position_ned_m, &[1.0, 1.0, 4.0]) <= 1e-6);
    assert!((s.final_thrust_n - WEIGHT_N).abs() <= 1e-3);
}

/// (c) 150 deg initial attitude error about a horizontal axis plus 1 m position error, hover
/// reference: the vehicle falls while upside down (u_T clamped to 0), turns over and settles.
/// Measured: max ||e_p|| 1.29 m, ||e_p|| < 1e-2 m from t = 14.8 s, 2.2e-5 m at 30 s; ||e_R|| <
/// 1e-3 from t = 11.3 s.
#[test]
fn recovers_from_150_deg_and_1_m_initial_error() {
    let sc = scenario("recovery-150deg.toml");
    let p = &sc.plant;
    assert_eq!(p.initial_attitude_error_deg, 150.0);
    assert_eq!(p.initial_attitude_error_axis[2], 0.0, "horizontal axis");
    assert!((norm(&p.initial_position_error_ned_m) - 1.0).abs() < 1e-12);
    assert_eq!(
        sc.trajectory.kind,
        sitl::headless::scenario::TrajectoryKind::Hover
    );
    let r = run(&sc);
    let s = &r.summary;
    assert!(s.stable, "{}", s.to_json_pretty());
    assert!((s.sim_time_s - sc.duration_s).abs() < 1e-9);
    let rows: Vec<_> = r.recorder.output_rows().collect();
    // It did start upside down-ish: 150 deg about a horizontal axis tilts z_b 150 deg off down.
    let first = rows[0];
    assert!(norm(&first.att_err) > 0.4, "e_R(0) = {:?}", first.att_err);
    assert!(
        (norm(&first.pos_err_m) - 1.0).abs() < 1e-12,
        "e_p(0) = {:?}",
        first.pos_err_m
    );
    // Bounded on the way (it falls about 0.4 m before it has turned over).
    assert!(
        s.max_position_error_m < 2.0,
        "max ||e_p|| = {}",
        s.max_position_error_m
    );
    assert!(
        s.final_position_error_m < 1e-2,
        "final ||e_p|| = {} m",
        s.final_position_error_m
    );
    let last = rows[rows.len() - 1];
    assert!(
        norm(&last.att_err) < 1e-3,
        "final ||e_R|| = {}",
        norm(&last.att_err)
    );
    // Settled, not passing through: the last 5 s all within 1e-2 m and 1e-3.
    for row in rows.iter().filter(|r| r.time_s >= sc.duration_s - 5.0) {
        assert!(norm(&row.pos_err_m) < 1e-2, "t = {}", row.time_s);
        assert!(norm(&row.att_err) < 1e-3, "t = {}", row.time_s);
    }
    assert!((s.hover_thrust_n - WEIGHT_N).abs() < 1e-2);
}

/// (c) Seed Ex. 5 flown through real rotors: quad-X allocation (Iris-like rotors), rotor speed
/// limits, first-order motor lag 0.02 s. The rotors start at omega_min = 0, so the vehicle sags
/// while they spin up. Measured: max ||e_p|| 1.62e-2 m (that sag, t < 0.2 s), 5.3e-5 m after
/// t = 1 s, final 3.4e-6 m, max ||e_R|| 7.3e-5. Bounds: about 6x, 10x, 15x and 14x those.
#[test]
fn ex5_with_real_rotors_and_motor_lag_stays_bounded() {
    let mut sc = scenario("seed/ex5-geometric.toml");
    sc.plant.ideal_actuators = false;
    sc.plant.motor_time_constant_s = 0.02;
    assert_eq!(sc.vehicle.airframe, "quad-x");
    sc.validate().expect("valid");
    let r = run(&sc);
    let s = &r.summary;
    assert!(s.stable, "{}", s.to_json_pretty());
    assert!((s.sim_time_s - 20.0).abs() < 1e-9);
    assert!(
        s.max_position_error_m <= 0.1,
        "max ||e_p|| = {} m",
        s.max_position_error_m
    );
    assert!(
        s.max_attitude_error <= 1e-3,
        "max ||e_R|| = {}",
        s.max_attitude_error
    );
    let rows: Vec<_> = r.recorder.output_rows().collect();
    let after_spin_up = rows
        .iter()
        .filter(|r| r.time_s >= 1.0)
        .map(|r| norm(&r.pos_err_m))
        .fold(0.0, f64::max);
    assert!(
        after_spin_up <= 5e-4,
        "max ||e_p|| after 1 s = {after_spin_up} m"
    );
    assert!(
        s.final_position_error_m <= 5e-5,
        "final ||e_p|| = {} m",
        s.final_position_error_m
    );
    // The rotors really flew it: four speeds recorded, near hover at the end.
    let last = rows[rows.len() - 1];
    assert_eq!(last.rotor_count, 4);
    let hover_w = (WEIGHT_N / (4.0 * 5.84e-6_f64)).sqrt();
    for w in &last.rotor_omega_rad_s[..4] {
        assert!(
            (w / hover_w - 1.0).abs() < 0.05,
            "rotor speed {w} vs {hover_w}"
        );
    }
    assert!((last.thrust_n - WEIGHT_N).abs() <= 1e-2);
}

/// (d) The estimator-free Ex. 5 run: stable, every number finite, the estimator fields null, and
/// the contract keys present in summary.json.
#[test]
fn ex5_summary_is_stable_finite_and_complete() {
    let sc = scenario("seed/ex5-geometric.toml");
    assert!(!sc.estimator.compensate);
    let s = run(&sc).summary;
    assert!(s.stable);
    for (name, v) in numeric_fields(&s) {
        assert!(v.is_finite(), "{name} = {v}");
    }
    assert!(s.wall_time_s > 0.0);
    let rtf = s.real_time_factor.expect("real_time_factor");
    assert!(rtf > 0.0 && rtf.is_finite());
    assert!((rtf - s.sim_time_s / s.wall_time_s).abs() <= 1e-9 * rtf);
    assert_eq!(s.samples, 20_001);
    assert!((s.hover_thrust_n - WEIGHT_N).abs() < 0.1);
    assert!(s.rms_position_error_m <= s.max_position_error_m);
    assert!(s.final_position_error_m <= s.max_position_error_m);
    let json: serde_json::Value = serde_json::from_str(&s.to_json_pretty()).expect("JSON");
    for key in sitl::headless::output::CONTRACT_KEYS {
        let v = json
            .get(key)
            .unwrap_or_else(|| panic!("summary.json lacks {key}"));
        if key.starts_with("estimat") {
            // No estimator in this scenario: nothing to report.
            assert!(v.is_null(), "{key} = {v}");
        } else {
            assert!(!v.is_null(), "{key} is null");
        }
    }
    assert_eq!(json["stable"], serde_json::Value::Bool(true));
}

/// A diverging run is reported as such (so that `stable` in the tests above can fail): Ex. 5 with
/// a plant whose inertia is 1000 times smaller than the controller's model. The rate loop gain
/// K_w / I = 8000 1/s at a 1 ms sample time is beyond the sampled loop's stability limit.
#[test]
fn a_diverging_run_is_not_stable() {
    let mut sc = scenario("seed/ex5-geometric.toml");
    let i = sc.vehicle.inertia_kgm2;
    sc.plant.inertia_kgm2 = Some([i[0] * 1e-3, i[1] * 1e-3, i[2] * 1e-3]);
    sc.validate().expect("a valid scenario, only a bad model");
    let s = run(&sc).summary;
    assert!(!s.stable, "{}", s.to_json_pretty());
}
