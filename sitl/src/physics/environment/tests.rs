//! Unit tests of the environment: gain formulas, clamps, coverage, support and ceiling queries.

use super::*;

const RHO: f64 = 0.12;

#[test]
fn ground_formula_and_clamp() {
    for h_over_r in [0.5, 0.75, 1.0, 2.0, 4.0] {
        let h = h_over_r * RHO;
        let expected = 1.0 / (1.0 - (1.0 / (4.0 * h_over_r)).powi(2));
        assert!((ground_effect_gain(h, RHO) - expected).abs() < 1e-12);
    }
    // Floor at rho/2: 4/3, flat below, continuous at the floor.
    assert!((ground_effect_gain(0.5 * RHO, RHO) - 4.0 / 3.0).abs() < 1e-12);
    assert_eq!(
        ground_effect_gain(0.0, RHO),
        ground_effect_gain(0.5 * RHO, RHO)
    );
    assert_eq!(
        ground_effect_gain(-1.0, RHO),
        ground_effect_gain(0.1 * RHO, RHO)
    );
    // Vanishes beyond two diameters.
    assert!(ground_effect_gain(4.0 * RHO, RHO) - 1.0 < 0.005);
    assert!(ground_effect_gain(100.0, RHO) - 1.0 < 1e-6);
}

#[test]
fn ceiling_formula_defaults_and_cap() {
    let fx = RotorEffects::default();
    assert!((fx.ceiling_gain(0.0, RHO) - 1.5).abs() < 1e-12);
    let d = RHO;
    let expected = 1.0 / (1.0 - (1.0 / 12.0) * (RHO / (d + 0.5 * RHO)).powi(2));
    assert!((fx.ceiling_gain(d, RHO) - expected).abs() < 1e-12);
    assert!(fx.ceiling_gain(4.0 * RHO, RHO) - 1.0 < 0.005);
    // A pole in range is capped.
    assert_eq!(ceiling_effect_gain(0.0, RHO, 1.0, 0.0), MAX_THRUST_GAIN);
    assert_eq!(ceiling_effect_gain(0.01, RHO, 1.0, 0.0), MAX_THRUST_GAIN);
}

#[test]
fn disc_coverage() {
    let b = BoxSurface {
        min_ned_m: Vec3::new(0.0, -10.0, -1.0),
        max_ned_m: Vec3::new(10.0, 10.0, 0.0),
    };
    assert!((b.footprint_coverage(0.0, 0.0, RHO) - 0.5).abs() < 1e-12);
    assert_eq!(b.footprint_coverage(1.0, 0.0, RHO), 1.0);
    assert_eq!(b.footprint_coverage(-1.0, 0.0, RHO), 0.0);
    // Symmetry: a disc shifted by s inside plus one shifted by s outside sum to 1.
    let s = 0.3 * RHO;
    let sum = b.footprint_coverage(s, 0.0, RHO) + b.footprint_coverage(-s, 0.0, RHO);
    assert!((sum - 1.0).abs() < 1e-12);
}

#[test]
fn partial_box_blends_with_ground() {
    let table = BoxSurface {
        min_ned_m: Vec3::new(0.0, -1.0, -0.8),
        max_ned_m: Vec3::new(1.0, 1.0, 0.0),
    };
    let env = Environment {
        ground: true,
        boxes: vec![table],
        ..Environment::default()
    };
    let h = RHO; // above the table top
    let p_over = Vec3::new(0.5, 0.0, -0.8 - h);
    let k_table = ground_effect_gain(h, RHO);
    assert!((env.rotor_gain(&p_over, RHO) - k_table).abs() < 1e-12);
    let p_edge = Vec3::new(0.0, 0.0, -0.8 - h);
    let k_ground = ground_effect_gain(0.8 + h, RHO);
    let expected = 0.5 * k_table + 0.5 * k_ground;
    assert!((env.rotor_gain(&p_edge, RHO) - expected).abs() < 1e-12);
    // Beside the table, below the level of its top: only the ground.
    let p_off = Vec3::new(-1.0, 0.0, -0.3);
    assert!((env.rotor_gain(&p_off, RHO) - ground_effect_gain(0.3, RHO)).abs() < 1e-12);
}

#[test]
fn box_bottom_is_a_ceiling_only_below_it() {
    let beam = BoxSurface {
        min_ned_m: Vec3::new(-5.0, -0.1, -3.0),
        max_ned_m: Vec3::new(5.0, 0.1, -2.5),
    };
    let env = Environment {
        boxes: vec![beam],
        ..Environment::default()
    };
    let fx = RotorEffects::default();
    // 2 cm below the beam, centred: covered fraction of a 0.12 m disc by a 0.2 m beam.
    let p = Vec3::new(0.0, 0.0, -2.48);
    let f = beam.footprint_coverage(0.0, 0.0, RHO);
    assert!(f > 0.5 && f < 1.0, "{f}");
    let expected = f * fx.ceiling_gain(0.02, RHO) + (1.0 - f);
    assert!((env.rotor_gain(&p, RHO) - expected).abs() < 1e-12);
    // Above the beam its top acts as ground instead.
    let q = Vec3::new(0.0, 0.0, -3.1);
    let expected = f * ground_effect_gain(0.1, RHO) + (1.0 - f);
    assert!((env.rotor_gain(&q, RHO) - expected).abs() < 1e-12);
    // Disabled effects: 1.
    let mut off = env.clone();
    off.rotor_effects.enabled = false;
    assert_eq!(off.rotor_gain(&p, RHO), 1.0);
}

#[test]
fn support_surfaces() {
    let table = BoxSurface {
        min_ned_m: Vec3::new(0.0, 0.0, -0.8),
        max_ned_m: Vec3::new(1.0, 1.0, 0.0),
    };
    let env = Environment {
        ground: true,
        boxes: vec![table],
        ..Environment::default()
    };
    assert_eq!(env.support_below(0.5, 0.5, -1.0, 1e-3), Some(-0.8));
    // Beside or under the table top: the ground.
    assert_eq!(env.support_below(-0.5, 0.5, -1.0, 1e-3), Some(0.0));
    assert_eq!(env.support_below(0.5, 0.5, -0.5, 1e-3), Some(0.0));
    assert_eq!(
        Environment::default().support_below(0.0, 0.0, 0.0, 1e-3),
        None
    );
}

#[test]
fn validation() {
    assert!(Environment::default().validate().is_ok());
    assert!(Environment::ground().validate().is_ok());
    let mut e = Environment::ground();
    e.ceiling_ned_m = Some(1.0);
    assert_eq!(e.validate(), Err(EnvironmentError::Ceiling));
    let mut e = Environment::default();
    e.boxes.push(BoxSurface {
        min_ned_m: Vec3::new(0.0, 0.0, 0.0),
        max_ned_m: Vec3::new(1.0, 1.0, 0.0),
    });
    assert_eq!(e.validate(), Err(EnvironmentError::Box(0)));
    let e = Environment {
        friction_coefficient: -0.1,
        ..Environment::default()
    };
    assert_eq!(e.validate(), Err(EnvironmentError::Friction));
    let mut e = Environment::default();
    e.rotor_effects.ceiling_k1 = 0.0;
    assert_eq!(e.validate(), Err(EnvironmentError::CeilingParameters));
    let mut e = Environment::default();
    e.rotor_effects.rotor_radius_m = Some(0.0);
    assert_eq!(e.validate(), Err(EnvironmentError::RotorRadius));
}
