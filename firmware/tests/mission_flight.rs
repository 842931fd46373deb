//! Mission executor tests: golden event sequences of whole missions flown through the commander by
//! a synthetic vehicle that follows the guidance perfectly (tests/common), and the executor's
//! reactions to mode changes, set-current and clearing.
// The mission executor's tests: built with the feature `mission` (default on).
#![cfg(feature = "mission")]

use firmware::commander::*;
use firmware::mission::*;
use firmware::{Real, Vec3};

mod common;
use common::mission_sim::{item, jump, params, rtl, speed, wp, Sim, NAN};
use common::DT;

#[test]
fn golden_four_waypoints_then_return() {
    let mut s = Sim::new(params());
    let square = [
        (0.0, 0.0, 10.0),
        (20.0, 0.0, 10.0),
        (20.0, 20.0, 12.0),
        (0.0, 20.0, 10.0),
    ];
    let mut items: Vec<ItemInput> = square.iter().map(|&(n, e, a)| wp(n, e, a)).collect();
    items.push(rtl());
    s.load(&items);
    assert_eq!(s.m.state(), MissionState::NotStarted);
    assert_eq!(s.m.opaque_id(), 42);
    s.start();
    s.run_until(200.0, |s| !s.c.armed())
        .expect("flies the mission, returns, lands and disarms");

    use MissionEvent::*;
    assert_eq!(
        s.events(),
        vec![
            Current(0),
            Reached(0),
            Current(1),
            Reached(1),
            Current(2),
            Reached(2),
            Current(3),
            Reached(3),
            Current(4),
            Finished
        ],
        "no Reached for the RTL item (PX4 hands over to Return)"
    );
    for (k, &(n, e, a)) in square.iter().enumerate() {
        let (_, p) = s.event_at(Reached(k as u16)).unwrap();
        let d = (p.x - n).hypot(p.y - e);
        assert!(
            d <= 1.0 + 1e-6,
            "waypoint {k} reached within its 1 m radius: {d}"
        );
        assert!(
            (-p.z - a).abs() <= 0.8 + 1e-6,
            "waypoint {k} altitude: {}",
            -p.z
        );
    }
    // The hold time (0.5 s) passes between arriving and Reached.
    assert_eq!(
        s.modes,
        vec![
            FlightMode::Hold,
            FlightMode::Mission,
            FlightMode::Rtl,
            FlightMode::Mission
        ],
        "Mission, Return, then back to the user's Mission mode after the landing disarm"
    );
    assert_eq!(s.m.state(), MissionState::Complete);
    assert_eq!(s.m.current_seq(), 4);
    assert!(
        s.state.pos_ned_m.norm() < 1e-3,
        "landed at home: {:?}",
        s.state.pos_ned_m
    );
}

#[test]
fn waypoint_hold_time_and_reached_radius() {
    let mut s = Sim::new(params());
    let mut w = wp(10.0, 0.0, 5.0);
    w.params = [3.0, 0.0, 0.0, NAN]; // hold 3 s, NAV_ACC_RAD (2 m)
    s.load(&[w, wp(10.0, 10.0, 5.0)]);
    s.start();
    let mut arrived = None;
    s.run_until(60.0, |s| {
        let p = s.state.pos_ned_m;
        if arrived.is_none() && (p.x - 10.0).hypot(p.y) <= 2.0 && (p.z + 5.0).abs() <= 0.8 {
            arrived = Some(s.t);
        }
        s.m.state() == MissionState::Complete
    })
    .expect("completes");
    let (t_reached, p) = s.event_at(MissionEvent::Reached(0)).unwrap();
    let held = t_reached - arrived.unwrap();
    assert!((held - 3.0).abs() <= 2.0 * DT + 1e-6, "held 3 s: {held}");
    assert!(
        (p.x - 10.0).hypot(p.y) <= 2.0,
        "within NAV_ACC_RAD when reached"
    );
    // Complete in Mission mode: the vehicle holds at the last waypoint.
    s.run(5.0);
    assert_eq!(s.c.mode(), FlightMode::Mission);
    assert!((s.state.pos_ned_m - Vec3::new(10.0, 10.0, -5.0)).norm() < 1e-3);
}

#[test]
fn golden_takeoff_loiter_land() {
    let mut s = Sim::new(params());
    s.load(&[
        item(
            cmd::NAV_TAKEOFF,
            ItemFrame::AboveHome,
            [0.0, 0.0, 0.0, NAN],
            None,
            6.0,
        ),
        item(
            cmd::NAV_LOITER_TIME,
            ItemFrame::Local,
            [2.0, 0.0, 0.0, 0.0],
            Some([8.0, -4.0]),
            -6.0,
        ),
        item(
            cmd::NAV_DELAY,
            ItemFrame::Mission,
            [1.5, -1.0, -1.0, -1.0],
            Some([0.0, 0.0]),
            0.0,
        ),
        item(
            cmd::NAV_LAND,
            ItemFrame::AboveHome,
            [0.0, 0.0, 0.0, NAN],
            Some([8.0, 0.0]),
            0.0,
        ),
    ]);
    s.start();
    s.run_until(120.0, |s| !s.c.armed())
        .expect("lands and disarms");
    use MissionEvent::*;
    assert_eq!(
        s.events(),
        vec![
            Current(0),
            Reached(0),
            Current(1),
            Reached(1),
            Current(2),
            Reached(2),
            Current(3),
            Reached(3),
            Finished
        ]
    );
    let (t0, p0) = s.event_at(Reached(0)).unwrap();
    assert!(p0.x.hypot(p0.y) < 0.01, "vertical takeoff: {p0:?}");
    assert!((-p0.z - 6.0).abs() <= 0.8 + 1e-6);
    let (t1, p1) = s.event_at(Reached(1)).unwrap();
    assert!((p1.x - 8.0).hypot(p1.y + 4.0) <= 2.0 + 1e-6);
    let (t2, _) = s.event_at(Reached(2)).unwrap();
    assert!(
        (t2 - t1 - 1.5).abs() <= 2.0 * DT + 1e-6,
        "NAV_DELAY 1.5 s: {}",
        t2 - t1
    );
    assert!(t1 - t0 > 2.0, "loitered 2 s at the loiter point");
    let (_, p3) = s.event_at(Reached(3)).unwrap();
    assert!(
        (p3 - Vec3::new(8.0, 0.0, 0.0)).norm() < 1e-3,
        "landed at the land point: {p3:?}"
    );
    assert_eq!(s.m.state(), MissionState::Complete);
}

#[test]
fn do_jump_repeats_then_continues() {
    let mut s = Sim::new(params());
    s.load(&[
        wp(0.0, 0.0, 5.0),
        wp(5.0, 0.0, 5.0),
        jump(0.0, 2.0),
        wp(5.0, 5.0, 5.0),
    ]);
    s.start();
    s.run_until(200.0, |s| s.m.state() == MissionState::Complete)
        .expect("completes");
    // Items 0 and 1 three times (first pass + 2 jumps), then 3; DO_JUMP is not "reached".
    assert_eq!(s.reached(), vec![0, 1, 0, 1, 0, 1, 3]);
    let currents: Vec<u16> = s
        .events()
        .iter()
        .filter_map(|e| match e {
            MissionEvent::Current(k) => Some(*k),
            _ => None,
        })
        .collect();
    assert_eq!(currents, vec![0, 1, 2, 0, 1, 2, 0, 1, 2, 3]);
}

#[test]
fn change_speed_limits_the_following_legs() {
    let mut s = Sim::new(params());
    s.load(&[
        wp(0.0, 0.0, 5.0),
        speed(2.0),
        wp(30.0, 0.0, 5.0),
        speed(-2.0),
        wp(60.0, 0.0, 5.0),
    ]);
    s.start();
    let (mut v_slow, mut v_fast): (Real, Real) = (0.0, 0.0);
    s.run_until(200.0, |s| {
        let v = s.state.vel_ned_m_s.xy().norm();
        match s.m.current_seq() {
            2 => v_slow = v_slow.max(v),
            4 => v_fast = v_fast.max(v),
            _ => {}
        }
        s.m.state() == MissionState::Complete
    })
    .expect("completes");
    assert!(
        v_slow <= 2.0 + 1e-6 && v_slow > 1.9,
        "DO_CHANGE_SPEED 2 m/s: {v_slow}"
    );
    assert!(
        v_fast > 4.5 && v_fast <= 5.0 + 1e-6,
        "-2: back to MPC_XY_CRUISE: {v_fast}"
    );
    assert_eq!(
        s.reached(),
        vec![0, 1, 2, 3, 4],
        "DO_CHANGE_SPEED is reported reached"
    );
}

#[test]
fn pause_resume_and_restart_after_completion() {
    let mut s = Sim::new(params());
    s.load(&[wp(0.0, 0.0, 5.0), wp(40.0, 0.0, 5.0), wp(40.0, 10.0, 5.0)]);
    s.start();
    s.run_until(60.0, |s| s.m.current_seq() == 1).unwrap();
    s.run(2.0);
    // Leave Mission part-way: paused, the current item kept.
    s.request(Request::SetMode(FlightMode::Hold)).unwrap();
    s.run(3.0);
    assert_eq!(s.m.state(), MissionState::Paused);
    assert_eq!(s.m.current_seq(), 1);
    let x_hold = s.state.pos_ned_m.x;
    assert!(x_hold > 1.0 && x_hold < 39.0, "stopped part-way: {x_hold}");
    // Resume: flies on to item 1, not back to item 0.
    s.request(Request::SetMode(FlightMode::Mission)).unwrap();
    s.run_until(60.0, |s| s.m.state() == MissionState::Complete)
        .expect("completes after resuming");
    assert_eq!(s.reached(), vec![0, 1, 2]);
    // Re-entering Mission after completion restarts at item 0.
    s.request(Request::SetMode(FlightMode::Hold)).unwrap();
    s.step();
    s.request(Request::SetMode(FlightMode::Mission)).unwrap();
    s.step();
    assert_eq!(s.m.current_seq(), 0);
    assert_eq!(s.m.state(), MissionState::Active);
}

#[test]
fn set_current_and_autocontinue() {
    let mut s = Sim::new(params());
    let mut stop = wp(10.0, 0.0, 5.0);
    stop.autocontinue = false;
    s.load(&[wp(0.0, 0.0, 5.0), stop, wp(10.0, 10.0, 5.0)]);
    assert_eq!(s.m.set_current(3, false), Err(ItemError::InvalidSequence));
    assert_eq!(s.m.current_seq(), 0);
    s.start();
    s.run_until(60.0, |s| s.reached().contains(&1)).unwrap();
    s.run(10.0);
    assert_eq!(s.m.current_seq(), 1, "autocontinue 0: stays at item 1");
    assert_eq!(s.m.state(), MissionState::Active);
    assert!((s.state.pos_ned_m - Vec3::new(10.0, 0.0, -5.0)).norm() < 1e-3);
    s.m.set_current(2, false).unwrap();
    s.run_until(60.0, |s| s.m.state() == MissionState::Complete)
        .expect("set current moves on");
    s.run(10.0);
    assert!((s.state.pos_ned_m - Vec3::new(10.0, 10.0, -5.0)).norm() < 1e-3);
}

#[test]
fn nothing_flies_while_disarmed_and_clearing_in_flight_holds() {
    let mut s = Sim::new(params());
    s.load(&[wp(0.0, 0.0, 5.0), wp(30.0, 0.0, 5.0)]);
    s.request(Request::SetMode(FlightMode::Mission)).unwrap();
    s.run(3.0);
    assert_eq!(
        s.m.state(),
        MissionState::NotStarted,
        "Mission mode disarmed: waits"
    );
    assert_eq!(s.state.pos_ned_m, Vec3::zeros());
    s.request(Request::Arm { force: false }).unwrap();
    s.run_until(60.0, |s| s.m.current_seq() == 1).unwrap();
    s.run(2.0);
    s.m.clear();
    s.run(3.0);
    assert_eq!(
        s.c.mode(),
        FlightMode::Hold,
        "mission cleared in flight: Hold"
    );
    assert_eq!(s.m.state(), MissionState::NoMission);
    assert!(s.c.armed() && !s.c.landed());
}

#[test]
fn new_mission_in_flight_starts_at_item_zero() {
    let mut s = Sim::new(params());
    s.load(&[wp(0.0, 0.0, 5.0), wp(30.0, 0.0, 5.0)]);
    s.start();
    s.run_until(60.0, |s| s.m.current_seq() == 1).unwrap();
    s.load(&[wp(-10.0, 0.0, 8.0)]);
    s.run_until(60.0, |s| s.m.state() == MissionState::Complete)
        .expect("flies the new mission");
    s.run(10.0);
    assert!((s.state.pos_ned_m - Vec3::new(-10.0, 0.0, -8.0)).norm() < 1e-3);
}
