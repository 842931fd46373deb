//! Static placement (issue 14, docs/embedded.md "Putting the core on a board"): `Vehicle::empty`
//! is a `const fn`, so a `static` vehicle is valid from reset, and `Vehicle::configure` sets it up
//! in place. These tests check that `empty` + `configure` flies bit for bit like `Vehicle::new`
//! (quad-x and octo-x), also on a vehicle that flew and held a mission before, and that an
//! unconfigured static vehicle is usable (steps, commands nothing) until it is configured, also
//! when the static is zero bits (`.bss`).

use firmware::commander::Request;
#[cfg(feature = "mission")]
use firmware::mission::{Altitude, Mission, MissionItem, MissionPlan};
use firmware::params::ParamId;
use firmware::state::VehicleState;
use firmware::vehicle::{Sensors, Vehicle, VehicleModel};
use firmware::Vec3;

mod common;
use common::flight::{octo_model, params, quad_model, Flight};

/// Built at compile time: this only compiles if `Vehicle::empty` is a `const fn`.
static UNCONFIGURED: Vehicle = Vehicle::empty();

/// Steps of the comparison flights (1 ms each): arm, take-off, hold, land.
const STEPS: usize = 12_000;

/// Fly `a` and `b` side by side through the same script; every step's output (rotor commands
/// compared as bits), estimate and commander mode must be identical.
fn assert_same_flight(mut a: Flight, mut b: Flight, what: &str) {
    let mut top_m: firmware::Real = 0.0;
    for k in 0..STEPS {
        if k == 500 {
            for f in [&mut a, &mut b] {
                f.request(Request::Arm { force: false }).expect("arms");
                f.request(Request::Takeoff {
                    altitude_above_home_m: None,
                })
                .expect("takes off");
            }
        }
        if k == 8_000 {
            for f in [&mut a, &mut b] {
                f.request(Request::Land).expect("lands");
            }
        }
        a.step();
        b.step();
        let (oa, ob) = (a.last.expect("stepped"), b.last.expect("stepped"));
        let bits = |w: &[firmware::Real]| w.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&oa.omega_cmd_rad_s),
            bits(&ob.omega_cmd_rad_s),
            "{what}: rotor commands differ at step {k}"
        );
        assert_eq!(oa, ob, "{what}: outputs differ at step {k}");
        assert_eq!(a.s, b.s, "{what}: states differ at step {k}");
        assert_eq!(
            a.v.commander().mode(),
            b.v.commander().mode(),
            "{what}: modes differ at step {k}"
        );
        top_m = top_m.max(a.alt_m());
    }
    // The script really flew (take-off to MIS_TAKEOFF_ALT, 2.5 m), and both reported the same
    // events.
    assert!(top_m > 2.0, "{what}: highest altitude {top_m} m");
    assert_eq!(a.events, b.events, "{what}: events differ");
}

/// A flight whose vehicle is `v` (the rest of the world as `Flight::new` makes it).
fn flight_with(model: VehicleModel, v: Vehicle) -> Flight {
    let mut f = Flight::new(model, params(&[]));
    f.v = v;
    f
}

fn estimator_params() -> firmware::params::Params {
    params(&[(ParamId::OctEstEn, 1.0), (ParamId::OctEstComp, 1.0)])
}

#[test]
fn empty_then_configure_flies_like_new_quad_and_octo() {
    for (name, model) in [("quad-x", quad_model()), ("octo-x", octo_model())] {
        for p in [params(&[]), estimator_params()] {
            let mut v = Vehicle::empty();
            v.configure(&model, &p);
            assert_same_flight(
                flight_with(model, Vehicle::new(model, p)),
                flight_with(model, v),
                name,
            );
        }
    }
}

/// A mission of `n` waypoints at 3 m.
#[cfg(feature = "mission")]
fn waypoints(n: usize) -> MissionPlan {
    let mut plan = MissionPlan::new();
    for i in 0..n {
        plan.push(
            MissionItem::Waypoint {
                ne_m: [i as firmware::Real, 1.0],
                alt: Altitude::AboveHome(3.0),
                hold_s: 0.0,
                accept_radius_m: None,
                yaw_rad: None,
            },
            true,
        )
        .expect("room");
    }
    plan
}

#[test]
#[cfg(feature = "mission")]
fn configure_drops_what_the_vehicle_held_before() {
    // A quad that flew, armed in the air, with a mission loaded; configured again as an octo
    // (estimator on), it must fly exactly like a new octo.
    let mut used = Flight::new(quad_model(), params(&[]));
    used.v.mission_mut().replace(&waypoints(5), 7);
    used.takeoff(1.0);
    assert!(used.v.commander().armed());
    let mut v = used.v.clone();
    v.configure(&octo_model(), &estimator_params());
    // The whole state (every member, through `Debug`: floats print round-trip exact) is a new
    // vehicle's, stale mission slots included.
    assert_eq!(
        format!("{v:?}"),
        format!("{:?}", Vehicle::new(octo_model(), estimator_params()))
    );
    assert_eq!(v.mission(), &Mission::new());
    assert!(!v.commander().armed());
    assert_eq!(v.commander().mode(), firmware::commander::FlightMode::Hold);
    assert_same_flight(
        flight_with(octo_model(), Vehicle::new(octo_model(), estimator_params())),
        flight_with(octo_model(), v),
        "octo-x after quad-x",
    );
}

#[test]
#[cfg(feature = "mission")]
fn mission_reset_equals_a_new_mission() {
    let mut m = Mission::new();
    m.replace(&waypoints(9), 3);
    assert_ne!(m, Mission::new());
    m.reset();
    assert_eq!(m, Mission::new());
    let mut plan = waypoints(4);
    plan.reset();
    assert_eq!(plan, MissionPlan::new());
}

#[test]
#[cfg(feature = "mission")]
fn reboot_keeps_the_mission_and_restarts_the_rest() {
    let mut f = Flight::new(quad_model(), params(&[]));
    f.v.mission_mut().replace(&waypoints(3), 11);
    f.takeoff(1.0);
    let mission = f.v.mission().clone();
    f.v.reboot();
    assert_eq!(f.v.mission(), &mission);
    let mut fresh = Vehicle::new(quad_model(), params(&[]));
    fresh.mission_mut().replace(&waypoints(3), 11);
    // Same commander, control stack and allocator as a fresh vehicle with that mission.
    assert_eq!(f.v.commander(), fresh.commander());
    assert_eq!(
        f.v.control().estimator_config(),
        fresh.control().estimator_config()
    );
    assert_eq!(f.v.allocator().mask(), fresh.allocator().mask());
}

#[test]
fn a_static_unconfigured_vehicle_is_usable() {
    // The compile-time vehicle is the run-time `empty()`.
    assert_eq!(
        format!("{UNCONFIGURED:?}"),
        format!("{:?}", Vehicle::empty())
    );
    let mut v = UNCONFIGURED.clone();
    assert_eq!(v.model(), &VehicleModel::UNCONFIGURED);
    assert_eq!(v.model().airframe.rotor_count(), 0);
    // It steps and commands nothing, armed or not (no rotors: the allocator refuses every wrench).
    assert_commands_nothing(&mut v);
    // Configured in place, it is a new vehicle (whole state) and flies like one.
    v.configure(&quad_model(), &params(&[]));
    assert_eq!(
        format!("{v:?}"),
        format!("{:?}", Vehicle::new(quad_model(), params(&[])))
    );
    assert_same_flight(
        flight_with(quad_model(), Vehicle::new(quad_model(), params(&[]))),
        flight_with(quad_model(), v),
        "static quad-x",
    );
}

/// Armed and told to take off, an unconfigured vehicle commands 0 rad/s for 2,000 steps.
fn assert_commands_nothing(v: &mut Vehicle) {
    let s = VehicleState::at_rest(Vec3::zeros());
    let sensors = Sensors::default();
    let _ = v.request(0.0, Request::Arm { force: true }, &s, &sensors);
    let _ = v.request(
        0.0,
        Request::Takeoff {
            altitude_above_home_m: None,
        },
        &s,
        &sensors,
    );
    for k in 0..2_000 {
        let out = v.step(k as firmware::Real * 1e-3, &s, &sensors);
        assert!(
            out.omega_cmd_rad_s.iter().all(|w| *w == 0.0),
            "step {k}: {:?}",
            out.omega_cmd_rad_s
        );
    }
}

/// A vehicle of zero bits, as a board's zero-initialised (`.bss`) static holds it at reset
/// (`Vehicle`'s documented guarantee). `mem::zeroed` panics for a type rustc knows zero bits are
/// invalid for (a reference, a `NonZero`, a function pointer in it).
fn zeroed_vehicle() -> Vehicle {
    // SAFETY: the guarantee under test; see above.
    unsafe { core::mem::zeroed() }
}

#[test]
fn a_zeroed_vehicle_commands_nothing_until_configured() {
    let mut v = zeroed_vehicle();
    assert_eq!(v.model().airframe.rotor_count(), 0);
    assert_commands_nothing(&mut v);
    // Configured in place (as the board does), it is a new vehicle, whole state, and flies like
    // one; also straight from zero bits, without the steps.
    for mut v in [v, zeroed_vehicle()] {
        v.configure(&octo_model(), &estimator_params());
        assert_eq!(
            format!("{v:?}"),
            format!("{:?}", Vehicle::new(octo_model(), estimator_params()))
        );
        assert_same_flight(
            flight_with(octo_model(), Vehicle::new(octo_model(), estimator_params())),
            flight_with(octo_model(), v),
            "zeroed octo-x",
        );
    }
}
