//! Bad input to the core gives a defined refusal or a safe output, never a panic (issue 14): a NaN
//! state estimate, a NaN setpoint, a zero mass. Runs against both cores (the f32 one through
//! `firmware/f32/tests/shared.rs`).
//!
//! "Safe output" here: every rotor command finite and within [0, w_max] of the airframe.

use firmware::commander::{LocalSetpoint, OffboardSetpoint, Refusal, Request};
use firmware::control::estimator::EstimatorError;
use firmware::control::{ControlStack, ControllerKind, ControllerParams, EstimatorConfig};
use firmware::state::VehicleState;
use firmware::trajectory::FlatOutput;
use firmware::vehicle::{Vehicle, VehicleModel, VehicleOutput};
use firmware::{Mat3, Real, Vec3};

mod common;
use common::flight::{params, quad_model, Flight};

fn assert_safe(out: &VehicleOutput, model: &VehicleModel, what: &str) {
    let w_max = model.airframe.omega_max_rad_s;
    for (i, w) in out.omega_cmd_rad_s.iter().enumerate() {
        assert!(
            w.is_finite() && *w >= 0.0 && *w <= w_max,
            "{what}: rotor {i} command {w}"
        );
    }
}

fn hovering() -> Flight {
    let mut f = Flight::new(quad_model(), params(&[]));
    f.takeoff(1.0);
    f
}

#[test]
fn nan_state_gives_safe_rotor_commands() {
    let mut f = hovering();
    let model = *f.v.model();
    let sensors = f.sensors();
    let good = f.s;
    let nan = Vec3::repeat(Real::NAN);
    let bad_states = [
        VehicleState {
            pos_ned_m: nan,
            ..good
        },
        VehicleState {
            vel_ned_m_s: nan,
            ..good
        },
        VehicleState {
            rot_frd_to_ned: Mat3::repeat(Real::NAN),
            ..good
        },
        VehicleState {
            rate_frd_rad_s: Vec3::repeat(Real::INFINITY),
            ..good
        },
    ];
    for (k, s) in bad_states.iter().enumerate() {
        f.t += 1e-3;
        let out = f.v.step(f.t, s, &sensors);
        assert_safe(&out, &model, &format!("bad state {k}"));
    }
    // The next good state is flown again: safe commands, and no NaN kept inside the core.
    f.t += 1e-3;
    let out = f.v.step(f.t, &good, &sensors);
    assert_safe(&out, &model, "good state after");
    assert!(out.commanded.thrust_n.is_finite());
}

#[test]
fn nan_setpoint_is_refused_and_changes_nothing() {
    let mut f = hovering();
    let before = f.v.commander().mode();
    for sp in [
        LocalSetpoint {
            pos_ned_m: Some(Vec3::new(Real::NAN, 0.0, -2.0)),
            ..Default::default()
        },
        LocalSetpoint {
            vel_ned_m_s: Some(Vec3::new(0.0, Real::INFINITY, 0.0)),
            ..Default::default()
        },
        LocalSetpoint {
            pos_ned_m: Some(Vec3::new(0.0, 0.0, -2.0)),
            yaw_rad: Some(Real::NAN),
            ..Default::default()
        },
    ] {
        assert_eq!(
            f.v.set_offboard_setpoint(f.t, OffboardSetpoint::Local(sp)),
            Err(Refusal::InvalidSetpoint)
        );
    }
    assert_eq!(f.v.commander().mode(), before);
    let model = *f.v.model();
    f.run(0.5);
    assert_safe(f.last.as_ref().expect("stepped"), &model, "after refusals");
    assert!(
        (f.alt_m() - 2.5).abs() < 0.2,
        "still holding at {} m",
        f.alt_m()
    );
}

#[test]
fn zero_mass_is_refused_or_safe() {
    // The estimator refuses a zero nominal mass with a typed error.
    let p = ControllerParams {
        mass_kg: 0.0,
        inertia_frd_kgm2: Mat3::from_diagonal(&Vec3::new(0.03, 0.03, 0.05)),
        kp: Vec3::repeat(6.0),
        kv: Vec3::repeat(5.0),
        kr: Vec3::repeat(2.9),
        kw: Vec3::repeat(0.5),
        max_tilt_rad: Some(0.7),
    };
    let est = Some(EstimatorConfig {
        order: 1,
        pole_rad_s: 10.0,
        compensate: false,
    });
    let r = ControlStack::<8>::new(ControllerKind::Geometric, p, est, 1e-3);
    assert_eq!(r.err(), Some(EstimatorError::Mass));
    // A vehicle whose model says 0 kg: it may refuse to arm, and whatever it commands is safe.
    let model = VehicleModel {
        mass_kg: 0.0,
        ..quad_model()
    };
    let mut f = Flight::new(model, params(&[]));
    f.run(0.5);
    let _ = f.request(Request::Arm { force: false });
    let _ = f.request(Request::Takeoff {
        altitude_above_home_m: None,
    });
    for _ in 0..200 {
        f.step();
        assert_safe(f.last.as_ref().expect("stepped"), &model, "zero mass");
    }
    // The geometric controller alone with zero mass: a finite (or refused) wrench, no panic.
    let mut stack = ControlStack::<8>::without_estimator(ControllerKind::Geometric, p);
    let state = VehicleState::at_rest(Vec3::new(0.0, 0.0, -1.0));
    let reference = FlatOutput::hover(Vec3::new(0.0, 0.0, -2.0), 0.0);
    if let Ok(out) = stack.step(&state, &reference) {
        assert!(out.wrench.thrust_n.is_finite(), "{:?}", out.wrench);
    }
    let _ = Vehicle::new(model, params(&[]));
}
