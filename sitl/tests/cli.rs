//! The `octolink` binary's CLI contract (docs/architecture.md).

use std::process::Command;

fn octolink() -> Command {
    Command::new(env!("CARGO_BIN_EXE_octolink"))
}

#[test]
fn airframe_octo_x_prints_json() {
    let out = octolink().args(["airframe", "octo-x"]).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rotors = v["rotors"].as_array().unwrap();
    assert_eq!(rotors.len(), 8);
    for r in rotors {
        assert_eq!(r["position_frd_m"].as_array().unwrap().len(), 3);
        let spin = r["spin"].as_i64().unwrap();
        assert!(spin == 1 || spin == -1);
        assert!(r["c_t"].as_f64().unwrap() > 0.0);
        assert!(r["c_q"].as_f64().unwrap() >= 0.0);
        assert!(r["radius_m"].as_f64().unwrap() > 0.0);
    }
    let g = v["effectiveness"].as_array().unwrap();
    assert_eq!(g.len(), 4);
    for row in g {
        assert_eq!(row.as_array().unwrap().len(), 8);
    }
    assert_eq!(v["name"], "octo-x");
    assert!(v["omega_max_rad_s"].as_f64().unwrap() > v["omega_min_rad_s"].as_f64().unwrap());
}

#[test]
fn airframe_unknown_fails() {
    let out = octolink()
        .args(["airframe", "no-such-frame"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no-such-frame") && err.contains("quad-x"),
        "{err}"
    );
}

#[test]
fn run_with_unknown_key_fails_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let scen = dir.path().join("typo.toml");
    std::fs::write(
        &scen,
        "duration_s = 1.0\n[estimator]\norder = 1\npoles = 50.0\n",
    )
    .unwrap();
    let out_dir = dir.path().join("results");
    let out = octolink()
        .current_dir(dir.path())
        .arg("run")
        .arg(&scen)
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("poles"), "{err}");
    assert!(err.contains("line 4"), "{err}");
    assert!(err.contains("typo.toml"), "{err}");
    assert!(out.stdout.is_empty());
    assert!(!out_dir.exists());

    // Default output dir (out/<stem>) is not created either.
    let out = octolink()
        .current_dir(dir.path())
        .args(["run", "typo.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!dir.path().join("out").exists());
}

#[test]
fn run_with_bad_value_fails_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let scen = dir.path().join("neg.toml");
    std::fs::write(&scen, "[plant]\nmass_kg = -1\n").unwrap();
    let out = octolink()
        .current_dir(dir.path())
        .args(["run", "neg.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("plant.mass_kg must be > 0"), "{err}");
    assert!(!dir.path().join("out").exists());
}

#[test]
fn run_missing_file_fails() {
    let out = octolink()
        .args(["run", "/nonexistent/x.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}
