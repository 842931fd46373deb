//! Scenario file parsing and validation: errors name the key (and line), defaults round-trip.

use std::path::PathBuf;

use sitl::headless::scenario::{
    load_airframe, ControllerKind, Scenario, ScenarioErrorKind, TimeLaw, TrajectoryKind,
};

/// The example of docs/architecture.md ("Scenario files"), verbatim.
const DESIGN_EXAMPLE: &str = r#"
duration_s = 25.0
[vehicle]                       # the nominal model the controller knows
airframe = "quad-x"
mass_kg = 1.5
inertia_kgm2 = [1.2416, 1.2416, 2.4832]
[plant]                         # the true vehicle and world; differences are model errors
mass_kg = 1.25                  # defaults to vehicle.mass_kg
force_ned_n = [0.5, 0.5, 0.0]   # constant external force, world frame
torque_frd_nm = [0.0, 0.0, 0.2] # constant external torque, body frame
[environment]
ground = false                  # ground plane at z = 0 (on for SITL, off by default here)
ceiling_ned_m = -3.0            # optional ceiling plane (z of the ceiling), absent = none
[controller]
kind = "geometric"              # "hierarchical" | "passivity"
rate_hz = 1000
kp = [100, 100, 200]
kv = [1, 1, 20]
kr = [100, 100, 100]
kw = [10, 10, 10]
[estimator]
order = 1                       # r
pole = 50.0                     # p, all r poles at -p
compensate = false              # feed the estimate back into the controller
[trajectory]
kind = "line-quintic"           # straight line, quintic time law; "hover" holds start_ned_m, start_yaw_deg
start_ned_m = [0, 0, 1]
end_ned_m = [1, 1, 4]
start_yaw_deg = 0
end_yaw_deg = 20
duration_s = 20
time_law = "quintic"            # or "septic" (zero jerk at both ends)
"#;

fn err(text: &str) -> String {
    Scenario::from_toml_str(text).unwrap_err().to_string()
}

#[test]
fn design_example_parses() {
    let s = Scenario::from_toml_str(DESIGN_EXAMPLE).unwrap();
    assert_eq!(s.plant.mass_kg, Some(1.25));
    assert_eq!(s.plant_mass_kg(), 1.25);
    assert_eq!(s.plant_inertia_kgm2(), [1.2416, 1.2416, 2.4832]);
    assert_eq!(s.plant.force_ned_n, [0.5, 0.5, 0.0]);
    assert_eq!(s.environment.ceiling_ned_m, Some(-3.0));
    assert_eq!(s.controller.kind, ControllerKind::Geometric);
    assert_eq!(s.trajectory.kind, TrajectoryKind::LineQuintic);
    assert_eq!(s.trajectory.time_law, TimeLaw::Quintic);
    // Everything the example states equals the defaults apart from the plant and ceiling.
    let mut d = Scenario::default();
    d.plant.mass_kg = Some(1.25);
    d.plant.force_ned_n = [0.5, 0.5, 0.0];
    d.plant.torque_frd_nm = [0.0, 0.0, 0.2];
    d.environment.ceiling_ned_m = Some(-3.0);
    assert_eq!(s, d);
}

#[test]
fn unknown_key_is_named_with_its_line() {
    let text = "duration_s = 5.0\n[plant]\nmass_kg = 1.2\nmas_kg = 1.0\n";
    let msg = err(text);
    assert!(msg.contains("mas_kg"), "{msg}");
    assert!(msg.contains("line 4"), "{msg}");
    assert!(msg.contains("unknown field"), "{msg}");
    // Top level too.
    let msg = err("durration_s = 5.0\n");
    assert!(
        msg.contains("durration_s") && msg.contains("line 1"),
        "{msg}"
    );
    // Unknown table.
    let msg = err("[vehicel]\nmass_kg = 1\n");
    assert!(msg.contains("vehicel"), "{msg}");
}

#[test]
fn wrong_type_is_named_with_its_line() {
    let msg = err("[vehicle]\nmass_kg = \"heavy\"\n");
    assert!(msg.contains("line 2"), "{msg}");
    assert!(msg.contains("mass_kg"), "{msg}");
    assert!(msg.contains("invalid type"), "{msg}");
    let msg = err("[controller]\nkp = [1, 2]\n");
    assert!(msg.contains("line 2") && msg.contains("kp"), "{msg}");
    let msg = err("[controller]\nkind = \"pid\"\n");
    assert!(msg.contains("pid") && msg.contains("geometric"), "{msg}");
}

#[test]
fn negative_mass_names_the_key() {
    let e = Scenario::from_toml_str("[plant]\nmass_kg = -1\n").unwrap_err();
    assert_eq!(e.key(), Some("plant.mass_kg"));
    assert_eq!(e.to_string(), "plant.mass_kg must be > 0, got -1");
    let msg = err("[vehicle]\nmass_kg = -1.5\n");
    assert!(msg.contains("vehicle.mass_kg must be > 0"), "{msg}");
}

#[test]
fn zero_duration_rejected() {
    assert_eq!(err("duration_s = 0\n"), "duration_s must be > 0, got 0");
    assert!(err("[trajectory]\nduration_s = -2\n").contains("trajectory.duration_s"));
}

#[test]
fn impossible_values_name_their_key() {
    let cases: &[(&str, &str)] = &[
        (
            "[vehicle]\ninertia_kgm2 = [1, 0, 1]\n",
            "vehicle.inertia_kgm2[1]",
        ),
        (
            "[plant]\ninertia_kgm2 = [1, 1, -1]\n",
            "plant.inertia_kgm2[2]",
        ),
        ("[controller]\nrate_hz = 300\n", "plant.physics_rate_hz"),
        ("[controller]\nrate_hz = 0\n", "controller.rate_hz"),
        ("[plant]\nphysics_rate_hz = 1500\n", "plant.physics_rate_hz"),
        ("[estimator]\norder = 0\n", "estimator.order"),
        ("[estimator]\npole = 0\n", "estimator.pole"),
        ("[estimator]\npole = nan\n", "estimator.pole"),
        ("[controller]\nkp = [1, inf, 1]\n", "controller.kp[1]"),
        ("[controller]\nkw = [1, 1, -1]\n", "controller.kw[2]"),
        (
            "[plant]\nforce_ned_n = [nan, 0, 0]\n",
            "plant.force_ned_n[0]",
        ),
        (
            "[plant]\nmotor_time_constant_s = -0.01\n",
            "plant.motor_time_constant_s",
        ),
        (
            "[vehicle]\nairframe = \"no-such-frame\"\n",
            "vehicle.airframe",
        ),
        ("[plant]\nairframe = \"octo-x\"\n", "plant.airframe"),
        (
            "[plant]\ninitial_attitude_error_deg = 10\ninitial_attitude_error_axis = [0, 0, 0]\n",
            "plant.initial_attitude_error_axis",
        ),
        ("[environment]\nground = true\n", "trajectory.start_ned_m"),
        (
            "[environment]\nceiling_ned_m = 2.0\n",
            "trajectory.start_ned_m",
        ),
        ("[output]\nrecord_rate_hz = 7\n", "output.record_rate_hz"),
    ];
    for (text, key) in cases {
        let e = Scenario::from_toml_str(text).unwrap_err();
        assert_eq!(e.key(), Some(*key), "{text:?} -> {e}");
        assert!(e.to_string().starts_with(key), "{e}");
    }
    // A physics rate that is a multiple is fine; so is a different airframe with ideal actuators.
    Scenario::from_toml_str("[plant]\nphysics_rate_hz = 4000\n").unwrap();
    Scenario::from_toml_str("[plant]\nairframe = \"octo-x\"\nideal_actuators = true\n").unwrap();
    // Ground on and a start above it is fine.
    Scenario::from_toml_str(
        "[environment]\nground = true\n[trajectory]\nstart_ned_m = [0, 0, -1]\nend_ned_m = [1, 1, -4]\n",
    )
    .unwrap();
}

#[test]
fn defaults_round_trip() {
    let d = Scenario::default();
    d.validate().unwrap();
    assert_eq!(Scenario::from_toml_str("").unwrap(), d);
    assert_eq!(Scenario::from_toml_str(&d.to_toml_string()).unwrap(), d);
    // Every table on its own, empty, gives the defaults too.
    for table in [
        "vehicle",
        "plant",
        "environment",
        "controller",
        "estimator",
        "trajectory",
        "output",
    ] {
        assert_eq!(Scenario::from_toml_str(&format!("[{table}]\n")).unwrap(), d);
    }
    assert_eq!(d.duration_s, 25.0);
    assert_eq!(d.vehicle.airframe, "quad-x");
    assert_eq!(d.vehicle.mass_kg, 1.5);
    assert_eq!(d.vehicle.inertia_kgm2, [1.2416, 1.2416, 2.4832]);
    assert_eq!(d.plant.physics_rate_hz, 1000);
    assert!(!d.plant.ideal_actuators);
    assert_eq!(d.plant.motor_time_constant_s, 0.0);
    assert_eq!(d.plant.initial_attitude_error_axis, [1.0, 0.0, 0.0]);
    assert!(!d.environment.ground);
    assert_eq!(d.environment.ceiling_ned_m, None);
    assert_eq!(d.controller.rate_hz, 1000);
    assert_eq!(d.controller.kp, [100.0, 100.0, 200.0]);
    assert_eq!(d.controller.kv, [1.0, 1.0, 20.0]);
    assert_eq!(d.controller.kr, [100.0, 100.0, 100.0]);
    assert_eq!(d.controller.kw, [10.0, 10.0, 10.0]);
    assert_eq!(d.estimator.order, 1);
    assert_eq!(d.estimator.pole, 50.0);
    assert!(!d.estimator.compensate);
    assert_eq!(d.trajectory.start_ned_m, [0.0, 0.0, 1.0]);
    assert_eq!(d.trajectory.end_ned_m, [1.0, 1.0, 4.0]);
    assert_eq!(d.trajectory.end_yaw_deg, 20.0);
    assert_eq!(d.trajectory.duration_s, 20.0);

    // A scenario with every optional set round-trips as well.
    let mut full = Scenario::from_toml_str(DESIGN_EXAMPLE).unwrap();
    full.name = Some("full".into());
    full.plant.airframe = Some("quad-x".into());
    full.plant.inertia_kgm2 = Some([0.03, 0.03, 0.05]);
    full.controller.kind = ControllerKind::Passivity;
    full.trajectory.kind = TrajectoryKind::Hover;
    full.trajectory.time_law = TimeLaw::Septic;
    assert_eq!(
        Scenario::from_toml_str(&full.to_toml_string()).unwrap(),
        full
    );
}

#[test]
fn shipped_scenarios_load() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let mut stack = vec![dir];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                // scenarios/batch holds campaign specs (docs/batch.md), checked by the batch tests.
                if !p.ends_with("batch") {
                    stack.push(p);
                }
            } else if p.extension().is_some_and(|x| x == "toml") {
                let s = Scenario::from_file(&p).unwrap_or_else(|e| panic!("{e}"));
                assert_eq!(
                    Scenario::from_toml_str(&s.to_toml_string())
                        .map(|mut r| {
                            r.base_dir = s.base_dir.clone();
                            r
                        })
                        .ok(),
                    Some(s)
                );
            }
        }
    }
}

#[test]
fn enums_parse() {
    let s =
        Scenario::from_toml_str("[trajectory]\ntime_law = \"septic\"\nkind = \"hover\"\n").unwrap();
    assert_eq!(s.trajectory.time_law, TimeLaw::Septic);
    assert_eq!(s.trajectory.kind, TrajectoryKind::Hover);
    for (text, kind) in [
        ("geometric", ControllerKind::Geometric),
        ("hierarchical", ControllerKind::Hierarchical),
        ("passivity", ControllerKind::Passivity),
    ] {
        let s = Scenario::from_toml_str(&format!("[controller]\nkind = \"{text}\"\n")).unwrap();
        assert_eq!(s.controller.kind, kind);
    }
    assert!(Scenario::from_toml_str("[trajectory]\ntime_law = \"cubic\"\n").is_err());
}

#[test]
fn file_errors_carry_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, "[plant]\nmass_kg = -1\n").unwrap();
    let msg = Scenario::from_file(&path).unwrap_err().to_string();
    assert!(msg.starts_with(&path.display().to_string()), "{msg}");
    assert!(msg.ends_with("plant.mass_kg must be > 0, got -1"), "{msg}");

    std::fs::write(&path, "[plant]\nmass = 1\n").unwrap();
    let msg = Scenario::from_file(&path).unwrap_err().to_string();
    assert!(msg.starts_with(&path.display().to_string()), "{msg}");
    assert!(msg.contains("mass") && msg.contains("line 2"), "{msg}");

    let missing = dir.path().join("missing.toml");
    let e = Scenario::from_file(&missing).unwrap_err();
    assert!(matches!(e.kind, ScenarioErrorKind::Read(_)));
    assert!(e.to_string().contains("missing.toml"));

    // name defaults to the file stem.
    let ok = dir.path().join("seed_hover.toml");
    std::fs::write(&ok, "duration_s = 3\n").unwrap();
    assert_eq!(
        Scenario::from_file(&ok).unwrap().name.as_deref(),
        Some("seed_hover")
    );
}

const CUSTOM_QUAD: &str = r#"
name = "custom-quad"
omega_max_rad_s = 1000.0
[[rotor]]
position_frd_m = [0.13, 0.22, 0.0]
spin = 1
c_t = 5.84e-6
c_q = 3.504e-7
radius_m = 0.12
[[rotor]]
position_frd_m = [-0.13, -0.22, 0.0]
spin = 1
c_t = 5.84e-6
c_q = 3.504e-7
[[rotor]]
position_frd_m = [0.13, -0.22, 0.0]
spin = -1
c_t = 5.84e-6
c_q = 3.504e-7
[[rotor]]
position_frd_m = [-0.13, 0.22, 0.0]
spin = -1
c_t = 5.84e-6
c_q = 3.504e-7
"#;

#[test]
fn airframe_files_resolve_relative_to_the_scenario() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("frames")).unwrap();
    std::fs::write(dir.path().join("frames/quad.toml"), CUSTOM_QUAD).unwrap();
    let scen = dir.path().join("s.toml");
    std::fs::write(&scen, "[vehicle]\nairframe = \"frames/quad.toml\"\n").unwrap();
    let s = Scenario::from_file(&scen).unwrap();
    let a = s.vehicle_airframe().unwrap();
    assert_eq!(a.rotor_count(), 4);
    assert_eq!(a.omega_max_rad_s, 1000.0);
    let g_file = a.effectiveness();
    let g_preset = firmware::airframe::Airframe::quad_x().effectiveness();
    assert!(
        (g_file - g_preset).abs().max() < 1e-15,
        "{g_file} vs {g_preset}"
    );
    let (name, _) =
        load_airframe(dir.path().join("frames/quad.toml").to_str().unwrap(), None).unwrap();
    assert_eq!(name, "custom-quad");
}

#[test]
fn bad_airframe_files_name_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let frame = dir.path().join("bad.toml");
    let scen = dir.path().join("s.toml");
    std::fs::write(&scen, "[vehicle]\nairframe = \"bad.toml\"\n").unwrap();

    std::fs::write(&frame, CUSTOM_QUAD.replacen("spin = -1", "spin = 2", 1)).unwrap();
    let msg = Scenario::from_file(&scen).unwrap_err().to_string();
    assert!(
        msg.contains("vehicle.airframe") && msg.contains("rotor[2].spin"),
        "{msg}"
    );

    std::fs::write(&frame, CUSTOM_QUAD.replacen("c_t = 5.84e-6", "c_t = -1", 1)).unwrap();
    let msg = Scenario::from_file(&scen).unwrap_err().to_string();
    assert!(msg.contains("rotor[0].c_t must be > 0, got -1"), "{msg}");

    std::fs::write(
        &frame,
        CUSTOM_QUAD.replacen("spin = 1\n", "spin = 1\nspinn = 1\n", 1),
    )
    .unwrap();
    let msg = Scenario::from_file(&scen).unwrap_err().to_string();
    assert!(msg.contains("spinn") && msg.contains("line"), "{msg}");

    // All rotors on one line through the centre: rank < 4.
    let collinear = CUSTOM_QUAD
        .replace("0.22, 0.0]", "0.0, 0.0]")
        .replace("-0.22, 0.0]", "0.0, 0.0]");
    std::fs::write(&frame, collinear).unwrap();
    let msg = Scenario::from_file(&scen).unwrap_err().to_string();
    assert!(msg.contains("rank"), "{msg}");

    std::fs::remove_file(&frame).unwrap();
    let msg = Scenario::from_file(&scen).unwrap_err().to_string();
    assert!(
        msg.contains("vehicle.airframe") && msg.contains("neither a preset"),
        "{msg}"
    );
}

/// Every shipped campaign spec (`scenarios/batch`, docs/batch.md) loads: its base scenario and
/// every key it sets, disperses or grids pass the scenario schema.
#[test]
fn shipped_campaigns_load() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios/batch");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).expect("scenarios/batch").flatten() {
        let p = e.path();
        if p.extension().is_some_and(|x| x == "toml") {
            sitl::headless::batch::sample::Campaign::load(&p)
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            n += 1;
        }
    }
    assert!(n >= 1, "no campaign spec in {}", dir.display());
}
