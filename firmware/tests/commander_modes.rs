//! Commander tests, golden mode sequences: a commander driven through `update()` by a synthetic
//! vehicle that follows the guidance perfectly (tests/common), from arming to auto-disarm, Return,
//! mission targets and the manual modes.

use firmware::commander::*;
use firmware::params::{ParamId, Params};
use firmware::so3;
use firmware::{Real, Vec3};

mod common;
use common::commander_sim::{mode_changed, Sim};
use common::DT;

#[test]
fn golden_arm_takeoff_hold_land_autodisarm() {
    let mut s = Sim::new();
    assert_eq!(s.c.mode(), FlightMode::Hold, "boots in Hold");
    assert!(!s.c.armed());
    assert_eq!(s.last, Guidance::Idle);
    assert_eq!(s.c.landed_state(), LandedState::OnGround);
    assert_eq!(s.c.system_status(), SystemStatus::Standby);
    assert_eq!(s.c.home_ned_m(), Some(Vec3::zeros()));

    s.request(Request::Arm { force: false }).unwrap();
    assert!(s.c.armed());
    assert_eq!(s.c.mode(), FlightMode::Hold, "arming keeps the mode");
    assert_eq!(s.c.system_status(), SystemStatus::Active);
    s.run(1.0);
    assert_eq!(
        s.last,
        Guidance::SpoolIdle,
        "armed on the ground in Hold: idle"
    );
    assert!(s.c.armed());

    let t_takeoff = s.t;
    s.request(Request::Takeoff {
        altitude_above_home_m: None,
    })
    .unwrap();
    assert_eq!(s.c.mode(), FlightMode::Takeoff);
    assert_eq!(s.c.auto_goal_ned_m(), Some(Vec3::new(0.0, 0.0, -2.5)));
    s.step();
    s.step();
    assert_eq!(s.c.landed_state(), LandedState::Takeoff);
    let t_hold = s
        .run_until(15.0, |s| s.c.mode() == FlightMode::Hold)
        .expect("reaches Hold");
    // 2.5 m at MPC_TKO_SPEED = 1.5 m/s with 4 m/s^2 ramps and the final approach: 2..4 s.
    assert!(
        (2.0..4.0).contains(&(t_hold - t_takeoff)),
        "takeoff took {}",
        t_hold - t_takeoff
    );
    assert!((s.alt() - 2.5).abs() <= TAKEOFF_ALT_TOLERANCE_M);
    assert_eq!(s.c.landed_state(), LandedState::InAir);
    s.run(3.0);
    let f = s.track();
    assert!((f.pos_ned_m - Vec3::new(0.0, 0.0, -2.5)).norm() < 1e-3);
    s.run(3.0);
    let f = s.track();
    assert!(
        (f.pos_ned_m - Vec3::new(0.0, 0.0, -2.5)).norm() < 1e-6,
        "holds the takeoff target: {f:?}"
    );
    assert!(f.vel_ned_m_s.norm() < 1e-9);

    s.request(Request::Land).unwrap();
    assert_eq!(s.c.mode(), FlightMode::Land);
    s.step();
    assert_eq!(s.c.landed_state(), LandedState::Landing);
    s.run(1.5);
    assert!(
        (s.state.vel_ned_m_s.z - 0.7).abs() < 1e-3,
        "descends at MPC_LAND_SPEED"
    );
    s.run_until(20.0, |s| !s.c.armed()).expect("auto-disarms");
    assert_eq!(
        s.c.mode(),
        FlightMode::Hold,
        "after disarm: back to the last mode that can arm"
    );
    assert_eq!(s.c.landed_state(), LandedState::OnGround);
    assert_eq!(s.last, Guidance::Idle);

    let t_landed = s.event_time(Event::Landed).unwrap();
    let t_disarm = s
        .event_time(Event::Disarmed(DisarmReason::AutoLanded))
        .unwrap();
    assert!(
        (t_disarm - t_landed - 2.0).abs() <= DT + 1e-6,
        "COM_DISARM_LAND = 2 s: landed {t_landed}, disarmed {t_disarm}"
    );

    assert_eq!(
        s.events(),
        vec![
            Event::HomeSet,
            Event::Armed { forced: false },
            Event::HomeSet,
            mode_changed(FlightMode::Hold, FlightMode::Takeoff),
            Event::TakeoffDetected,
            Event::TakeoffDone,
            mode_changed(FlightMode::Takeoff, FlightMode::Hold),
            mode_changed(FlightMode::Hold, FlightMode::Land),
            Event::Landed,
            Event::Disarmed(DisarmReason::AutoLanded),
            mode_changed(FlightMode::Land, FlightMode::Hold),
        ]
    );
    assert_eq!(s.c.events_dropped(), 0);
}

#[test]
fn takeoff_altitude_from_param_and_request() {
    let mut p = Params::new();
    p.set_id(ParamId::MisTakeoffAlt, 5.0).unwrap();
    let mut s = Sim::with_params(p);
    s.take_off();
    assert!((s.alt() - 5.0).abs() < 1e-6);
    // In the air, a takeoff to a lower altitude does not descend.
    s.request(Request::Takeoff {
        altitude_above_home_m: Some(2.0),
    })
    .unwrap();
    s.run_until(2.0, |s| s.c.mode() == FlightMode::Hold)
        .unwrap();
    s.run(1.0);
    assert!((s.alt() - 5.0).abs() < 1e-6);
    // A higher one climbs.
    s.request(Request::Takeoff {
        altitude_above_home_m: Some(8.0),
    })
    .unwrap();
    s.run_until(10.0, |s| s.c.mode() == FlightMode::Hold)
        .unwrap();
    s.run(5.0);
    assert!((s.alt() - 8.0).abs() < 1e-6);
}

#[test]
fn arming_in_takeoff_mode_takes_off() {
    let mut s = Sim::new();
    s.request(Request::SetMode(FlightMode::Takeoff)).unwrap();
    assert!(!s.c.armed());
    s.run(0.5);
    assert_eq!(s.last, Guidance::Idle);
    s.request(Request::Arm { force: false }).unwrap();
    s.run_until(10.0, |s| s.c.mode() == FlightMode::Hold)
        .expect("climbs and holds");
    assert!((s.alt() - 2.5).abs() <= TAKEOFF_ALT_TOLERANCE_M);
}

#[test]
fn preflight_auto_disarm() {
    let mut s = Sim::new();
    s.run(1.0);
    let t_arm = s.t;
    s.request(Request::Arm { force: false }).unwrap();
    s.run_until(15.0, |s| !s.c.armed()).expect("auto-disarms");
    let t = s
        .event_time(Event::Disarmed(DisarmReason::AutoPreflight))
        .unwrap();
    assert!(
        (t - t_arm - 10.0).abs() <= DT + 1e-6,
        "COM_DISARM_PRFLT = 10 s, took {}",
        t - t_arm
    );

    // <= 0 disables.
    let mut p = Params::new();
    p.set_id(ParamId::ComDisarmPrflt, 0.0).unwrap();
    let mut s = Sim::with_params(p);
    s.request(Request::Arm { force: false }).unwrap();
    s.run(30.0);
    assert!(s.c.armed());
}

#[test]
fn land_auto_disarm_can_be_disabled() {
    let mut p = Params::new();
    p.set_id(ParamId::ComDisarmLand, -1.0).unwrap();
    let mut s = Sim::with_params(p);
    s.take_off();
    s.request(Request::Land).unwrap();
    s.run_until(20.0, |s| s.c.landed()).unwrap();
    s.run(20.0);
    assert!(
        s.c.armed(),
        "COM_DISARM_LAND <= 0: stays armed (and no preflight disarm after a flight)"
    );
    assert_eq!(s.last, Guidance::SpoolIdle);
    s.request(Request::Disarm { force: false }).unwrap();
    assert_eq!(s.c.mode(), FlightMode::Hold);
}

#[test]
fn golden_return_to_launch() {
    let mut p = Params::new();
    p.set_id(ParamId::RtlReturnAlt, 20.0).unwrap();
    p.set_id(ParamId::RtlDescendAlt, 10.0).unwrap();
    let mut s = Sim::with_params(p);
    s.take_off();
    s.request(Request::Reposition {
        pos_ned_m: Vec3::new(30.0, -10.0, -5.0),
        yaw_rad: Some(1.0),
        speed_m_s: None,
    })
    .unwrap();
    assert_eq!(s.c.mode(), FlightMode::Hold);
    s.run(30.0);
    assert!((s.state.pos_ned_m - Vec3::new(30.0, -10.0, -5.0)).norm() < 1e-3);
    s.request(Request::ReturnToLaunch).unwrap();
    assert_eq!(s.c.mode(), FlightMode::Rtl);

    let mut phases = vec![];
    let mut max_alt: Real = 0.0;
    let mut max_speed_xy: Real = 0.0;
    let mut xy_during_climb: Vec<(Real, Real)> = vec![];
    s.run_until(200.0, |s| {
        if let Some(ph) = s.c.rtl_phase() {
            if phases.last() != Some(&ph) {
                phases.push(ph);
            }
            if ph == RtlPhase::Climb {
                xy_during_climb.push((s.state.pos_ned_m.x, s.state.pos_ned_m.y));
            }
        }
        max_alt = max_alt.max(s.alt());
        max_speed_xy = max_speed_xy.max(s.state.vel_ned_m_s.xy().norm());
        !s.c.armed()
    })
    .expect("returns, lands and disarms");
    assert_eq!(
        phases,
        vec![
            RtlPhase::Climb,
            RtlPhase::Return,
            RtlPhase::Descend,
            RtlPhase::Land
        ]
    );
    assert!(
        (max_alt - 20.0).abs() < 0.05,
        "climbed to RTL_RETURN_ALT: {max_alt}"
    );
    assert!(
        max_speed_xy <= 5.0 + 1e-6,
        "MPC_XY_CRUISE respected: {max_speed_xy}"
    );
    assert!(xy_during_climb
        .iter()
        .all(|&(x, y)| (x - 30.0).abs() < 1e-6 && (y + 10.0).abs() < 1e-6));
    assert!(
        s.state.pos_ned_m.norm() < 1e-3,
        "landed at home: {:?}",
        s.state.pos_ned_m
    );
    assert!(s
        .events()
        .contains(&Event::Disarmed(DisarmReason::AutoLanded)));
    assert_eq!(s.c.mode(), FlightMode::Hold);
}

#[test]
fn mission_targets_and_landing() {
    let mut s = Sim::new();
    s.mission_valid = true;
    s.c.set_mission_target(Some(NavTarget {
        pos_ned_m: Vec3::new(0.0, 0.0, -10.0),
        yaw_rad: None,
        speed_m_s: None,
        land: false,
    }))
    .unwrap();
    s.request(Request::SetMode(FlightMode::Mission)).unwrap();
    s.request(Request::Arm { force: false }).unwrap();
    // From the ground the mission climbs vertically first.
    s.step();
    s.step();
    assert_eq!(s.c.landed_state(), LandedState::Takeoff);
    let ctx_reached = |s: &Sim| s.c.mission_target_reached(&s.ctx());
    s.run_until(20.0, ctx_reached)
        .expect("reaches the first target");
    s.c.set_mission_target(Some(NavTarget {
        pos_ned_m: Vec3::new(20.0, 0.0, -10.0),
        yaw_rad: None,
        speed_m_s: Some(2.0),
        land: false,
    }))
    .unwrap();
    let mut vmax: Real = 0.0;
    s.run_until(30.0, |s| {
        vmax = vmax.max(s.state.vel_ned_m_s.xy().norm());
        s.c.mission_target_reached(&s.ctx())
    })
    .expect("reaches the second target");
    assert!(vmax <= 2.0 + 1e-6, "target speed respected: {vmax}");
    s.c.set_mission_target(Some(NavTarget {
        pos_ned_m: Vec3::new(25.0, 5.0, 0.0),
        yaw_rad: None,
        speed_m_s: None,
        land: true,
    }))
    .unwrap();
    s.run_until(60.0, |s| !s.c.armed())
        .expect("mission landing and disarm");
    assert!((s.state.pos_ned_m - Vec3::new(25.0, 5.0, 0.0)).norm() < 1e-3);
    assert_eq!(
        s.c.mode(),
        FlightMode::Mission,
        "Mission allows arming: stays"
    );
}

#[test]
fn position_mode_sticks() {
    let mut s = Sim::new();
    s.take_off();
    s.manual = Some(ManualInput::CENTERED);
    s.step();
    s.request(Request::SetMode(FlightMode::PosCtl)).unwrap();
    let start = s.state.pos_ned_m;
    s.run(2.0);
    assert!(
        (s.state.pos_ned_m - start).norm() < 1e-9,
        "centred sticks hold"
    );
    // Full forward (heading north): MPC_VEL_MANUAL = 10 m/s north, reached at MPC_ACC_HOR.
    s.manual = Some(ManualInput {
        x: 1.0,
        ..ManualInput::CENTERED
    });
    s.run(5.0);
    assert!(
        (s.state.vel_ned_m_s.x - 10.0).abs() < 1e-6,
        "{:?}",
        s.state.vel_ned_m_s
    );
    assert!(s.state.vel_ned_m_s.y.abs() < 1e-9);
    // Centred again: brakes at MPC_ACC_HOR and holds.
    s.manual = Some(ManualInput::CENTERED);
    s.run(5.0);
    let hold = s.state.pos_ned_m;
    s.run(2.0);
    assert!((s.state.pos_ned_m - hold).norm() < 1e-9);
    // Full throttle climbs at MPC_Z_VEL_MAX_UP.
    s.manual = Some(ManualInput {
        z: 1.0,
        ..ManualInput::CENTERED
    });
    s.run(3.0);
    assert!((s.state.vel_ned_m_s.z + 3.0).abs() < 1e-6);
    // Manual input stops: NAV_RCL_ACT = 2 (Return) after COM_RC_LOSS_T.
    s.manual = None;
    let t0 = s.t - DT;
    let t = s
        .run_until(2.0, |s| s.c.mode() != FlightMode::PosCtl)
        .unwrap();
    assert!(t - t0 > 0.5 - 1e-6 && t - t0 <= 0.5 + DT + 1e-6);
    assert_eq!(s.c.mode(), FlightMode::Rtl);
    assert!(s.c.failsafe_active());
    assert_eq!(s.c.system_status(), SystemStatus::Critical);
    assert!(s.events().contains(&Event::ManualControlLost));
}

#[test]
fn stabilized_mode_attitude() {
    let mut s = Sim::new();
    s.manual = Some(ManualInput::CENTERED);
    s.step();
    s.request(Request::SetMode(FlightMode::Stabilized)).unwrap();
    s.request(Request::Arm { force: false }).unwrap();
    s.manual = Some(ManualInput {
        x: 0.0,
        y: 1.0,
        z: 0.5,
        r: 0.0,
    });
    s.step();
    let Guidance::Attitude(a) = s.last else {
        panic!("{:?}", s.last)
    };
    let rpy = so3::euler_zyx(&a.rot_frd_to_ned);
    assert!(
        (rpy.x - (35.0 as Real).to_radians()).abs() < 1e-5,
        "full right = MPC_MAN_TILT_MAX roll"
    );
    assert!((a.thrust - 0.5).abs() < 1e-6, "mid throttle = hover thrust");
}
