//! Commander tests: refused requests change nothing; forced arming; refusal and event texts.

use firmware::commander::*;
use firmware::so3;
use firmware::{Real, Vec3};

mod common;
use common::commander_sim::{mode_changed, Sim};

#[test]
fn disarmed_mode_changes_are_accepted_and_arming_checks_the_mode() {
    // PX4 (UserModeIntention::change): any mode while disarmed; the arming gives the reason.
    let mut s = Sim::new();
    s.request(Request::SetMode(FlightMode::Mission)).unwrap();
    assert_eq!(s.c.mode(), FlightMode::Mission);
    s.refused(Request::Arm { force: false }, Refusal::ArmNoMission);
    s.request(Request::SetMode(FlightMode::PosCtl)).unwrap();
    s.refused(Request::Arm { force: false }, Refusal::ArmNoManualControl);
    s.position_valid = false;
    s.request(Request::SetMode(FlightMode::Hold)).unwrap();
    s.refused(Request::Arm { force: false }, Refusal::ArmNoPosition);
    s.position_valid = true;
    // NAV_TAKEOFF while disarmed: Takeoff mode, and arming takes off to the requested altitude.
    s.request(Request::Takeoff {
        altitude_above_home_m: Some(4.0),
    })
    .unwrap();
    assert_eq!(s.c.mode(), FlightMode::Takeoff);
    assert!(!s.c.armed());
    s.request(Request::Arm { force: false }).unwrap();
    let goal = s.c.auto_goal_ned_m().unwrap();
    let home = s.c.home_ned_m().unwrap();
    assert!(
        (home.z - goal.z - 4.0).abs() < 1e-9,
        "goal {goal:?} home {home:?}"
    );
}

#[test]
fn refusals_change_nothing() {
    let mut s = Sim::new();
    s.refused(Request::Disarm { force: false }, Refusal::AlreadyDisarmed);
    s.refused(
        Request::Takeoff {
            altitude_above_home_m: Some(Real::NAN),
        },
        Refusal::InvalidParameter,
    );
    s.refused(
        Request::Reposition {
            pos_ned_m: Vec3::new(1.0, 0.0, -3.0),
            yaw_rad: None,
            speed_m_s: None,
        },
        Refusal::RepositionNotFlying,
    );
    // The current mode: accepted, nothing changes.
    let before = s.c.clone();
    s.request(Request::SetMode(FlightMode::Hold)).unwrap();
    assert_eq!(s.c, before);

    // Low battery, tilted, and a mode that prevents arming.
    s.battery = Some(0.1);
    s.refused(Request::Arm { force: false }, Refusal::ArmBatteryLow);
    s.battery = Some(0.9);
    s.request(Request::SetMode(FlightMode::Land)).unwrap();
    s.refused(
        Request::Arm { force: false },
        Refusal::ArmModePrevents(FlightMode::Land),
    );
    s.request(Request::SetMode(FlightMode::Hold)).unwrap();

    // Arm twice.
    s.request(Request::Arm { force: false }).unwrap();
    s.refused(Request::Arm { force: false }, Refusal::AlreadyArmed);
    assert!(Refusal::AlreadyArmed.is_no_op() && Refusal::AlreadyDisarmed.is_no_op());
    assert!(!Refusal::DisarmNotLanded.is_no_op());

    // In flight: disarm without force and re-arming are refused.
    s.step();
    s.request(Request::Takeoff {
        altitude_above_home_m: Some(10.0),
    })
    .unwrap();
    s.run_until(20.0, |s| s.c.mode() == FlightMode::Hold)
        .unwrap();
    s.refused(Request::Disarm { force: false }, Refusal::DisarmNotLanded);
    s.refused(Request::Arm { force: false }, Refusal::AlreadyArmed);
    s.refused(
        Request::SetMode(FlightMode::Offboard),
        Refusal::NoOffboardSetpoint,
    );

    // Kill in the air, then the (falling) vehicle cannot be armed without force.
    s.request(Request::Disarm { force: true }).unwrap();
    assert!(s.events().contains(&Event::Disarmed(DisarmReason::Forced)));
    s.step();
    assert!(!s.c.armed() && !s.c.landed(), "falling: in the air");
    s.refused(Request::Arm { force: false }, Refusal::ArmNotLanded);
    // Force re-arms in the air (PX4 allows it).
    s.request(Request::Arm { force: true }).unwrap();
    assert!(s.c.armed());
}

#[test]
fn force_arm_skips_prearm_checks() {
    let mut s = Sim::new();
    s.state.rot_frd_to_ned = so3::rot_from_euler_zyx((40.0 as Real).to_radians(), 0.0, 0.0);
    s.step();
    s.refused(Request::Arm { force: false }, Refusal::ArmNotLevel);
    s.battery = Some(0.01);
    s.request(Request::Arm { force: true }).unwrap();
    assert!(s.c.armed());
    assert_eq!(s.log.last().map(|(_, e)| *e), Some(Event::HomeSet));
    assert!(s.events().contains(&Event::Armed { forced: true }));
    // Non-finite state: refused without force.
    let mut s = Sim::new();
    s.state.vel_ned_m_s.x = Real::NAN;
    s.refused(Request::Arm { force: false }, Refusal::ArmInvalidState);
}

#[test]
fn refusal_and_event_texts_fit_statustext() {
    let mut all = vec![
        Refusal::AlreadyArmed,
        Refusal::AlreadyDisarmed,
        Refusal::ArmNotLanded,
        Refusal::ArmNotLevel,
        Refusal::ArmBatteryLow,
        Refusal::ArmInvalidState,
        Refusal::ArmNoPosition,
        Refusal::ArmNoManualControl,
        Refusal::ArmNoOffboardSetpoint,
        Refusal::ArmNoMission,
        Refusal::DisarmNotLanded,
        Refusal::TakeoffNotArmed,
        Refusal::NoOffboardSetpoint,
        Refusal::NoMission,
        Refusal::NoHome,
        Refusal::RepositionNotFlying,
        Refusal::NoPositionEstimate,
        Refusal::InvalidParameter,
        Refusal::InvalidSetpoint,
    ];
    for m in FlightMode::ALL {
        all.push(Refusal::ArmModePrevents(m));
        all.push(Refusal::NoPosition(m));
        all.push(Refusal::NoManualControl(m));
        let e = Event::ModeChanged {
            from: m,
            to: m,
            failsafe: true,
        };
        assert!(e.text().unwrap().len() <= 50);
        assert!(e.text().unwrap().contains(m.name()));
    }
    for r in all {
        assert!(
            !r.reason().is_empty() && r.reason().len() <= 50,
            "{r:?}: {}",
            r.reason()
        );
    }
    assert_eq!(
        Refusal::NoOffboardSetpoint.reason(),
        "Switching to Offboard denied: no setpoint"
    );
    assert_eq!(
        Refusal::AlreadyArmed.reason(),
        "Arming denied: already armed"
    );
    assert_eq!(
        Refusal::TakeoffNotArmed.reason(),
        "Takeoff denied: not armed"
    );
    let events = [
        Event::Armed { forced: false },
        Event::Armed { forced: true },
        Event::Disarmed(DisarmReason::Command),
        Event::Disarmed(DisarmReason::Forced),
        Event::Disarmed(DisarmReason::AutoPreflight),
        Event::Disarmed(DisarmReason::AutoLanded),
        Event::Disarmed(DisarmReason::Failsafe),
        Event::TakeoffDetected,
        Event::TakeoffDone,
        Event::Landed,
        Event::OffboardLost,
        Event::ManualControlLost,
        Event::PositionLost,
        Event::DataLinkLost,
        Event::DataLinkRegained,
        Event::BatteryLow,
        Event::BatteryCritical,
        Event::BatteryEmergency,
        Event::GeofenceBreach,
    ];
    for e in events {
        let t = e.text().expect("has text");
        assert!(t.len() <= 50, "{e:?}");
    }
    assert_eq!(Event::HomeSet.text(), None);
    assert_eq!(
        mode_changed(FlightMode::Hold, FlightMode::Land).text(),
        None
    );
}
