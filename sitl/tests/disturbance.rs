//! Issue 13 headless: disturbances in scenario files (wind, payload, rotor failure), the
//! estimator's compensation against them, and the truth of `"stable"`. Runs the shipped scenarios
//! under `scenarios/disturbance/` and `scenarios/unstable/`; figures in docs/disturbances.md.

mod common;

use common::{assert_success, run, scenario};
use sitl::headless::scenario::Scenario;
use sitl::headless::stability::torque_warning;
use std::process::Command;

/// Steady position error (m) of a run: the final one (the runs end 15 s after the disturbance).
fn steady_error_m(rel: &str) -> (f64, sitl::headless::output::Summary) {
    let r = run(&scenario(rel));
    assert!(r.summary.stable, "{rel}: {:?}", r.summary.unstable_reason);
    (r.summary.final_position_error_m, r.summary)
}

#[test]
fn compensation_cuts_the_steady_wind_error_by_100x() {
    let (without, s0) = steady_error_m("disturbance/wind-4ms.toml");
    let (with, s1) = steady_error_m("disturbance/wind-4ms-comp.toml");
    // 4 m/s on the 0.05 m^2 drag area: 0.49 N, well above what the loop ignores.
    assert!(
        without > 0.05,
        "the wind must push the vehicle: {without} m"
    );
    assert!(
        with * 100.0 <= without,
        "with {with} m, without {without} m"
    );
    for s in [&s0, &s1] {
        let f = s.estimated_force_n.expect("estimator on");
        assert!((f[0] - 0.49).abs() < 0.01, "estimated drag {f:?}");
        assert_eq!(s.saturated_fraction, 0.0);
    }
}

#[test]
fn compensation_cuts_the_payload_error_by_100x_and_the_mass_is_estimated_within_1_percent() {
    let (without, s0) = steady_error_m("disturbance/payload-0.3kg.toml");
    let (with, s1) = steady_error_m("disturbance/payload-0.3kg-comp.toml");
    assert!(without > 0.1, "0.3 kg on kp_z = 9 N/m: {without} m");
    assert!(
        with * 100.0 <= without,
        "with {with} m, without {without} m"
    );
    for s in [&s0, &s1] {
        assert!((s.true_mass_kg - 1.8).abs() < 1e-12, "payload dropped on");
        let m = s.estimated_mass_kg.expect("estimator on");
        assert!(
            (m - s.true_mass_kg).abs() <= 0.01 * s.true_mass_kg,
            "estimated {m} kg"
        );
    }
}

#[test]
fn the_issues_crash_example_reads_unstable_with_the_reason() {
    let sc = scenario("unstable/seed-gains-on-quad-rotors.toml");
    let warning =
        torque_warning(&sc).expect("the seed gains ask more torque than quad rotors give");
    assert!(
        warning.contains("controller.kr") && warning.contains("roll"),
        "{warning}"
    );
    let r = run(&sc);
    let s = &r.summary;
    assert!(!s.stable);
    let reason = s.unstable_reason.as_deref().expect("a reason");
    assert!(reason.contains("bound"), "{reason}");
    assert!(
        s.sim_time_s < sc.duration_s / 2.0,
        "stopped early at {} s",
        s.sim_time_s
    );
    assert!(
        s.saturated_fraction > 0.5,
        "saturated {}",
        s.saturated_fraction
    );
    assert_eq!(s.warnings, vec![warning]);
    assert!(r.failure.is_some());
}

#[test]
fn a_quad_that_loses_a_rotor_is_reported_unstable_after_the_failure() {
    let sc = scenario("disturbance/quad-rotor1-off.toml");
    assert!(torque_warning(&sc).is_none(), "SITL gains fit the rotors");
    let s = run(&sc).summary;
    assert!(!s.stable);
    assert!(
        s.sim_time_s > 5.0 && s.sim_time_s < 7.0,
        "after the failure at 5 s: {}",
        s.sim_time_s
    );
    assert!(s.saturated_fraction > 0.0);
}

#[test]
fn octo_and_hexa_survive_a_rotor_off_once_the_allocator_drops_it() {
    for n in ["octo", "hexa"] {
        let blind = run(&scenario(&format!("disturbance/{n}-rotor3-off.toml"))).summary;
        assert!(
            !blind.stable,
            "{n}: without reallocation the 1 m bound breaks"
        );
        let sc = scenario(&format!("disturbance/{n}-rotor3-off-detected.toml"));
        let s = run(&sc).summary;
        assert!(s.stable, "{n}: {:?}", s.unstable_reason);
        assert_eq!(s.sim_time_s, sc.duration_s);
        // Detected 0.1 s after the failure: the excursion stays well inside the bound.
        assert!(
            s.max_position_error_m < 0.5,
            "{n}: {}",
            s.max_position_error_m
        );
        assert!(
            s.final_position_error_m < 0.01,
            "{n}: {}",
            s.final_position_error_m
        );
    }
}

#[test]
fn hover_and_seed_runs_stay_stable_with_their_bounds() {
    for rel in ["recovery-150deg.toml", "seed/ex5-geometric.toml"] {
        let s = run(&scenario(rel)).summary;
        assert!(s.stable, "{rel}: {:?}", s.unstable_reason);
        assert_eq!(s.unstable_reason, None);
        assert_eq!(s.saturated_fraction, 0.0, "ideal actuators never saturate");
    }
}

fn invalid(text: &str) -> String {
    Scenario::from_toml_str(text).unwrap_err().to_string()
}

#[test]
fn bad_disturbance_keys_are_named() {
    for (text, key) in [
        ("[disturbance]\nwinds = [1, 0, 0]\n", "winds"),
        (
            "[disturbance]\npayload_kg = -5.0\n",
            "disturbance.payload_kg",
        ),
        (
            "[disturbance]\npayload_kg = 15.0\n",
            "disturbance.payload_kg",
        ),
        (
            "[disturbance]\nwind_ned_m_s = [60, 0, 0]\n",
            "disturbance.wind_ned_m_s",
        ),
        (
            "[disturbance]\ngust_amplitude_m_s = 25.0\n",
            "disturbance.gust_amplitude_m_s",
        ),
        ("[disturbance]\nextforce = 1\n", "extforce"),
        (
            "[disturbance]\next_force_ned_n = [0, 0, 1e4]\n",
            "disturbance.ext_force_ned_n",
        ),
        ("[plant]\ndrag_area_m2 = -1.0\n", "plant.drag_area_m2"),
        (
            "[[disturbance.rotor_failure]]\nmotor = 5\nkind = \"off\"\nat_s = 1.0\n",
            "disturbance.rotor_failure[0].motor",
        ),
        (
            "[[disturbance.rotor_failure]]\nmotor = 0\nkind = \"off\"\nat_s = 1.0\n",
            "disturbance.rotor_failure[0].motor",
        ),
        (
            "[[disturbance.rotor_failure]]\nmotor = 1\nkind = \"broken\"\nat_s = 1.0\n",
            "broken",
        ),
        (
            "[[disturbance.rotor_failure]]\nmotor = 1\nkind = \"off\"\nat_s = -1.0\n",
            "disturbance.rotor_failure[0].at_s",
        ),
        (
            "[[disturbance.rotor_failure]]\nmotor = 1\nkind = \"off\"\nat_s = 1.0\n\
             detected_after_s = -0.1\n",
            "disturbance.rotor_failure[0].detected_after_s",
        ),
    ] {
        let e = invalid(text);
        assert!(e.contains(key), "{text:?}: {e}");
    }
}

#[test]
fn run_with_a_bad_disturbance_exits_2_and_writes_nothing() {
    let r = common::run_file(
        "bad.toml",
        "duration_s = 1.0\n[disturbance]\npayload_kg = -5.0\n",
    );
    assert_eq!(r.code, Some(2));
    assert!(r.stderr.contains("disturbance.payload_kg"), "{}", r.stderr);
    assert!(!r.wrote_out_dir);
}

#[test]
fn run_prints_the_torque_warning_and_unstable_reason() {
    let dir = tempfile::tempdir().unwrap();
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios/unstable/seed-gains-on-quad-rotors.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_octolink"))
        .arg("run")
        .arg(&path)
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_success(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("warning: controller.kr"), "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(v["stable"], false);
    assert!(v["unstable_reason"].as_str().unwrap().contains("bound"));
    assert!(v["saturated_fraction"].as_f64().unwrap() > 0.5);
}
