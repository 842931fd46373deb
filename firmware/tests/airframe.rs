//! Airframe geometry: effectiveness matrices against hand-written ones (seed eq. 12, PX4 quad-X,
//! quad-+ and hexa-X), rank of every preset, and refusal of bad descriptions.

use firmware::airframe::{Airframe, AirframeError, Effectiveness, Rotor, MAX_ROTORS, PRESET_NAMES};
use firmware::Real;

/// Relative tolerance for matrices built with sin/cos: rounding only.
const TOL: Real = 1e3 * Real::EPSILON;

/// Iris-like rotor of the presets (docs: c_T = 5.84e-6 N/(rad/s)^2, c_Q/c_T = 0.06 m).
const C_T: Real = 5.84e-6;
const C_Q: Real = 0.06 * 5.84e-6;

/// Compare `g` with the hand-written `cols` (one [u_T, tau_x, tau_y, tau_z] column per rotor);
/// each row is compared relative to its largest hand-written entry; unused columns must be 0.
fn assert_effectiveness(g: &Effectiveness, cols: &[[Real; 4]]) {
    for k in 0..4 {
        let scale = cols.iter().map(|c| c[k].abs()).fold(0.0, Real::max);
        for j in 0..MAX_ROTORS {
            let want = cols.get(j).map_or(0.0, |c| c[k]);
            let got = g[(k, j)];
            assert!(
                (got - want).abs() <= TOL * scale,
                "G[{k}][{j}] = {got:e}, want {want:e}\nG = {g:e}"
            );
        }
    }
}

#[test]
fn octo_x_matches_seed_equation_12() {
    let (l, c_t, c_q): (Real, Real, Real) = (0.3, 1e-5, 2e-7);
    let h = core::f64::consts::SQRT_2 as Real / 2.0;
    let (a, b) = (l * c_t, h * l * c_t);
    // Seed eq. (12), written out column by column (rotor 1..8).
    let rows: [[Real; 8]; 4] = [
        [c_t, c_t, c_t, c_t, c_t, c_t, c_t, c_t],
        [0.0, b, a, b, 0.0, -b, -a, -b],
        [a, b, 0.0, -b, -a, -b, 0.0, b],
        [-c_q, c_q, -c_q, c_q, -c_q, c_q, -c_q, c_q],
    ];
    let cols: Vec<[Real; 4]> = (0..8)
        .map(|j| [rows[0][j], rows[1][j], rows[2][j], rows[3][j]])
        .collect();
    let af = Airframe::octo_x(l, c_t, c_q).expect("valid octo-x");
    assert_eq!(af.rotor_count(), 8);
    assert_effectiveness(&af.effectiveness(), &cols);
}

#[test]
fn quad_x_matches_px4_geometry() {
    // PX4 4001 quad-X (CA_ROTORn_PX/PY/KM): 1 front-right CCW, 2 rear-left CCW,
    // 3 front-left CW, 4 rear-right CW; Iris hubs at (+-0.13, +-0.22) m.
    // Column = [c_T, -y c_T, x c_T, spin c_Q].
    let (x, y) = (0.13, 0.22);
    let cols = [
        [C_T, -y * C_T, x * C_T, C_Q],
        [C_T, y * C_T, -x * C_T, C_Q],
        [C_T, y * C_T, x * C_T, -C_Q],
        [C_T, -y * C_T, -x * C_T, -C_Q],
    ];
    assert_effectiveness(&Airframe::quad_x().effectiveness(), &cols);
    assert_eq!(Airframe::preset("quad-x"), Some(Airframe::quad_x()));
}

#[test]
fn quad_plus_matches_px4_geometry() {
    // PX4 quad-+: 1 right CCW, 2 left CCW, 3 front CW, 4 rear CW; arm 0.25 m.
    let l = 0.25 * C_T;
    let cols = [
        [C_T, -l, 0.0, C_Q],
        [C_T, l, 0.0, C_Q],
        [C_T, 0.0, l, -C_Q],
        [C_T, 0.0, -l, -C_Q],
    ];
    assert_effectiveness(&Airframe::quad_plus().effectiveness(), &cols);
}

#[test]
fn hexa_x_matches_px4_geometry() {
    // PX4 hexa-X (mixer geometry hex_x.toml, airframe 6001): positions in arm lengths
    // 1 (0, 1) CW, 2 (0, -1) CCW, 3 (c, -1/2) CW, 4 (-c, 1/2) CCW, 5 (c, 1/2) CCW, 6 (-c, -1/2) CW,
    // c = sqrt(3)/2; arm 0.25 m here.
    let l = 0.25 * C_T;
    let c = 3.0_f64.sqrt() as Real / 2.0;
    let cols = [
        [C_T, -l, 0.0, -C_Q],
        [C_T, l, 0.0, C_Q],
        [C_T, 0.5 * l, c * l, -C_Q],
        [C_T, -0.5 * l, -c * l, C_Q],
        [C_T, -0.5 * l, c * l, C_Q],
        [C_T, 0.5 * l, -c * l, -C_Q],
    ];
    assert_effectiveness(&Airframe::hexa_x().effectiveness(), &cols);
}

#[test]
fn every_preset_has_rank_4_and_balanced_yaw() {
    for name in PRESET_NAMES {
        let af = Airframe::preset(name).unwrap_or_else(|| panic!("preset {name} missing"));
        assert_eq!(af.rank(), 4, "{name}");
        // Equal numbers of CW and CCW rotors, hub centroid at the centre of mass.
        let spin: i32 = af.rotors().iter().map(|r| i32::from(r.spin)).sum();
        assert_eq!(spin, 0, "{name}");
        for axis in 0..2 {
            let c: Real = af.rotors().iter().map(|r| r.position_frd_m[axis]).sum();
            assert!(c.abs() <= TOL, "{name}: centroid axis {axis} = {c}");
        }
    }
    assert_eq!(Airframe::preset("tri-y"), None);
}

fn quad_rotors() -> Vec<Rotor> {
    Airframe::quad_x().rotors().to_vec()
}

fn build(rotors: &[Rotor]) -> Result<Airframe, AirframeError> {
    Airframe::new(rotors, 0.0, 1000.0)
}

#[test]
fn new_accepts_a_valid_description() {
    let af = Airframe::new(&quad_rotors(), 100.0, 1000.0).expect("valid quad");
    assert_eq!(af.rotor_count(), 4);
    assert_eq!(af.omega_min_rad_s, 100.0);
    assert_eq!(af.rotors(), &quad_rotors()[..]);
}

#[test]
fn new_rejects_bad_rotors() {
    type Spoil = fn(&mut Rotor);
    let cases: [(&str, Spoil); 8] = [
        ("c_t = 0", |r| r.c_t = 0.0),
        ("c_t < 0", |r| r.c_t = -1e-6),
        ("c_t NaN", |r| r.c_t = Real::NAN),
        ("c_q < 0", |r| r.c_q = -1e-7),
        ("x NaN", |r| r.position_frd_m[0] = Real::NAN),
        ("y infinite", |r| r.position_frd_m[1] = Real::INFINITY),
        ("spin 0", |r| r.spin = 0),
        ("radius 0", |r| r.radius_m = 0.0),
    ];
    for (what, spoil) in cases {
        for i in 0..4 {
            let mut r = quad_rotors();
            spoil(&mut r[i]);
            assert_eq!(
                build(&r),
                Err(AirframeError::BadRotor(i)),
                "{what} on rotor {i}"
            );
        }
    }
    let mut r = quad_rotors();
    r[2].spin = 2;
    assert_eq!(build(&r), Err(AirframeError::BadRotor(2)));
}

#[test]
fn new_rejects_bad_rotor_counts() {
    let r = quad_rotors();
    assert_eq!(build(&r[..3]), Err(AirframeError::RotorCount));
    assert_eq!(build(&[]), Err(AirframeError::RotorCount));
    let many: Vec<Rotor> = r.iter().cycle().take(MAX_ROTORS + 1).copied().collect();
    assert_eq!(build(&many), Err(AirframeError::RotorCount));
    assert!(build(&many[..MAX_ROTORS]).is_ok());
}

#[test]
fn new_rejects_bad_speed_limits() {
    let r = quad_rotors();
    for (lo, hi) in [
        (500.0, 500.0),
        (600.0, 500.0),
        (-1.0, 500.0),
        (Real::NAN, 500.0),
        (0.0, Real::NAN),
        (0.0, Real::INFINITY),
    ] {
        assert_eq!(
            Airframe::new(&r, lo, hi),
            Err(AirframeError::SpeedLimits),
            "w in [{lo}, {hi}]"
        );
    }
}

#[test]
fn new_rejects_rank_deficient_geometry() {
    let rotor = |x: Real, y: Real, spin: i8| Rotor {
        position_frd_m: [x, y, 0.0],
        spin,
        c_t: C_T,
        c_q: C_Q,
        radius_m: 0.12,
    };
    // All hubs on the body x axis: no roll torque.
    let on_x = [
        rotor(0.3, 0.0, 1),
        rotor(0.1, 0.0, -1),
        rotor(-0.1, 0.0, 1),
        rotor(-0.3, 0.0, -1),
    ];
    assert_eq!(build(&on_x), Err(AirframeError::RankDeficient));
    // All hubs on a diagonal line: roll and pitch torques are proportional.
    let diag = [
        rotor(0.2, 0.2, 1),
        rotor(0.1, 0.1, -1),
        rotor(-0.1, -0.1, 1),
        rotor(-0.3, -0.3, -1),
    ];
    assert_eq!(build(&diag), Err(AirframeError::RankDeficient));
    // No drag torque at all: no yaw.
    let mut no_yaw = quad_rotors();
    for r in no_yaw.iter_mut() {
        r.c_q = 0.0;
    }
    assert_eq!(build(&no_yaw), Err(AirframeError::RankDeficient));
    // All rotors spinning the same way: yaw torque proportional to thrust.
    let mut same_spin = quad_rotors();
    for r in same_spin.iter_mut() {
        r.spin = 1;
    }
    assert_eq!(build(&same_spin), Err(AirframeError::RankDeficient));
}

#[test]
fn max_thrust_is_all_rotors_at_w_max() {
    let af = Airframe::hexa_x();
    let w = af.omega_max_rad_s;
    let want = 6.0 * C_T * w * w;
    assert!((af.max_thrust_n() - want).abs() <= TOL * want);
}
