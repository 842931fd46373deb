//! Commander tests: offboard setpoints, their loss, and invalid setpoints.

use firmware::commander::*;
use firmware::{Real, Vec3};

mod common;
use common::commander_sim::Sim;
use common::DT;

fn pos_sp(p: Vec3) -> OffboardSetpoint {
    OffboardSetpoint::Local(LocalSetpoint {
        pos_ned_m: Some(p),
        ..Default::default()
    })
}

#[test]
fn offboard_loss_goes_to_hold() {
    let mut s = Sim::new();
    s.take_off();
    s.refused(
        Request::SetMode(FlightMode::Offboard),
        Refusal::NoOffboardSetpoint,
    );
    s.offboard = Some(pos_sp(Vec3::new(1.0, 2.0, -4.0)));
    s.step();
    s.request(Request::SetMode(FlightMode::Offboard)).unwrap();
    s.run(6.0);
    assert_eq!(s.c.mode(), FlightMode::Offboard);
    // Offboard position setpoints are flown through the reference shaper (speed and acceleration
    // limited), which has arrived after 6 s and holds the heading.
    match s.last {
        Guidance::Track(f) => {
            assert!(
                (f.pos_ned_m - Vec3::new(1.0, 2.0, -4.0)).norm() < 1e-3,
                "{f:?}"
            );
            assert!(f.vel_ned_m_s.norm() < 1e-3);
            assert_eq!(f.yaw_rate_rad_s, 0.0, "heading held");
        }
        other => panic!("{other:?}"),
    }
    s.offboard = None;
    let t_last = s.last_offboard_s;
    let t = s
        .run_until(3.0, |s| s.c.mode() != FlightMode::Offboard)
        .expect("leaves Offboard");
    assert!(
        t - t_last > 1.0 && t - t_last <= 1.0 + DT + 1e-6,
        "after COM_OF_LOSS_T: {}",
        t - t_last
    );
    assert_eq!(s.c.mode(), FlightMode::Hold);
    assert!(s.c.failsafe_active());
    assert_eq!(s.c.system_status(), SystemStatus::Critical);
    let ev = s.events();
    let i = ev
        .iter()
        .position(|e| *e == Event::OffboardLost)
        .expect("OffboardLost");
    assert_eq!(
        ev[i + 1],
        Event::ModeChanged {
            from: FlightMode::Offboard,
            to: FlightMode::Hold,
            failsafe: true
        }
    );
    assert_eq!(
        ev[i + 1].text(),
        Some("Failsafe activated: switching to Hold")
    );
    // Holds where it was.
    s.run(2.0);
    assert!((s.state.pos_ned_m - Vec3::new(1.0, 2.0, -4.0)).norm() < 1e-6);
    // The user takes over: failsafe cleared.
    s.request(Request::SetMode(FlightMode::Hold)).unwrap();
    assert!(!s.c.failsafe_active());
    assert_eq!(s.c.system_status(), SystemStatus::Active);
}

#[test]
fn offboard_switch_right_after_first_setpoint_armed_or_not() {
    let mut s = Sim::new();
    s.offboard = Some(OffboardSetpoint::Local(LocalSetpoint {
        vel_ned_m_s: Some(Vec3::new(0.0, 0.0, -1.0)),
        ..Default::default()
    }));
    s.step();
    s.request(Request::SetMode(FlightMode::Offboard)).unwrap();
    assert!(!s.c.armed());
    s.request(Request::Arm { force: false }).unwrap();
    s.run(2.0);
    assert!(s.alt() > 1.5, "climbs with the velocity setpoint");
    assert_eq!(s.c.mode(), FlightMode::Offboard);
}

#[test]
fn invalid_setpoints_are_ignored() {
    let mut c = Commander::new();
    let nan = Real::NAN;
    assert_eq!(
        c.set_offboard_setpoint(0.0, pos_sp(Vec3::new(nan, 0.0, 0.0))),
        Err(Refusal::InvalidSetpoint)
    );
    assert_eq!(
        c.set_offboard_setpoint(0.0, OffboardSetpoint::Local(LocalSetpoint::default())),
        Err(Refusal::InvalidSetpoint),
        "nothing to follow"
    );
    let att = |thrust| {
        OffboardSetpoint::Attitude(AttitudeSetpoint {
            rot_frd_to_ned: firmware::Mat3::identity(),
            yaw_rate_rad_s: 0.0,
            thrust,
        })
    };
    assert_eq!(
        c.set_offboard_setpoint(0.0, att(1.5)),
        Err(Refusal::InvalidSetpoint)
    );
    assert_eq!(c.set_offboard_setpoint(0.0, att(0.5)), Ok(()));
    assert_eq!(
        c.set_manual_input(
            0.0,
            ManualInput {
                x: nan,
                ..ManualInput::CENTERED
            }
        ),
        Err(Refusal::InvalidSetpoint)
    );
    assert_eq!(c.offboard_setpoint_age_s(0.25), Some(0.25));
}
