//! Ground and ceiling effect per rotor with partial coverage (seed Ex. 3, eq. 26-27; issue 4),
//! closed loop through the headless runner on the shipped scenarios in
//! `scenarios/ground-effect/`, and open loop on the plant for the moment signs.

use std::path::PathBuf;

use firmware::airframe::{Airframe, MAX_ROTORS};
use firmware::so3::rot_from_euler_zyx;
use firmware::state::VehicleState;
use firmware::{Mat3, Vec3};
use sitl::headless::output::Summary;
use sitl::headless::runner::run_scenario;
use sitl::headless::scenario::Scenario;
use sitl::physics::environment::{
    ceiling_effect_gain, ground_effect_gain, BoxSurface, Environment, DEFAULT_CEILING_K1,
};
use sitl::physics::plant::{Plant, PlantParams};

const M: f64 = 1.5;
const WEIGHT_N: f64 = M * 9.81;
/// Rotor radius of the quad-X preset.
const RHO: f64 = 0.12;

mod common;

fn scenario(rel: &str) -> Scenario {
    common::scenario(&format!("ground-effect/{rel}"))
}

fn run(sc: &Scenario) -> Summary {
    let r = run_scenario(sc).unwrap_or_else(|e| panic!("run: {e}"));
    assert!(r.summary.stable, "{}", r.summary.to_json_pretty());
    r.summary
}

fn mean_gain(s: &Summary) -> f64 {
    let g = &s
        .environment
        .as_ref()
        .expect("environment summary")
        .mean_rotor_thrust_gain;
    g.iter().sum::<f64>() / g.len() as f64
}

/// Hover with the rotor plane `h_m` above the ground (rotor hubs at the centre-of-mass height).
fn ground_hover(h_m: f64) -> Summary {
    let mut sc = scenario("hover-near-ground.toml");
    sc.trajectory.start_ned_m = [0.0, 0.0, -h_m];
    run(&sc)
}

/// Hover with the rotor plane `d_m` below a ceiling at 2.5 m, with the seed's stiff altitude
/// gain (kp_z = 200): the ceiling effect's negative stiffness needs it close to the ceiling.
fn ceiling_hover(d_m: f64) -> Summary {
    let mut sc = scenario("hover-near-ceiling.toml");
    sc.controller.kp[2] = 200.0;
    sc.controller.kv[2] = 30.0;
    sc.trajectory.start_ned_m = [0.0, 0.0, -2.5 + d_m];
    run(&sc)
}

#[test]
fn hover_thrust_near_the_ground_is_weight_over_the_ground_effect_gain() {
    for h_over_r in [0.75, 1.0, 1.5, 2.0, 3.0, 4.0, 8.0] {
        let s = ground_hover(h_over_r * RHO);
        // The height actually held (no integral action: a little above the reference).
        let h = -s.final_position_ned_m[2];
        let k_formula = ground_effect_gain(h, RHO);
        let k = mean_gain(&s);
        assert!(
            (k - k_formula).abs() < 1e-4,
            "h {h}: gain {k} vs eq. (26) {k_formula}"
        );
        let expected = WEIGHT_N / k_formula;
        let err = (s.hover_thrust_n - expected).abs() / expected;
        println!("ground h/rho {h_over_r}: held h = {h:.4} m, k = {k:.4}, u_T = {:.4} N, m g / k = {expected:.4} N", s.hover_thrust_n);
        assert!(
            err < 0.01,
            "h/rho {h_over_r}: u_T {} vs m g / k = {expected} ({:.3} %)",
            s.hover_thrust_n,
            100.0 * err
        );
        if h_over_r >= 4.0 {
            // Beyond two rotor diameters the gain has vanished.
            assert!(k - 1.0 < 0.005, "h/rho {h_over_r}: gain {k}");
            assert!((s.hover_thrust_n - WEIGHT_N).abs() / WEIGHT_N < 0.005);
        }
        if h_over_r <= 1.0 {
            assert!(k > 1.05, "h/rho {h_over_r}: gain {k} is no ground effect");
        }
    }
}

#[test]
fn hover_thrust_near_a_ceiling_is_weight_over_the_ceiling_effect_gain() {
    let k2 = 0.5 * RHO;
    for d_over_r in [0.25, 0.5, 1.0, 2.0, 4.0, 8.0] {
        let s = ceiling_hover(d_over_r * RHO);
        let d = s.final_position_ned_m[2] + 2.5;
        assert!(
            d > 0.0,
            "d/rho {d_over_r}: sucked to the ceiling, z {}",
            s.final_position_ned_m[2]
        );
        // The scenario has the ground on too (2.5 m below the ceiling): its small gain multiplies.
        let k_formula =
            ceiling_effect_gain(d, RHO, DEFAULT_CEILING_K1, k2) * ground_effect_gain(2.5 - d, RHO);
        let k = mean_gain(&s);
        assert!(
            (k - k_formula).abs() < 1e-3,
            "d {d}: gain {k} vs eq. (27) {k_formula}"
        );
        let expected = WEIGHT_N / k_formula;
        let err = (s.hover_thrust_n - expected).abs() / expected;
        println!("ceiling d/rho {d_over_r}: held d = {d:.4} m, k = {k:.4}, u_T = {:.4} N, m g / k = {expected:.4} N", s.hover_thrust_n);
        assert!(
            err < 0.01,
            "d/rho {d_over_r}: u_T {} vs m g / k = {expected} ({:.3} %)",
            s.hover_thrust_n,
            100.0 * err
        );
        if d_over_r >= 4.0 {
            assert!(k - 1.0 < 0.005, "d/rho {d_over_r}: gain {k}");
        }
        if d_over_r <= 0.5 {
            assert!(k > 1.08, "d/rho {d_over_r}: gain {k} is no ceiling effect");
        }
    }
}

#[test]
fn a_reference_too_close_under_the_ceiling_is_sucked_up() {
    // The seed: the ceiling effect "attracts the vehicle toward obstacles". With kp_z = 60 there
    // is no equilibrium 0.06 m below the ceiling: the vehicle ends against it.
    let mut sc = scenario("hover-near-ceiling.toml");
    sc.trajectory.start_ned_m = [0.0, 0.0, -2.44];
    let s = run(&sc);
    assert!(
        (s.final_position_ned_m[2] + 2.5).abs() < 1e-6,
        "z {}",
        s.final_position_ned_m[2]
    );
    // The shipped scenario (one radius below) holds.
    let s = run(&scenario("hover-near-ceiling.toml"));
    assert!((s.final_position_ned_m[2] + 2.38).abs() < 0.02);
}

fn iris_plant(env: Environment, state: VehicleState) -> Plant {
    let inertia = Mat3::from_diagonal(&Vec3::new(0.029125, 0.029125, 0.055225));
    let mut p = PlantParams::new(Airframe::quad_x(), M, inertia);
    p.environment = env;
    Plant::new(p, state).unwrap()
}

fn hover_speed() -> f64 {
    (WEIGHT_N / (4.0 * Airframe::quad_x().rotors()[0].c_t)).sqrt()
}

/// Open loop ("attitude control off"): equal hover speeds for `t_s` from a small roll (or
/// pitch) tilt at rest. Returns (effect torque about the tilt axis at the start, tilt angle
/// change after `t_s`).
fn open_loop_tilt(env: Environment, z_ned_m: f64, roll: f64, pitch: f64, t_s: f64) -> (f64, f64) {
    let mut s = VehicleState::at_rest(Vec3::new(0.0, 0.0, z_ned_m));
    s.rot_frd_to_ned = rot_from_euler_zyx(roll, pitch, 0.0);
    let mut p = iris_plant(env, s);
    let w = [hover_speed(); MAX_ROTORS];
    p.set_rotor_speeds_rad_s(&w);
    let tau = p.proximity_wrench().torque_frd_nm;
    let (axis, tilt0) = if roll != 0.0 { (0, roll) } else { (1, pitch) };
    for _ in 0..(t_s / 1e-3).round() as usize {
        p.step(&w, 1e-3);
    }
    let e = firmware::so3::euler_zyx(&p.state().rot_frd_to_ned);
    (tau[axis], e[axis] - tilt0)
}

#[test]
fn tilt_near_the_ground_is_opposed_and_near_a_ceiling_amplified() {
    let tilt = 5f64.to_radians();
    let ground = Environment::ground();
    let ceiling = Environment {
        ceiling_ned_m: Some(-2.5),
        ..Environment::ground()
    };
    for (roll, pitch) in [(tilt, 0.0), (-tilt, 0.0), (0.0, tilt), (0.0, -tilt)] {
        let sign = (roll + pitch).signum();
        // Rotors 0.5 rho to 1.1 rho above the ground (arm 0.22 m, 5 deg: +-19 mm).
        let (tau_g, d_g) = open_loop_tilt(ground.clone(), -RHO, roll, pitch, 0.1);
        assert!(
            tau_g * sign < -1e-3,
            "ground: moment {tau_g} must oppose tilt {sign}"
        );
        // 0.1 s open loop: the tilt has moved back towards level (no other moment acts).
        assert!(d_g * sign < 0.0, "ground: tilt change {d_g}");
        // Rotors 0.12 m below a ceiling.
        let (tau_c, d_c) = open_loop_tilt(ceiling.clone(), -2.5 + RHO, roll, pitch, 0.1);
        assert!(
            tau_c * sign > 1e-4,
            "ceiling: moment {tau_c} must increase tilt {sign}"
        );
        assert!(d_c * sign > 0.0, "ceiling: tilt change {d_c}");
        // Far from both: no moment.
        let (tau_far, _) = open_loop_tilt(ground.clone(), -3.0, roll, pitch, 0.0);
        assert!(tau_far.abs() < 1e-3 * tau_g.abs(), "far: {tau_far}");
    }
}

#[test]
fn half_over_a_table_edge_pitches_away_and_the_controller_holds() {
    let s = run(&scenario("table-edge.toml"));
    let e = s.environment.clone().unwrap();
    let g = &e.mean_rotor_thrust_gain;
    // Quad-X: rotors 1 and 3 are the front (over the table), 2 and 4 the rear (over the floor).
    assert!(g[0] > 1.04 && g[2] > 1.04, "front gains {g:?}");
    assert!(g[1] < 1.002 && g[3] < 1.002, "rear gains {g:?}");
    // The seed: the partial ground effect's moment pushes the covered side up, away from the
    // surface (nose up, tau_y > 0 in FRD), "preventing the grasp".
    let tau = e.mean_effect_torque_frd_nm;
    assert!(tau[1] > 0.03, "moment {tau:?}");
    assert!(tau[0].abs() < 1e-9 && tau[2].abs() < 1e-9);
    // The controller still holds the hover.
    assert!(
        s.final_position_error_m < 0.02,
        "{}",
        s.final_position_error_m
    );
    assert!(s.max_position_error_m < 0.02);
    assert!(s.max_attitude_error < 0.02);
    assert!(!e.final_on_ground);
}

#[test]
fn front_rotors_under_a_beam_pitch_towards_it() {
    let s = run(&scenario("beam-above.toml"));
    let e = s.environment.clone().unwrap();
    let g = &e.mean_rotor_thrust_gain;
    assert!(g[0] > 1.05 && g[2] > 1.05, "front gains {g:?}");
    assert!(g[1] < 1.001 && g[3] < 1.001, "rear gains {g:?}");
    // Partial ceiling effect: the covered side is pulled up, towards the surface ("facilitates
    // the grasp"): nose up again, now towards the beam above.
    assert!(
        e.mean_effect_torque_frd_nm[1] > 0.05,
        "{:?}",
        e.mean_effect_torque_frd_nm
    );
    assert!(s.final_position_error_m < 0.03);
    assert!(s.max_attitude_error < 0.03);
}

#[test]
fn half_covered_rotors_in_the_plant_give_the_coverage_weighted_gain() {
    // One rotor disc exactly half over a table top: the mean of the two gains.
    let table = BoxSurface {
        min_ned_m: Vec3::new(0.13, -1.0, -0.8),
        max_ned_m: Vec3::new(2.0, 1.0, 0.0),
    };
    let env = Environment {
        ground: true,
        boxes: vec![table],
        ..Environment::default()
    };
    let p = iris_plant(env, VehicleState::at_rest(Vec3::new(0.0, 0.0, -0.8 - RHO)));
    let k = p.proximity_gains();
    let half = 0.5 * ground_effect_gain(RHO, RHO) + 0.5 * ground_effect_gain(0.8 + RHO, RHO);
    // Rotors 1 (front right) and 3 (front left) have their hubs on the edge x = 0.13.
    assert!(
        (k[0] - half).abs() < 1e-12 && (k[2] - half).abs() < 1e-12,
        "{k:?}"
    );
    let floor = ground_effect_gain(0.8 + RHO, RHO);
    assert!((k[1] - floor).abs() < 1e-12 && (k[3] - floor).abs() < 1e-12);
    assert_eq!(&k[4..], &[1.0; MAX_ROTORS - 4]);
}

#[test]
fn takeoff_and_landing_through_the_ground_effect() {
    let s = run(&scenario("takeoff.toml"));
    let e = s.environment.clone().unwrap();
    assert!((s.final_position_ned_m[2] + 1.5).abs() < 0.01);
    assert!(!e.final_on_ground);
    assert!((e.final_gear_height_m.unwrap() - 1.4).abs() < 0.01);
    let s = run(&scenario("landing.toml"));
    let e = s.environment.clone().unwrap();
    assert!(e.final_on_ground, "{}", s.to_json_pretty());
    assert_eq!(e.final_gear_height_m, Some(0.0));
    assert!((s.final_position_ned_m[2] + 0.1).abs() < 1e-12);
}

#[test]
fn seed_scenarios_stay_without_environment() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios/seed/ex5-geometric.toml");
    let sc = Scenario::from_file(&path).unwrap();
    assert!(!sc.environment.ground);
    assert!(!sc.environment.to_environment().has_surfaces());
    let s = run(&sc);
    assert!(s.environment.is_none());
    let json = s.to_json_pretty();
    assert!(!json.contains("\"environment\""), "{json}");
}

#[test]
fn environment_keys_are_validated_by_name() {
    let base = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../scenarios/ground-effect/table-edge.toml"),
    )
    .unwrap();
    let bad = |from: &str, to: &str| {
        assert!(base.contains(from), "{from}");
        let text = base.replace(from, to);
        Scenario::from_toml_str(&text).unwrap_err()
    };
    let e = bad(
        "max_ned_m = [2.0, 1.0, 0.0]",
        "max_ned_m = [2.0, 1.0, -0.9]",
    );
    assert_eq!(e.key(), Some("environment.box[0].max_ned_m[2]"), "{e}");
    let e = bad("[[environment.box]]", "[[environment.box]]\nheight = 1.0");
    assert!(e.to_string().contains("height"), "{e}");
    let e = bad("ground = true", "ground = true\nceiling_k1 = 0.0");
    assert_eq!(e.key(), Some("environment.ceiling_k1"), "{e}");
    let e = bad("ground = true", "ground = true\nceiling_k2_m = -0.1");
    assert_eq!(e.key(), Some("environment.ceiling_k2_m"), "{e}");
    let e = bad("ground = true", "ground = true\nrotor_radius_m = 0.0");
    assert_eq!(e.key(), Some("environment.rotor_radius_m"), "{e}");
    let e = bad(
        "ground = true",
        "ground = true\nfriction_coefficient = -1.0",
    );
    assert_eq!(e.key(), Some("environment.friction_coefficient"), "{e}");
    let e = bad("ground = true", "ground = true\nrotor_effect = false");
    assert!(e.to_string().contains("rotor_effect"), "{e}");
    let e = bad(
        "start_ned_m = [0.0, 0.0, -0.92]",
        "start_ned_m = [0.5, 0.0, -0.5]",
    );
    assert_eq!(
        e.key(),
        Some("trajectory.start_ned_m"),
        "inside the table: {e}"
    );
    let e = bad(
        "[environment]",
        "[plant]\nlanding_gear_height_m = -0.1\n[environment]",
    );
    assert_eq!(e.key(), Some("plant.landing_gear_height_m"), "{e}");
    let e = bad(
        "[environment]",
        "[plant]\nideal_actuators = true\n[environment]",
    );
    assert_eq!(e.key(), Some("plant.ideal_actuators"), "{e}");
    // Contact only is fine with ideal actuators.
    let ok = base
        .replace(
            "[environment]",
            "[plant]\nideal_actuators = true\n[environment]",
        )
        .replace("ground = true", "ground = true\nrotor_effects = false");
    Scenario::from_toml_str(&ok).unwrap();
    // Overrides parse and reach the plant's environment.
    let text = base.replace(
        "ground = true",
        "ground = true\nrotor_radius_m = 0.1\nceiling_k1 = 8.0\nceiling_k2_m = 0.05\nfriction_coefficient = 0.3",
    );
    let env = Scenario::from_toml_str(&text)
        .unwrap()
        .environment
        .to_environment();
    assert_eq!(env.rotor_effects.rotor_radius_m, Some(0.1));
    assert_eq!(env.rotor_effects.ceiling_k1, 8.0);
    assert_eq!(env.rotor_effects.ceiling_k2_m, Some(0.05));
    assert_eq!(env.friction_coefficient, 0.3);
    assert_eq!(env.boxes.len(), 1);
    assert_eq!(env.boxes[0].top_ned_m(), -0.8);
}

#[test]
fn octolink_run_writes_the_effect_columns_and_plot() {
    let dir = tempfile::tempdir().unwrap();
    let scen = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios/ground-effect/table-edge.toml");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_octolink"))
        .arg("run")
        .arg(&scen)
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    common::assert_success(&out);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    let env = &summary["environment"];
    assert_eq!(env["mean_rotor_thrust_gain"].as_array().unwrap().len(), 4);
    assert!(env["mean_effect_torque_frd_nm"][1].as_f64().unwrap() > 0.03);
    assert!(summary["hover_thrust_n"].as_f64().unwrap() > 13.0);
    let csv = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|x| x == "csv"))
        .expect("a CSV");
    let text = std::fs::read_to_string(csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    for col in [
        "rotor1_thrust_gain",
        "rotor4_thrust_gain",
        "effect_thrust_n",
        "effect_torque_y_nm",
        "gear_height_m",
        "on_ground",
    ] {
        assert!(header.contains(&col), "missing {col}: {header:?}");
    }
    for line in text.lines().skip(1) {
        assert_eq!(line.split(',').count(), header.len());
    }
    let png = std::fs::read(
        dir.path()
            .join(sitl::headless::output::ENVIRONMENT_PLOT_FILE),
    )
    .unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}
