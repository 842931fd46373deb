//! Rotor failures and flight termination in the flight vehicle's loop (tests/common/flight.rs):
//! an octo-X loses rotor 3 and keeps altitude; a quad-X loses a rotor, the detector reports it,
//! then the attitude failure terminates the flight (CBRK_FLIGHTTERM open) or only warns (PX4's
//! default); MAV_CMD_DO_FLIGHTTERMINATION semantics.

use firmware::allocation::Authority;
use firmware::commander::{Event, FlightMode, Refusal, Request};
use firmware::params::ParamId;
use firmware::so3::euler_zyx;
use firmware::{Real, Vec3};

mod common;
use common::flight::{hexa_model, octo_model, params, quad_model, Flight, DT_S};

/// Octo gains: the default quad gains scaled by mass and inertia (same loop frequencies).
fn octo_params() -> Vec<(ParamId, Real)> {
    scaled_gains(2.5, 0.06, 0.11)
}

/// The default quad gains scaled to mass `m` and inertia (`jxy`, `jz`).
fn scaled_gains(m: Real, jxy: Real, jz: Real) -> Vec<(ParamId, Real)> {
    let (m, jxy, jz) = (m / 1.5, jxy / 0.029125, jz / 0.055225);
    vec![
        (ParamId::OctKpXy, 6.0 * m),
        (ParamId::OctKpZ, 9.0 * m),
        (ParamId::OctKvXy, 5.4 * m),
        (ParamId::OctKvZ, 6.6 * m),
        (ParamId::OctKrXy, 2.9 * jxy),
        (ParamId::OctKwXy, 0.52 * jxy),
        (ParamId::OctKrZ, 0.88 * jz),
        (ParamId::OctKwZ, 0.40 * jz),
    ]
}

#[test]
fn octo_with_rotor_3_dead_keeps_altitude() {
    let mut f = Flight::new(octo_model(), params(&octo_params()));
    f.takeoff(2.0);
    let goal = f.v.commander().auto_goal_ned_m().unwrap();
    let t_fail = f.t;
    f.dead = 1 << 2; // rotor 3 (1-based), motor-order index 2
    let mut max_alt_dev: Real = 0.0;
    let mut max_xy: Real = 0.0;
    for _ in 0..(8.0 / DT_S) as usize {
        f.step();
        let d = f.s.pos_ned_m - goal;
        max_alt_dev = max_alt_dev.max(d.z.abs());
        max_xy = max_xy.max(d.xy().norm());
    }
    let (t_det, _) = f
        .event(|e| *e == Event::MotorFailure { rotor: 2 })
        .expect("motor failure reported");
    println!(
        "octo rotor 3 dead: detected after {:.0} ms, max altitude deviation {max_alt_dev:.3} m, max horizontal {max_xy:.3} m",
        (t_det - t_fail) * 1e3
    );
    assert!(
        t_det - t_fail <= 0.1 + 0.03,
        "detected after {} s",
        t_det - t_fail
    );
    assert_eq!(f.v.healthy_rotor_mask(), 0xff & !(1 << 2));
    assert_eq!(f.v.allocator().mask(), 0xff & !(1 << 2));
    assert_eq!(f.v.allocator().authority(), Authority::Full);
    assert!(max_alt_dev < 1.0, "altitude deviation {max_alt_dev} m");
    assert!(!f.v.is_terminated() && f.v.commander().armed());
    assert_eq!(f.v.commander().mode(), FlightMode::Hold);
    let final_err = (f.s.pos_ned_m - goal).norm();
    assert!(
        final_err < 0.1,
        "holds position after the failure: {final_err} m"
    );
    assert!(
        f.last.unwrap().omega_cmd_rad_s[2] == 0.0,
        "the dead rotor is not commanded"
    );
    // And goes on flying: a reposition 3 m north is reached.
    let target = goal + Vec3::new(3.0, 0.0, 0.0);
    f.request(Request::Reposition {
        pos_ned_m: target,
        yaw_rad: None,
        speed_m_s: None,
    })
    .unwrap();
    f.run_until(15.0, |f| (f.s.pos_ned_m - target).norm() < 0.2)
        .expect("reaches the reposition target with 7 rotors");
}

/// Hexa-X loses each rotor in turn: it keeps altitude and position (yaw gives way: with
/// alternating spins the hover needs a yaw torque the five rotors cannot cancel at every rotor).
#[test]
fn hexa_minus_one_keeps_altitude() {
    for dead in 0..6 {
        let mut f = Flight::new(hexa_model(), params(&scaled_gains(2.0, 0.045, 0.085)));
        f.takeoff(1.0);
        let goal = f.v.commander().auto_goal_ned_m().unwrap();
        f.dead = 1 << dead;
        let mut max_alt_dev: Real = 0.0;
        for _ in 0..(6.0 / DT_S) as usize {
            f.step();
            max_alt_dev = max_alt_dev.max((f.s.pos_ned_m.z - goal.z).abs());
        }
        let xy = (f.s.pos_ned_m - goal).xy().norm();
        println!(
            "hexa rotor {} dead: max altitude deviation {max_alt_dev:.3} m, final horizontal error {xy:.3} m, yaw rate {:.2} rad/s",
            dead + 1,
            f.s.rate_frd_rad_s.z
        );
        assert!(f
            .event(|e| *e == Event::MotorFailure { rotor: dead })
            .is_some());
        assert_eq!(f.v.allocator().mask(), 0x3f & !(1 << dead));
        assert!(max_alt_dev < 1.0, "rotor {dead}: {max_alt_dev} m");
        assert!(xy < 0.5, "rotor {dead}: {xy} m");
        assert!(f.v.commander().armed() && !f.v.is_terminated());
    }
}

/// Quad-X in hover at `alt_m` loses the rotors in `dead`; runs 4 s.
fn quad_rotors_off(dead: u16, cbrk: Real, ca_failure_mode: Real, alt_m: Real) -> (Flight, Real) {
    let mut f = Flight::new(
        quad_model(),
        params(&[
            (ParamId::CbrkFlightterm, cbrk),
            (ParamId::CaFailureMode, ca_failure_mode),
            (ParamId::MisTakeoffAlt, alt_m),
        ]),
    );
    f.takeoff(2.0);
    let t_fail = f.t;
    f.dead = dead;
    f.run(4.0);
    (f, t_fail)
}

/// Tilt now: the larger of |roll| and |pitch| (ZYX), deg.
fn max_tilt_deg(f: &Flight) -> Real {
    let eta = euler_zyx(&f.s.rot_frd_to_ned);
    eta.x.abs().max(eta.y.abs()).to_degrees()
}

/// Quad-X loses both front rotors: the detector reports both, the vehicle pitches over, and the
/// attitude failure terminates the flight (CBRK_FLIGHTTERM open) FD_FAIL_P_TTRI after the tilt
/// passed FD_FAIL_P.
#[test]
fn quad_losing_attitude_reports_then_terminates_in_fd_timing() {
    let mut f = Flight::new(
        quad_model(),
        params(&[
            (ParamId::CbrkFlightterm, 0.0),
            (ParamId::MisTakeoffAlt, 20.0),
        ]),
    );
    f.takeoff(2.0);
    let t_fail = f.t;
    f.dead = (1 << 0) | (1 << 2);
    let mut crossed: Option<Real> = None;
    f.run_until(4.0, |f| {
        let beyond = max_tilt_deg(f) > 60.0;
        if beyond && crossed.is_none() {
            crossed = Some(f.t);
        } else if !beyond && !f.v.is_terminated() {
            crossed = None;
        }
        f.v.is_terminated()
    })
    .expect("terminated");
    let (t_m0, _) = f
        .event(|e| *e == Event::MotorFailure { rotor: 0 })
        .expect("rotor 1 reported");
    let (t_m2, _) = f
        .event(|e| *e == Event::MotorFailure { rotor: 2 })
        .expect("rotor 3 reported");
    let (t_att, _) = f
        .event(|e| *e == Event::AttitudeFailure)
        .expect("attitude failure");
    let (t_term, _) = f.event(|e| *e == Event::Terminated).expect("terminated");
    let crossed = crossed.expect("tilted past 60 deg first");
    println!(
        "quad rotors 1+3 off: motor failures after {:.0}/{:.0} ms, tilt past 60 deg after {:.0} ms, termination after {:.0} ms",
        (t_m0 - t_fail) * 1e3,
        (t_m2 - t_fail) * 1e3,
        (crossed - t_fail) * 1e3,
        (t_term - t_fail) * 1e3
    );
    assert!(t_m0 - t_fail <= 0.13 && t_m2 - t_fail <= 0.13);
    assert_eq!(t_term, t_att, "terminated at the attitude failure");
    let since = t_term - crossed;
    assert!(
        (since - 0.3).abs() <= 2.0 * DT_S + 1e-9,
        "fired {since} s after the crossing"
    );
    assert!(f.v.is_terminated() && !f.v.commander().armed());
    assert!(f.last.unwrap().omega_cmd_rad_s.iter().all(|w| *w == 0.0));
}

/// The same with PX4's default CBRK_FLIGHTTERM = 121212: reported, no termination.
#[test]
fn default_circuit_breaker_only_warns() {
    let (f, _) = quad_rotors_off((1 << 0) | (1 << 2), 121212.0, 1.0, 20.0);
    assert!(f
        .event(|e| *e == Event::MotorFailure { rotor: 0 })
        .is_some());
    assert!(f.event(|e| *e == Event::AttitudeFailure).is_some());
    assert!(f.event(|e| *e == Event::Terminated).is_none());
    assert!(!f.v.is_terminated());
}

/// Quad-X loses one rotor (measured, not a target): reported within FD_ACT_MOT_TOUT; the rotor
/// stays in the allocation (CA_FAILURE_MODE 1: removing it would lose yaw); the allocator's
/// roll/pitch priority keeps the tilt near 60 deg while it spins up in yaw, and it cannot hold
/// altitude (level hover would need 7.36 N from each rotor of the healthy diagonal, 7.07 N max).
#[test]
fn quad_one_rotor_off_reports_and_descends() {
    for (mode, authority) in [(1.0, Authority::Full), (2.0, Authority::NoYaw)] {
        let (f, t_fail) = quad_rotors_off(1 << 0, 0.0, mode, 20.0);
        let (t_mot, _) = f
            .event(|e| *e == Event::MotorFailure { rotor: 0 })
            .expect("reported");
        let term = f
            .event(|e| *e == Event::Terminated)
            .map(|(t, _)| t - t_fail);
        println!(
            "quad rotor 1 off, CA_FAILURE_MODE {mode}: reported after {:.0} ms, altitude {:.1} m after 4 s (from 20 m), yaw rate {:.1} rad/s, termination after {term:?} s",
            (t_mot - t_fail) * 1e3,
            f.alt_m(),
            f.s.rate_frd_rad_s.z
        );
        assert!(t_mot - t_fail <= 0.13);
        assert_eq!(f.v.allocator().authority(), authority);
        assert_eq!(f.v.healthy_rotor_mask(), 0b1110);
        assert!(f.alt_m() < 17.0, "cannot hold altitude: {} m", f.alt_m());
    }
}

#[test]
fn flight_termination_request() {
    let mut f = Flight::new(quad_model(), params(&[]));
    assert_eq!(
        f.request(Request::FlightTermination),
        Err(Refusal::TerminationNotArmed)
    );
    assert!(!f.v.is_terminated());
    f.takeoff(1.0);
    f.request(Request::FlightTermination).unwrap();
    f.step();
    assert!(f.v.is_terminated() && !f.v.commander().armed());
    assert!(f.last.unwrap().omega_cmd_rad_s.iter().all(|w| *w == 0.0));
    assert!(f.event(|e| *e == Event::Terminated).is_some());
    f.run_until(10.0, |f| f.s.pos_ned_m.z >= 0.0)
        .expect("falls");
    f.run(0.5);
    for force in [false, true] {
        assert_eq!(f.request(Request::Arm { force }), Err(Refusal::Terminated));
    }
    f.v.reboot();
    assert!(!f.v.is_terminated());
    f.run(0.5);
    f.request(Request::Arm { force: false })
        .expect("arms after reboot");
}

#[test]
fn no_esc_telemetry_no_motor_detection() {
    let mut f = Flight::new(octo_model(), params(&octo_params()));
    f.esc = false;
    f.takeoff(1.0);
    f.dead = 1 << 2;
    f.run(2.0);
    assert!(f
        .event(|e| matches!(e, Event::MotorFailure { .. }))
        .is_none());
    assert_eq!(f.v.healthy_rotor_mask(), 0xff);
}

/// Broken ESC telemetry (NaN, infinite, negative) neither panics nor puts NaN anywhere; NaN and
/// infinite readings never declare a failure.
#[test]
fn broken_esc_telemetry_is_harmless() {
    let mut f = Flight::new(
        quad_model(),
        params(&[(ParamId::OctEstEn, 1.0), (ParamId::OctEstComp, 1.0)]),
    );
    f.takeoff(1.0);
    f.esc = false;
    let goal = f.v.commander().auto_goal_ned_m().unwrap();
    for k in 0..2000 {
        let mut bad = f.omega;
        bad[k % 4] = if k % 2 == 0 {
            Real::NAN
        } else {
            Real::INFINITY
        };
        let sensors = firmware::vehicle::Sensors {
            rotor_speed_rad_s: Some(bad),
            ..f.sensors()
        };
        let out = f.v.step(f.t, &f.s, &sensors);
        assert!(out.omega_cmd_rad_s.iter().all(|w| w.is_finite()));
        f.step();
    }
    assert!(f
        .event(|e| matches!(e, Event::MotorFailure { .. }))
        .is_none());
    let e = f.v.wrench_estimate().unwrap();
    assert!(e.force_ned_n.iter().all(|v| v.is_finite()));
    assert!((f.s.pos_ned_m - goal).norm() < 0.5);
}
