//! The f32 controller core (`firmware-f32`, docs/scalar.md) flown by the f64 plant through the
//! headless runner (`controller.scalar = "f32"`): seed Ex. 5 next to the f64 core, seed Ex. 4's
//! estimated mass, and a bad `controller.scalar` value.
//!
//! Measured when these bounds were set: Ex. 5 max ||e_p|| 1.5745e-5 m in f32 and f64 (difference
//! 1.3e-10 m), max ||e_R|| differs by 1.8e-10; Ex. 4 mass 1.25 kg in both.

use sitl::headless::scenario::{ScalarKind, Scenario};

mod common;
use common::{norm, run, scenario};

/// Unit roundoff of the f32 core.
const EPS32: f64 = f32::EPSILON as f64;

/// Seed Ex. 5 in f32 tracks the line as the f64 core does.
///
/// Derived bound on the difference of the two cores' position errors: the f32 core sees each
/// position rounded to f32 (<= eps/2 |p|) and forms e_p = p - p_d with one more rounding
/// (<= eps |p|); a constant measurement offset moves the flown path one-to-one through the PD
/// position loop (DC gain 1), per axis, so the norm moves by at most sqrt(3) * 1.5 eps |p|_max.
/// The attitude and thrust roundings (eps |u_T| = 1.8e-6 N against k_p = 100-200 N/m) add less
/// than 1e-8 m. With |p|_max = |[1, 1, 4]| = 4.24 m: sqrt(3) * 1.5 * 1.19e-7 * 4.24 = 1.3e-6 m; the
/// bound is about twice that: 6 eps |p|_max = 3.0e-6 m.
#[test]
fn ex5_in_f32_tracks_like_f64() {
    let f64_sc = scenario("seed/ex5-geometric.toml");
    let f32_sc = scenario("seed/ex5-geometric-f32.toml");
    assert_eq!(f64_sc.controller.scalar, ScalarKind::F64);
    assert_eq!(f32_sc.controller.scalar, ScalarKind::F32);
    let (a, b) = (run(&f64_sc), run(&f32_sc));
    let (s64, s32) = (&a.summary, &b.summary);
    assert!(s32.stable, "{}", s32.to_json_pretty());
    let p_max = norm(&[1.0, 1.0, 4.0]);
    let bound = 6.0 * EPS32 * p_max;
    let d_max = (s32.max_position_error_m - s64.max_position_error_m).abs();
    let d_rms = (s32.rms_position_error_m - s64.rms_position_error_m).abs();
    assert!(
        d_max <= bound && d_rms <= bound,
        "max ||e_p|| f32 {} f64 {} (diff {d_max:e}), rms diff {d_rms:e}, bound {bound:e}",
        s32.max_position_error_m,
        s64.max_position_error_m
    );
    // e_R: entries of R rounded to f32 (eps/2) and the e_R formula's ~10 roundings of O(1)
    // values: <= 16 eps.
    let d_att = (s32.max_attitude_error - s64.max_attitude_error).abs();
    assert!(d_att <= 16.0 * EPS32, "max ||e_R|| diff {d_att:e}");
    // The seed's own figure, as for f64 (sitl/tests/seed_ex5.rs).
    assert!(s32.max_position_error_m <= 2.5e-5);
    // The f32 core really flew: its arithmetic is not the f64 one (the final error of 8.5e-8 m
    // is below the f32 resolution of a position near 4 m, 4.8e-7 m).
    assert_ne!(s32.final_position_error_m, s64.final_position_error_m);
    let last = b.recorder.last().expect("rows recorded");
    let end = [1.0, 1.0, 4.0];
    let d_end = norm(&[
        last.pos_ned_m[0] - end[0],
        last.pos_ned_m[1] - end[1],
        last.pos_ned_m[2] - end[2],
    ]);
    assert!(d_end <= 1e-6 + bound, "end {d_end:e} m");
}

/// Seed Ex. 4 in f32: the estimated mass within 1 % of the true 1.25 kg (the target),
/// and the force estimate as in f64 (sitl/tests/seed_ex4.rs).
#[test]
fn ex4_in_f32_estimates_the_mass_within_one_percent() {
    let mut sc = scenario("seed/ex4-estimator.toml");
    sc.controller.scalar = ScalarKind::F32;
    let r = run(&sc);
    let s = &r.summary;
    assert!(s.stable, "{}", s.to_json_pretty());
    let m = s.estimated_mass_kg.expect("estimator on");
    assert!((m - 1.25).abs() <= 0.0125, "mass {m} kg");
    let f = s.estimated_force_n.expect("estimator on");
    assert!(
        (f[0] - 0.5).abs() <= 0.02 && (f[1] - 0.5).abs() <= 0.02,
        "{f:?}"
    );
    assert!((f[2] + 2.45).abs() <= 0.02, "{f:?}");
}

/// A bad `controller.scalar` names the key; `octolink run` exits 2 and writes nothing.
#[test]
fn bad_scalar_names_the_key_and_exits_2() {
    let e = Scenario::from_toml_str("[controller]\nscalar = \"f16\"\n").unwrap_err();
    assert!(e.to_string().contains("controller.scalar"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad.toml");
    std::fs::write(&file, "[controller]\nscalar = 32\n").unwrap();
    let out_dir = dir.path().join("out");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_octolink"))
        .arg("run")
        .arg(&file)
        .arg("-o")
        .arg(&out_dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("scalar"), "{err}");
    assert!(!out_dir.exists());
}
