//! The estimator in the flight vehicle's loop, closed-loop (tests/common/flight.rs): convergence
//! to a constant force and the mass, compensation of the steady error, live order/pole change
//! without a jump, OCT_CTRL only on the ground, refused parameter values.

use firmware::commander::FlightMode;
use firmware::params::{ParamError, ParamId, ParamType};
use firmware::{Real, Vec3, GRAVITY_M_S2};

mod common;
use common::flight::{params, quad_model, Flight};

/// Hover with +0.3 kg and a 0.6 N / -0.4 N horizontal push; mean position error over the last
/// `window_s` of `hold_s`.
fn disturbed_hover(comp: bool, hold_s: Real, window_s: Real) -> (Flight, Vec3) {
    disturbed_hover_with(comp, hold_s, window_s, true, 0.0)
}

fn disturbed_hover_esc(comp: bool, hold_s: Real, window_s: Real, esc: bool) -> (Flight, Vec3) {
    disturbed_hover_with(comp, hold_s, window_s, esc, 0.0)
}

fn disturbed_hover_with(
    comp: bool,
    hold_s: Real,
    window_s: Real,
    esc: bool,
    ctrl: Real,
) -> (Flight, Vec3) {
    let p = params(&[
        (ParamId::OctEstEn, 1.0),
        (ParamId::OctEstComp, if comp { 1.0 } else { 0.0 }),
        (ParamId::OctCtrl, ctrl),
    ]);
    let mut f = Flight::new(quad_model(), p);
    f.esc = esc;
    f.takeoff(1.0);
    let goal = f.v.commander().auto_goal_ned_m().unwrap();
    f.mass_kg = 1.8;
    f.force_ned_n = Vec3::new(0.6, -0.4, 0.0);
    f.run(hold_s - window_s);
    let mut sum = Vec3::zeros();
    let n = (window_s / common::flight::DT_S) as usize;
    for _ in 0..n {
        f.step();
        sum += f.s.pos_ned_m - goal;
    }
    (f, sum / n as Real)
}

#[test]
fn estimator_in_flight_converges_to_force_and_mass() {
    let (f, _) = disturbed_hover(false, 12.0, 1.0);
    let est = f.v.wrench_estimate().expect("estimator on");
    let m = f.v.estimated_mass_kg().unwrap();
    println!("estimate {:?}, mass {m}", est.force_ned_n);
    assert!(
        (m - 1.8).abs() / 1.8 < 0.01,
        "estimated mass {m} kg, true 1.8 kg"
    );
    assert!(
        (est.force_ned_n.x - 0.6).abs() < 0.01,
        "f_x {}",
        est.force_ned_n.x
    );
    assert!(
        (est.force_ned_n.y + 0.4).abs() < 0.01,
        "f_y {}",
        est.force_ned_n.y
    );
    assert!(
        (est.force_ned_n.z - 0.3 * GRAVITY_M_S2).abs() < 0.03,
        "f_z {}",
        est.force_ned_n.z
    );
}

/// Without ESC telemetry the estimator takes the commanded rotors' wrench: in steady hover the
/// same, so the mass still comes within 1 %.
#[test]
fn estimator_on_commanded_wrench_without_esc_telemetry() {
    let (f, _) = disturbed_hover_esc(false, 12.0, 1.0, false);
    let m = f.v.estimated_mass_kg().unwrap();
    println!("without ESC telemetry: mass {m}");
    assert!((m - 1.8).abs() / 1.8 < 0.01, "estimated mass {m} kg");
}

#[test]
fn compensation_reduces_the_steady_error() {
    let (_, without) = disturbed_hover(false, 15.0, 3.0);
    let (_, with) = disturbed_hover(true, 15.0, 3.0);
    println!(
        "steady error without {without:?} ({} m), with {with:?} ({} m), ratio {}",
        without.norm(),
        with.norm(),
        without.norm() / with.norm()
    );
    // Without: the PD position loop leaves F / k_p (0.6/6, 0.4/6 m; 0.3 g / 9 m up).
    assert!(without.norm() > 0.3, "{without:?}");
    assert!(
        with.norm() * 100.0 < without.norm(),
        "with {with:?} vs without {without:?}"
    );
}

/// Largest step-to-step change of the commanded thrust (N) and of the estimated force (N) over
/// `duration_s`, and the estimate at the end.
fn max_jumps(f: &mut Flight, duration_s: Real) -> (Real, Real) {
    let (mut dthrust, mut dforce): (Real, Real) = (0.0, 0.0);
    let mut prev = (
        f.last.unwrap().commanded.thrust_n,
        f.v.wrench_estimate().map(|e| e.force_ned_n),
    );
    let n = (duration_s / common::flight::DT_S) as usize;
    for _ in 0..n {
        f.step();
        let now = (
            f.last.unwrap().commanded.thrust_n,
            f.v.wrench_estimate().map(|e| e.force_ned_n),
        );
        dthrust = dthrust.max((now.0 - prev.0).abs());
        if let (Some(a), Some(b)) = (now.1, prev.1) {
            dforce = dforce.max((a - b).norm());
        }
        prev = now;
    }
    (dthrust, dforce)
}

/// The same compensation with the hierarchical and passivity-based controllers (OCT_CTRL 1, 2).
#[test]
fn compensation_with_the_rpy_controllers() {
    for ctrl in [1.0, 2.0] {
        let (_, without) = disturbed_hover_with(false, 15.0, 3.0, true, ctrl);
        let (f, with) = disturbed_hover_with(true, 15.0, 3.0, true, ctrl);
        let m = f.v.estimated_mass_kg().unwrap();
        println!(
            "OCT_CTRL {ctrl}: steady error without {} m, with {} m, mass {m} kg",
            without.norm(),
            with.norm()
        );
        assert!(without.norm() > 0.3, "{without:?}");
        assert!(
            with.norm() * 100.0 < without.norm(),
            "{with:?} vs {without:?}"
        );
        assert!((m - 1.8).abs() / 1.8 < 0.01);
    }
}

/// On the ground the estimate is held at zero (the ground reaction is not flown against).
#[test]
fn estimate_is_zero_on_the_ground() {
    let mut f = Flight::new(quad_model(), params(&[(ParamId::OctEstEn, 1.0)]));
    f.run(1.0);
    assert_eq!(f.v.wrench_estimate().unwrap().force_ned_n, Vec3::zeros());
    f.request(firmware::commander::Request::Arm { force: false })
        .unwrap();
    f.run(1.0);
    assert!(f.v.commander().landed());
    assert_eq!(f.v.wrench_estimate().unwrap().force_ned_n, Vec3::zeros());
    assert_eq!(f.v.estimated_mass_kg(), Some(1.5));
}

/// Changing order and pole in flight restarts the estimator from its estimate: no jump of the
/// estimate nor of the command, and it still converges (to the new disturbance after a change).
#[test]
fn order_and_pole_change_in_flight_without_jump() {
    let (mut f, _) = disturbed_hover(true, 10.0, 0.5);
    // Steady: step-to-step changes are tiny.
    let (steady_thrust, steady_force) = max_jumps(&mut f, 0.5);
    for (id, value) in [
        (ParamId::OctEstOrder, 4.0),
        (ParamId::OctEstPole, 25.0),
        (ParamId::OctEstOrder, 1.0),
        (ParamId::OctEstPole, 5.0),
    ] {
        let def = id.def();
        f.v.set_param(def.name(), value, def.ty).unwrap();
        let (dthrust, dforce) = max_jumps(&mut f, 1.0);
        println!("{} = {value}: max step of thrust {dthrust:e} N, estimate {dforce:e} N (steady {steady_thrust:e}, {steady_force:e})", def.name());
        assert!(dthrust < 1e-3, "{}: thrust stepped {dthrust} N", def.name());
        assert!(dforce < 1e-3, "{}: estimate stepped {dforce} N", def.name());
    }
    let cfg = f.v.control().estimator_config().unwrap();
    assert_eq!((cfg.order, cfg.pole_rad_s), (1, 5.0));
    // Still tracking: a new push is estimated with the new dynamics.
    f.force_ned_n = Vec3::new(-0.5, 0.2, 0.0);
    f.run(4.0);
    let e = f.v.wrench_estimate().unwrap().force_ned_n;
    assert!(
        (e.x + 0.5).abs() < 0.01 && (e.y - 0.2).abs() < 0.01,
        "{e:?}"
    );
}

/// OCT_EST_COMP and OCT_EST_EN switched in flight: the compensation ramps over 1 s, the command
/// never steps.
#[test]
fn compensation_and_estimator_switch_in_flight_without_jump() {
    let (mut f, _) = disturbed_hover(false, 8.0, 0.5);
    assert_eq!(f.v.control().compensation_scale(), 0.0);
    // Switching the compensation at once would step the thrust by about |f_hat| (2.9 N); the ramp
    // spreads it over COMP_RAMP_S, i.e. |f_hat| dt / COMP_RAMP_S per step (2.9 mN at 1 kHz).
    let f_hat = f.v.wrench_estimate().unwrap().force_ned_n.norm();
    let ramp_step = f_hat * common::flight::DT_S / firmware::vehicle::COMP_RAMP_S;
    let bound = 2.0 * ramp_step;
    assert!(bound < f_hat / 100.0);
    f.v.set_param("OCT_EST_COMP", 1.0, ParamType::I32).unwrap();
    let (dthrust, _) = max_jumps(&mut f, 0.5);
    let half = f.v.control().compensation_scale();
    assert!((half - 0.5).abs() < 0.01, "share after 0.5 s: {half}");
    let (d2, _) = max_jumps(&mut f, 5.0);
    assert_eq!(f.v.control().compensation_scale(), 1.0);
    println!("COMP on: max thrust step {dthrust:e}, {d2:e} N");
    assert!(
        dthrust.max(d2) < bound,
        "thrust stepped {} N (bound {bound})",
        dthrust.max(d2)
    );
    // Off with compensation on: ramps out, then the estimator is dropped.
    f.v.set_param("OCT_EST_EN", 0.0, ParamType::I32).unwrap();
    assert!(
        f.v.wrench_estimate().is_some(),
        "kept while the share ramps out"
    );
    let (d3, _) = max_jumps(&mut f, 1.5);
    assert!(d3 < bound, "thrust stepped {d3} N (bound {bound})");
    assert_eq!(f.v.wrench_estimate(), None);
    assert_eq!(f.v.estimated_mass_kg(), None);
}

#[test]
fn controller_switch_only_on_the_ground() {
    let mut f = Flight::new(quad_model(), params(&[]));
    // Disarmed on the ground: accepted.
    assert_eq!(f.v.set_param("OCT_CTRL", 1.0, ParamType::I32), Ok(1.0));
    assert_eq!(f.v.set_param("OCT_CTRL", 0.0, ParamType::I32), Ok(0.0));
    f.takeoff(1.0);
    let before = *f.v.params();
    for v in [1.0, 2.0] {
        let e = f.v.set_param("OCT_CTRL", v, ParamType::I32).unwrap_err();
        assert_eq!(e, ParamError::RefusedInFlight);
        assert!(e.to_string().contains("only on the ground"), "{e}");
        assert_eq!(*f.v.params(), before);
    }
    // The same value again is no switch: accepted.
    assert_eq!(f.v.set_param("OCT_CTRL", 0.0, ParamType::I32), Ok(0.0));
    // Land, then switch while landed and armed... and fly the passivity controller.
    f.request(firmware::commander::Request::Land).unwrap();
    f.run_until(20.0, |f| f.v.commander().landed())
        .expect("lands");
    assert_eq!(f.v.set_param("OCT_CTRL", 2.0, ParamType::I32), Ok(2.0));
    f.run_until(10.0, |f| !f.v.commander().armed())
        .expect("auto-disarms");
    f.takeoff(3.0);
    assert_eq!(f.v.commander().mode(), FlightMode::Hold);
    let goal = f.v.commander().auto_goal_ned_m().unwrap();
    assert!(
        (f.s.pos_ned_m - goal).norm() < 0.05,
        "passivity holds: {:?}",
        f.s.pos_ned_m - goal
    );
}

#[test]
fn bad_estimator_values_are_refused_without_change() {
    let (mut f, _) = disturbed_hover(true, 3.0, 0.5);
    let before = *f.v.params();
    let cfg = f.v.control().estimator_config();
    let cases: [(&str, Real, ParamType, ParamError); 9] = [
        ("OCT_EST_ORDER", 0.0, ParamType::I32, ParamError::OutOfRange),
        ("OCT_EST_ORDER", 9.0, ParamType::I32, ParamError::OutOfRange),
        ("OCT_EST_ORDER", 2.5, ParamType::I32, ParamError::NotInteger),
        (
            "OCT_EST_POLE",
            Real::NAN,
            ParamType::F32,
            ParamError::NotFinite,
        ),
        ("OCT_EST_POLE", 0.0, ParamType::F32, ParamError::OutOfRange),
        ("OCT_EST_POLE", -3.0, ParamType::F32, ParamError::OutOfRange),
        ("OCT_EST_POLE", 1e9, ParamType::F32, ParamError::OutOfRange),
        ("OCT_EST_EN", 2.0, ParamType::I32, ParamError::OutOfRange),
        ("OCT_CTRL", Real::NAN, ParamType::I32, ParamError::NotFinite),
    ];
    for (name, value, ty, err) in cases {
        assert_eq!(f.v.set_param(name, value, ty), Err(err), "{name} {value}");
        assert_eq!(*f.v.params(), before, "{name}");
        assert_eq!(f.v.control().estimator_config(), cfg, "{name}");
        f.step();
    }
}
