//! Unit tests of the control stack.

use super::*;
use crate::so3::rot_from_euler_zyx;

fn params() -> ControllerParams {
    ControllerParams {
        mass_kg: 1.5,
        inertia_frd_kgm2: Mat3::from_diagonal(&Vec3::new(0.03, 0.03, 0.05)),
        kp: Vec3::new(6.0, 6.0, 9.0),
        kv: Vec3::new(5.4, 5.4, 6.6),
        kr: Vec3::new(2.9, 2.9, 0.88),
        kw: Vec3::new(0.52, 0.52, 0.40),
        max_tilt_rad: Some(0.7),
    }
}

fn displaced() -> VehicleState {
    let mut s = VehicleState::at_rest(Vec3::new(0.3, -0.2, -1.0));
    s.rot_frd_to_ned = rot_from_euler_zyx(0.1, -0.05, 0.4);
    s.rate_frd_rad_s = Vec3::new(0.2, -0.1, 0.05);
    s
}

/// Without estimator the geometric stack is the geometric controller, bit for bit.
#[test]
fn geometric_stack_without_estimator_is_the_controller() {
    let mut stack: ControlStack =
        ControlStack::without_estimator(ControllerKind::Geometric, params());
    let state = displaced();
    let reference = FlatOutput::hover(Vec3::new(0.0, 0.0, -2.0), 0.0);
    let out = stack.step(&state, &reference).unwrap();
    let direct = GeometricController::new(params().geometric()).update(
        &state,
        &reference,
        &Vec3::zeros(),
        &Vec3::zeros(),
    );
    assert_eq!(out.wrench, direct.wrench);
    assert_eq!(out.att_err, direct.att_err);
    assert_eq!(out.estimate, None);
    assert_eq!(stack.estimated_mass_kg(), None);
}

#[test]
fn set_params_keeps_the_kind() {
    let mut stack: ControlStack<1> =
        ControlStack::without_estimator(ControllerKind::Passivity, params());
    let mut p = params();
    p.kp *= 2.0;
    stack.set_params(p);
    assert_eq!(stack.controller.kind(), ControllerKind::Passivity);
    assert_eq!(stack.params().kp, p.kp);
}

#[test]
fn estimator_order_above_capacity_is_refused() {
    let est = EstimatorConfig {
        order: 3,
        pole_rad_s: 50.0,
        compensate: true,
    };
    let r = ControlStack::<2>::new(ControllerKind::Geometric, params(), Some(est), 1e-3);
    assert!(matches!(r, Err(EstimatorError::Order { order: 3, max: 2 })));
    let ok = ControlStack::<3>::new(ControllerKind::Hierarchical, params(), Some(est), 1e-3);
    assert!(ok.is_ok_and(|s| s.has_estimator()));
}

/// At the RPY singularity (pitch 90 deg) the RPY controllers fail; `control_or_geometric` flies
/// the geometric controller for that step instead of a zero wrench.
#[test]
fn rpy_singularity_falls_back_to_geometric() {
    let mut state = VehicleState::at_rest(Vec3::new(0.0, 0.0, -2.0));
    state.rot_frd_to_ned = rot_from_euler_zyx(0.0, crate::so3::PI / 2.0, 0.0);
    let reference = FlatOutput::hover(Vec3::new(0.0, 0.0, -2.0), 0.0);
    for kind in [ControllerKind::Hierarchical, ControllerKind::Passivity] {
        let mut stack: ControlStack<1> = ControlStack::without_estimator(kind, params());
        assert!(stack.control(&state, &reference).is_err(), "{kind:?}");
        let (out, fallback) = stack.control_or_geometric(&state, &reference);
        assert!(fallback);
        let direct = GeometricController::new(params().geometric()).update(
            &state,
            &reference,
            &Vec3::zeros(),
            &Vec3::zeros(),
        );
        assert_eq!(out.wrench, direct.wrench);
        assert!(out.wrench.torque_frd_nm.norm() > 0.0, "it steers back");
        // Away from the singularity the selected controller flies.
        let level = VehicleState::at_rest(Vec3::new(0.0, 0.0, -2.0));
        assert!(!stack.control_or_geometric(&level, &reference).1);
    }
}
