//! Seed Exercise 4 (momentum-based wrench estimator, seed eq. 28-46) and the RPY controllers of
//! Exercise 2 (seed eq. 13-18) through the headless runner, on the shipped scenario files.
//!
//! Figures measured when these bounds were set (docs/estimator.md, docs/controller-comparison.md):
//! Ex. 4 estimate f = [0.50000, 0.50000, -2.45250] N, tau = [0, 0.00827, 0.19967] N m, mass
//! 1.25000 kg, settled (2 %) after 1.685 s; steady position error 2.3e-2 m without compensation,
//! 2.4e-14 m with; hierarchical / passivity on Ex. 5: max ||e_p|| 1.57e-5 / 1.38e-5 m.

use std::path::PathBuf;

use sitl::headless::output::Row;
use sitl::headless::scenario::ControllerKind;
use sitl::headless::sweep;

mod common;
use common::{norm, run, scenario};

/// Mean ||e_p|| over the last `window_s` of a run (every controller step is recorded).
fn steady_error(rows: &[Row], window_s: f64) -> f64 {
    let t_end = rows.last().map_or(0.0, |r| r.time_s);
    let tail: Vec<f64> = rows
        .iter()
        .filter(|r| r.time_s >= t_end - window_s)
        .map(|r| norm(&r.pos_err_m))
        .collect();
    tail.iter().sum::<f64>() / tail.len() as f64
}

/// The seed's eq. 38-41: within 5 s the estimate settles to f = [0.5, 0.5, -2.45] N and
/// tau = [0, 0.0081, 0.2] N m, and the mass is 1.25 kg.
#[test]
fn ex4_estimate_settles_to_the_seed_values() {
    let sc = scenario("seed/ex4-estimator.toml");
    assert_eq!(sc.estimator.order, 1);
    assert_eq!(sc.estimator.pole, 50.0);
    assert_eq!(sc.controller.rate_hz, 1000);
    assert_eq!(sc.plant_mass_kg(), 1.25);
    let r = run(&sc);
    let s = &r.summary;
    assert!(s.stable, "{}", s.to_json_pretty());
    let rows: Vec<Row> = r.recorder.output_rows().copied().collect();
    assert!(rows.len() > 19_000, "every step recorded");
    for row in rows.iter().filter(|r| r.time_s >= 5.0) {
        let f = row.est_force_n;
        let t = row.est_torque_nm;
        let ctx = format!("t = {}: f = {f:?}, tau = {t:?}", row.time_s);
        assert!((f[0] - 0.5).abs() <= 0.02, "{ctx}");
        assert!((f[1] - 0.5).abs() <= 0.02, "{ctx}");
        assert!((f[2] + 2.45).abs() <= 0.02, "{ctx}");
        assert!(t[0].abs() <= 0.001, "{ctx}");
        assert!((t[1] - 0.0081).abs() <= 0.001, "{ctx}");
        assert!((t[2] - 0.2).abs() <= 0.005, "{ctx}");
    }
    let m = s.estimated_mass_kg.expect("estimated_mass_kg");
    assert!((m - 1.25).abs() <= 0.01, "mass {m}");
    let settle = s.estimator_settling_time_s.expect("settling time");
    assert!(settle <= 5.0, "settling {settle}");
    let f = s.estimated_force_n.expect("estimated_force_n");
    assert!((f[2] + 2.4525).abs() < 1e-3, "{f:?}");
    // tau_pitch is -tau_yaw sin(roll): the yaw torque seen in RPY coordinates at the roll the
    // vehicle holds against the east force (docs/estimator.md).
    let last = rows.last().unwrap();
    let roll = last.euler_rpy_rad[0];
    let tau = s.estimated_torque_nm.expect("estimated_torque_nm");
    assert!(
        (tau[1] - (-0.2 * roll.sin())).abs() < 1e-5,
        "{tau:?} roll {roll}"
    );
    let pitch = last.euler_rpy_rad[1];
    assert!((tau[2] - 0.2 * roll.cos() * pitch.cos()).abs() < 1e-5);
}

/// The same Ex. 4 case through real rotors (quad-X allocation, rotor limits, 0.02 s motor lag):
/// the estimator is fed the wrench the rotors produce and still finds the seed's values. The
/// seed's inertia (1.24 kg m^2) is about 40 times what quad-X's 0.22 m arms can turn with the
/// seed's K_R = 100 (the attitude torques saturate and the disturbed hover diverges), so this
/// flies the Iris-like inertia of the default SITL vehicle with K_R, K_w scaled by the same ratio.
#[test]
fn ex4_with_rotors_and_motor_lag() {
    let mut sc = scenario("seed/ex4-estimator.toml");
    sc.plant.ideal_actuators = false;
    sc.plant.motor_time_constant_s = 0.02;
    sc.vehicle.inertia_kgm2 = [0.029125, 0.029125, 0.055225];
    sc.controller.kr = [2.35, 2.35, 2.2];
    sc.controller.kw = [0.235, 0.235, 0.22];
    sc.validate().unwrap();
    let s = run(&sc).summary;
    assert!(s.stable, "{}", s.to_json_pretty());
    let f = s.estimated_force_n.unwrap();
    let t = s.estimated_torque_nm.unwrap();
    assert!(
        (f[0] - 0.5).abs() < 0.02 && (f[1] - 0.5).abs() < 0.02,
        "{f:?}"
    );
    assert!((f[2] + 2.45).abs() < 0.02, "{f:?}");
    assert!(
        (t[1] - 0.0081).abs() < 0.001 && (t[2] - 0.2).abs() < 0.005,
        "{t:?}"
    );
    assert!((s.estimated_mass_kg.unwrap() - 1.25).abs() < 0.01);
}

/// The estimate of a step force follows p^r / (s + p)^r (r = 1 and r = 3, p = 50): the
/// simulated closed loop against the analytic step response 1 - e^-pt sum_{i<r} (pt)^i / i!.
/// The estimator is discrete (Euler, T_s = 1 ms): its exact response is
/// P(Binomial(k, p T_s) >= r), which differs from the continuous one by at most ~0.2 p T_s.
#[test]
fn step_response_matches_the_transfer_function() {
    let base = scenario("seed/ex4-estimator.toml");
    for r in [1u32, 3] {
        let y = sweep::step_response(&base, r, 50.0, 0.5).unwrap();
        let mut worst: f64 = 0.0;
        for (t, v) in &y {
            worst = worst.max((v - sweep::analytic_step_response(r, 50.0, *t)).abs());
        }
        assert!(worst < 0.012, "r = {r}: max deviation {worst}");
        let (t_end, last) = y.last().unwrap();
        assert!((t_end - 0.5).abs() < 1e-9);
        assert!((last - 1.0).abs() < 1e-3, "r = {r}: {last}");
        // t_50 where the analytic one is.
        let t50 = y.iter().find(|(_, v)| *v >= 0.5).unwrap().0;
        let t50_analytic = sweep::analytic_delay_s(r, 50.0);
        assert!(
            (t50 - t50_analytic).abs() < 0.003,
            "r = {r}: {t50} vs {t50_analytic}"
        );
    }
}

/// The seed's findings on r and p (Figs. 3-9): a higher p is faster with more overshoot, a higher
/// r adds delay, and a very high r (130) is unstable.
#[test]
fn sweep_reproduces_the_seed_findings() {
    let base = scenario("seed/ex4-estimator.toml");
    let by_p: Vec<sweep::SweepResult> = [1.0, 50.0, 500.0]
        .iter()
        .map(|p| sweep::run_case(&base, 1, *p).unwrap().result)
        .collect();
    let (p1, p50, p500) = (&by_p[0], &by_p[1], &by_p[2]);
    assert!(p1.stable && p50.stable && p500.stable);
    let ts = |r: &sweep::SweepResult| r.settling_time_s.expect("settles");
    assert!(ts(p1) > ts(p50) && ts(p50) >= ts(p500), "{by_p:?}");
    let os = |r: &sweep::SweepResult| r.overshoot_pct.unwrap();
    assert!(os(p1) < 1.0, "p = 1 does not overshoot: {}", os(p1));
    assert!(os(p500) > os(p50) && os(p50) > os(p1), "{by_p:?}");
    // p = 50: a 2 % settling within 5 s (the seed's choice).
    assert!(ts(p50) < 5.0);

    let by_r: Vec<sweep::SweepResult> = [1u32, 5, 30, 130]
        .iter()
        .map(|r| sweep::run_case(&base, *r, 50.0).unwrap().result)
        .collect();
    for w in by_r[..3].windows(2) {
        assert!(w[1].delay_s.unwrap() > w[0].delay_s.unwrap(), "{by_r:?}");
    }
    for r in &by_r[..3] {
        assert!(r.stable, "{r:?}");
        let (d, a) = (r.delay_s.unwrap(), r.delay_analytic_s);
        assert!(
            (d - a).abs() <= 0.1 * a + 0.005,
            "r = {}: delay {d} vs {a}",
            r.order
        );
    }
    assert!(!by_r[3].stable, "r = 130 diverges: {:?}", by_r[3]);
    assert!(by_r[3].recursion_max_eig > 1.0);
}

/// With compensation the steady-state position error under the Ex. 4 disturbances drops by far
/// more than 100 times (geometric controller; the RPY controllers too).
#[test]
fn compensation_removes_the_steady_state_error() {
    for kind in [
        ControllerKind::Geometric,
        ControllerKind::Hierarchical,
        ControllerKind::Passivity,
    ] {
        let mut sc = scenario("seed/ex4-estimator.toml");
        sc.controller.kind = kind;
        sc.estimator.compensate = false;
        let off = run(&sc);
        sc.estimator.compensate = true;
        let on = run(&sc);
        assert!(off.summary.stable && on.summary.stable);
        let rows_off: Vec<Row> = off.recorder.output_rows().copied().collect();
        let rows_on: Vec<Row> = on.recorder.output_rows().copied().collect();
        let (e_off, e_on) = (steady_error(&rows_off, 2.0), steady_error(&rows_on, 2.0));
        assert!(e_off > 0.01, "{kind:?}: uncompensated error {e_off}");
        assert!(e_on * 100.0 <= e_off, "{kind:?}: {e_on} vs {e_off}");
        assert!(e_on < 1e-6, "{kind:?}: compensated error {e_on}");
    }
}

/// The hierarchical and passivity-based controllers track the seed's Ex. 5 line (seed gains and
/// vehicle, ideal actuators) to the accuracy of the geometric one.
#[test]
fn rpy_controllers_track_ex5() {
    for (kind, bound) in [
        (ControllerKind::Hierarchical, 2.5e-5),
        (ControllerKind::Passivity, 2.5e-5),
    ] {
        let mut sc = scenario("seed/ex5-geometric.toml");
        sc.controller.kind = kind;
        let r = run(&sc);
        let s = &r.summary;
        assert!(s.stable, "{kind:?}: {}", s.to_json_pretty());
        assert!(r.failure.is_none());
        assert!(
            s.max_position_error_m <= bound,
            "{kind:?}: max ||e_p|| {}",
            s.max_position_error_m
        );
        assert!(
            s.max_attitude_error <= 1e-4,
            "{kind:?}: {}",
            s.max_attitude_error
        );
        let end = s.final_position_ned_m;
        let d = norm(&[end[0] - 1.0, end[1] - 1.0, end[2] - 4.0]);
        assert!(d <= 1e-6, "{kind:?}: final {end:?}");
        // No estimator in this scenario: nothing reported.
        assert!(s.estimated_force_n.is_none() && s.estimated_mass_kg.is_none());
    }
}

/// An RPY controller that is driven through theta = +-90 deg stops the run with a clear reason
/// (a broken stability bound of docs/scenarios.md, or the singularity itself when the bound is
/// wide enough); nothing non-finite is recorded. The geometric controller recovers from the same
/// start.
#[test]
fn rpy_singularity_stops_the_run_without_nan() {
    for kind in [ControllerKind::Hierarchical, ControllerKind::Passivity] {
        let mut sc = scenario("seed/ex5-geometric.toml");
        sc.controller.kind = kind;
        sc.plant.initial_attitude_error_axis = [1.0, 1.0, 0.0];
        sc.plant.initial_attitude_error_deg = 150.0;
        sc.duration_s = 5.0;
        let r = run(&sc);
        assert!(!r.summary.stable, "{kind:?}");
        assert!(r.recorder.all_finite(), "{kind:?}: a NaN was recorded");
        let why = r.failure.clone().unwrap_or_default();
        assert!(
            why.contains("singularity")
                || why.contains("not finite")
                || why.contains("above the bound")
                || r.summary.max_position_error_m >= 1e3,
            "{kind:?}: {why}"
        );
        assert_eq!(r.summary.unstable_reason.as_deref(), Some(why.as_str()));
    }
    let mut sc = scenario("seed/ex5-geometric.toml");
    sc.controller.kind = ControllerKind::Hierarchical;
    sc.plant.initial_attitude_error_axis = [1.0, 1.0, 0.0];
    sc.plant.initial_attitude_error_deg = 150.0;
    // 1 m below the start: the position bound is 11 m, and the singularity comes first.
    sc.plant.initial_position_error_ned_m = [0.0, 0.0, 1.0];
    let r = run(&sc);
    assert!(
        r.failure
            .as_deref()
            .unwrap_or("")
            .contains("RPY singularity"),
        "{:?}",
        r.failure
    );
    sc.controller.kind = ControllerKind::Geometric;
    let g = run(&sc);
    assert!(g.summary.stable && g.failure.is_none());
}

/// `octolink sweep` and `octolink compare` run, print their tables and write their files.
#[test]
fn sweep_and_compare_commands_write_their_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let exe = env!("CARGO_BIN_EXE_octolink");
    let scenario =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios/seed/ex4-estimator.toml");
    let out = std::process::Command::new(exe)
        .args(["sweep", "--orders", "1,3", "--poles", "50", "--scenario"])
        .arg(&scenario)
        .arg("--out")
        .arg(dir.path().join("sweep"))
        .output()
        .unwrap();
    common::assert_success(&out);
    let table = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        table.lines().filter(|l| l.starts_with("| ")).count(),
        3,
        "{table}"
    );
    for f in [
        "sweep.md",
        "sweep.csv",
        "sweep_r1.png",
        "sweep_p50.png",
        "wrench_r1_p50.png",
        "step_response.png",
    ] {
        assert!(dir.path().join("sweep").join(f).is_file(), "{f}");
    }
    let out = std::process::Command::new(exe)
        .args(["compare", "--out"])
        .arg(dir.path().join("compare"))
        .output()
        .unwrap();
    common::assert_success(&out);
    let md = std::fs::read_to_string(dir.path().join("compare/comparison.md")).unwrap();
    // 5 cases x 3 disturbances x 3 controllers, plus the header.
    assert_eq!(md.lines().filter(|l| l.starts_with("| ")).count(), 46);
    assert!(dir.path().join("compare/compare_circle.png").is_file());
    assert!(dir
        .path()
        .join("compare/comparison_components.md")
        .is_file());
    // A bad base scenario is a usage error.
    let out = std::process::Command::new(exe)
        .args(["sweep", "--scenario", "/nonexistent.toml", "--out"])
        .arg(dir.path().join("bad"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}
