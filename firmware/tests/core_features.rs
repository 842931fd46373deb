//! The core's optional parts (Cargo features `ekf`, `mission`, `geofence`, default on;
//! docs/embedded.md, "Flash (H14m)"): their parameters are in the table exactly when the part is
//! built, and a core built without a part behaves as the part disabled by parameter would: no
//! EKF = flown on the state it is given, no mission executor = Mission mode refused with a typed
//! error, no fence = never breached. The "without" tests run with
//! `cargo test -p firmware-f32 --no-default-features` (or `-p firmware`, the same source).

#[cfg(not(all(feature = "ekf", feature = "geofence")))]
use firmware::params::{ParamError, ParamType};
use firmware::params::{Params, PARAM_DEFS};

mod common;
#[cfg(not(all(feature = "ekf", feature = "mission", feature = "geofence")))]
use common::flight::{params, quad_model, Flight};

/// Whether a parameter whose name starts with `prefix` is in the table.
fn has_prefix(prefix: &str) -> bool {
    PARAM_DEFS.iter().any(|d| d.name().starts_with(prefix))
}

#[test]
fn parameters_are_in_the_table_exactly_with_their_part() {
    assert_eq!(has_prefix("EKF2_"), cfg!(feature = "ekf"), "EKF2_*");
    assert_eq!(has_prefix("GF_"), cfg!(feature = "geofence"), "GF_*");
    assert_eq!(Params::index_of("EKF2_EN").is_some(), cfg!(feature = "ekf"));
    assert_eq!(
        Params::index_of("GF_ACTION").is_some(),
        cfg!(feature = "geofence")
    );
    // The commander's own parameters stay in every configuration.
    for name in [
        "COM_POSCTL_NAVL",
        "RTL_TYPE",
        "MIS_TAKEOFF_ALT",
        "NAV_ACC_RAD",
    ] {
        assert!(Params::index_of(name).is_some(), "{name} missing");
    }
    // The indices stay dense and in table order (MAVLink param_index).
    for (i, d) in PARAM_DEFS.iter().enumerate() {
        assert_eq!(Params::index_of(d.name()), Some(i));
    }
}

#[cfg(not(feature = "ekf"))]
#[test]
fn without_the_ekf_the_vehicle_flies_on_the_state_it_is_given() {
    let mut f = Flight::new(quad_model(), params(&[]));
    assert_eq!(
        f.v.set_param("EKF2_EN", 1.0, ParamType::I32),
        Err(ParamError::UnknownName)
    );
    // No estimator to wait for (with EKF2_EN = 1 arming waits for the alignment and the GPS
    // checks): arming is accepted at once, and the hold is as good as the true state allows.
    f.takeoff(3.0);
    let err_m = (f.s.pos_ned_m - firmware::Vec3::new(0.0, 0.0, -2.5)).norm();
    assert!(err_m < 0.05, "hold error {err_m} m");
}

#[cfg(not(feature = "mission"))]
#[test]
fn without_the_mission_executor_mission_mode_is_refused() {
    use firmware::commander::{FlightMode, Refusal, Request};
    let mut f = Flight::new(quad_model(), params(&[]));
    f.run(0.5);
    // Disarmed, Mission may be selected (as PX4), but arming in it is refused.
    f.request(Request::SetMode(FlightMode::Mission))
        .expect("selectable disarmed");
    assert_eq!(
        f.request(Request::Arm { force: false }),
        Err(Refusal::ArmNoMission)
    );
    assert!(!f.v.commander().armed());
    f.request(Request::SetMode(FlightMode::Hold)).expect("Hold");
    f.takeoff(1.0);
    assert_eq!(
        f.request(Request::SetMode(FlightMode::Mission)),
        Err(Refusal::NoMission)
    );
    assert_eq!(
        f.v.commander().mode(),
        FlightMode::Hold,
        "a refusal changes nothing"
    );
}

#[cfg(not(feature = "geofence"))]
#[test]
fn without_the_fence_nothing_is_breached() {
    use firmware::commander::{Event, Request};
    let mut f = Flight::new(quad_model(), params(&[]));
    assert_eq!(
        f.v.set_param("GF_MAX_HOR_DIST", 10.0, ParamType::F32),
        Err(ParamError::UnknownName)
    );
    assert_eq!(f.v.params().gf_action(), 0, "GF_ACTION absent: None");
    f.takeoff(1.0);
    // 30 m out: with the fence and GF_MAX_HOR_DIST = 10 this is a breach and a Hold short of it.
    f.request(Request::Reposition {
        pos_ned_m: firmware::Vec3::new(30.0, 0.0, -2.5),
        yaw_rad: None,
        speed_m_s: None,
    })
    .expect("reposition accepted");
    f.run_until(30.0, |f| f.s.pos_ned_m.x > 29.0)
        .expect("reaches the reposition target");
    assert_eq!(f.v.geofence_status(&f.s), Default::default());
    assert!(f.event(|e| matches!(e, Event::GeofenceBreach)).is_none());
    assert!(!f.v.commander().failsafe_active());
}
