//! Mission items beyond waypoints (docs/mission-items.md): validation codes of each, and each
//! flown through the commander by the synthetic vehicle of tests/common (loiter unlimited and to
//! altitude, CONDITION_DELAY, ROI, DO_SET_HOME, camera triggering, RTL_TYPE 1 via DO_LAND_START).
// The mission executor's tests: built with the feature `mission` (default on).
#![cfg(feature = "mission")]

use firmware::commander::*;
use firmware::mission::*;
use firmware::params::ParamId;
use firmware::{Real, Vec3};

mod common;
use common::mission_sim::{item, params, wp, Sim, NAN};
use common::params_with;

fn mission_item(command: u16, params: [Real; 4]) -> ItemInput {
    item(command, ItemFrame::Mission, params, Some([0.0, 0.0]), 0.0)
}

fn at(command: u16, params: [Real; 4], ne: Option<[Real; 2]>, alt: Real) -> ItemInput {
    item(command, ItemFrame::AboveHome, params, ne, alt)
}

fn takeoff(alt: Real) -> ItemInput {
    at(cmd::NAV_TAKEOFF, [NAN; 4], None, alt)
}

fn land_at(n: Real, e: Real) -> ItemInput {
    at(cmd::NAV_LAND, [NAN; 4], Some([n, e]), 0.0)
}

fn parse(i: ItemInput) -> Result<MissionItem, ItemError> {
    MissionItem::parse(&i)
}

#[test]
fn validation_of_the_new_items() {
    let here = None;
    // Accepted.
    for i in [
        at(cmd::NAV_LOITER_UNLIM, [NAN; 4], Some([5.0, 5.0]), 10.0),
        at(cmd::NAV_LOITER_UNLIM, [NAN; 4], here, NAN),
        at(cmd::NAV_LOITER_TO_ALT, [0.0; 4], here, 20.0),
        mission_item(cmd::CONDITION_DELAY, [3.0, NAN, NAN, NAN]),
        mission_item(cmd::DO_LAND_START, [NAN; 4]),
        mission_item(cmd::DO_SET_HOME, [1.0, NAN, NAN, NAN]),
        at(cmd::DO_SET_HOME, [0.0; 4], Some([3.0, 4.0]), 0.0),
        at(cmd::DO_SET_ROI_LOCATION, [NAN; 4], Some([10.0, 0.0]), 0.0),
        at(cmd::DO_SET_ROI_LOCATION, [NAN; 4], Some([10.0, 0.0]), NAN),
        mission_item(cmd::DO_SET_ROI_NONE, [NAN; 4]),
        at(cmd::DO_SET_ROI, [3.0, NAN, NAN, NAN], Some([1.0, 1.0]), 0.0),
        mission_item(cmd::DO_SET_ROI, [0.0, NAN, NAN, NAN]),
        mission_item(cmd::DO_SET_CAM_TRIGG_DIST, [5.0, 0.0, 1.0, NAN]),
        mission_item(cmd::IMAGE_START_CAPTURE, [0.0, 2.0, 0.0, NAN]),
        mission_item(cmd::IMAGE_STOP_CAPTURE, [0.0, NAN, NAN, NAN]),
        mission_item(2500, [0.0; 4]),
        mission_item(205, [0.0; 4]),
        mission_item(1000, [0.0; 4]),
    ] {
        assert!(parse(i).is_ok(), "{i:?}");
    }
    let err = |i| parse(i).unwrap_err();
    // PX4 parses neither NAV_LOITER_TURNS nor CONDITION_YAW in a mission; a multicopter does
    // not transition: MAV_MISSION_UNSUPPORTED.
    for c in [
        cmd::NAV_LOITER_TURNS,
        cmd::CONDITION_YAW,
        cmd::DO_VTOL_TRANSITION,
    ] {
        assert_eq!(
            err(mission_item(c, [3.0, 0.0, 0.0, 0.0])),
            ItemError::Unsupported
        );
    }
    // Bad parameters.
    let bad = [
        (at(cmd::NAV_LOITER_TO_ALT, [0.0; 4], here, NAN), 7),
        (
            at(cmd::NAV_LOITER_UNLIM, [NAN; 4], Some([NAN, 1.0]), 5.0),
            5,
        ),
        (mission_item(cmd::CONDITION_DELAY, [-1.0, NAN, NAN, NAN]), 1),
        (mission_item(cmd::CONDITION_DELAY, [NAN; 4]), 1),
        (at(cmd::DO_SET_ROI_LOCATION, [NAN; 4], here, 0.0), 5),
        (
            at(
                cmd::DO_SET_ROI_LOCATION,
                [NAN; 4],
                Some([1.0, 1.0]),
                Real::INFINITY,
            ),
            7,
        ),
        (mission_item(cmd::DO_SET_ROI, [7.0, NAN, NAN, NAN]), 1),
        (at(cmd::DO_SET_HOME, [0.0; 4], here, 0.0), 5),
        (
            mission_item(cmd::DO_SET_CAM_TRIGG_DIST, [-5.0, 0.0, 0.0, NAN]),
            1,
        ),
        (
            mission_item(cmd::IMAGE_START_CAPTURE, [0.0, -1.0, 0.0, NAN]),
            2,
        ),
        (
            mission_item(cmd::IMAGE_START_CAPTURE, [0.0, 1.0, 2.5, NAN]),
            3,
        ),
    ];
    for (i, p) in bad {
        assert_eq!(err(i), ItemError::InvalidParam(p), "{i:?}");
    }
    // A positional item without coordinates.
    let roi = mission_item(cmd::DO_SET_ROI_LOCATION, [NAN; 4]);
    assert_eq!(err(roi), ItemError::UnsupportedFrame);
}

#[test]
fn loiter_unlimited_holds_until_set_current() {
    let mut s = Sim::new(params());
    s.load(&[
        takeoff(10.0),
        at(cmd::NAV_LOITER_UNLIM, [NAN; 4], Some([10.0, 0.0]), 10.0),
        wp(0.0, 10.0, 10.0),
    ]);
    s.start();
    s.run_until(60.0, |s| s.m.current_seq() == 1).unwrap();
    s.run(40.0);
    let p = s.state.pos_ned_m;
    assert_eq!(s.m.current_seq(), 1, "still loitering after 40 s");
    assert!((p.x - 10.0).hypot(p.y) < 1.0, "at the loiter point: {p:?}");
    assert!(
        !s.reached().contains(&1),
        "an unlimited loiter is never reached"
    );
    s.m.set_current(2, false).unwrap();
    s.run_until(60.0, |s| s.reached().contains(&2))
        .expect("moves on after MISSION_SET_CURRENT");
}

#[test]
fn loiter_to_alt_and_condition_delay() {
    let mut s = Sim::new(params());
    s.load(&[
        takeoff(5.0),
        at(cmd::NAV_LOITER_TO_ALT, [0.0; 4], None, 15.0),
        mission_item(cmd::CONDITION_DELAY, [4.0, NAN, NAN, NAN]),
        wp(10.0, 0.0, 15.0),
    ]);
    s.start();
    s.run_until(90.0, |s| s.reached().contains(&3)).unwrap();
    let (_, p1) = s.event_at(MissionEvent::Reached(1)).unwrap();
    assert!(
        (-p1.z - 15.0).abs() <= 0.8 + 1e-6,
        "loiter to alt: {}",
        -p1.z
    );
    assert!(p1.x.hypot(p1.y) < 0.5, "climbed where it was: {p1:?}");
    let (t1, _) = s.event_at(MissionEvent::Reached(1)).unwrap();
    let (t2, p2) = s.event_at(MissionEvent::Reached(2)).unwrap();
    assert!(
        (t2 - t1 - 4.0).abs() < 0.1,
        "CONDITION_DELAY 4 s: {}",
        t2 - t1
    );
    assert!(p2.x.hypot(p2.y) < 0.5, "held during the delay: {p2:?}");
}

#[test]
fn roi_items_and_set_home() {
    let mut s = Sim::new(params());
    s.load(&[
        takeoff(10.0),
        at(cmd::DO_SET_ROI_LOCATION, [NAN; 4], Some([0.0, 50.0]), 0.0),
        wp(10.0, 0.0, 10.0),
        mission_item(cmd::DO_SET_HOME, [1.0, NAN, NAN, NAN]),
        mission_item(cmd::DO_SET_ROI_NONE, [NAN; 4]),
        wp(10.0, 10.0, 10.0),
    ]);
    let home0 = s.c.home_ned_m();
    s.start();
    // At the waypoint, during its hold (the DO items after it run in the same update).
    s.run_until(60.0, |s| {
        let p = s.state.pos_ned_m;
        s.m.current_seq() == 2 && (p.x - 10.0).hypot(p.y) < 1.0
    })
    .unwrap_or_else(|| {
        panic!(
            "{:?} {:?} {:?}",
            s.m.current_seq(),
            s.state.pos_ned_m,
            s.events()
        )
    });
    let roi = s.c.roi_ned_m().expect("ROI set by the mission");
    assert!((roi - Vec3::new(0.0, 50.0, 0.0)).norm() < 1e-9, "{roi:?}");
    let yaw = firmware::so3::yaw_of(&s.state.rot_frd_to_ned);
    let want = (50.0 as Real).atan2(-10.0);
    assert!(
        firmware::so3::wrap_pi(yaw - want).abs() < 0.1,
        "heading toward the ROI at the waypoint: {yaw} vs {want}"
    );
    s.run_until(60.0, |s| s.reached().contains(&5)).unwrap();
    assert_eq!(s.c.roi_ned_m(), None, "ROI cleared");
    let home = s.c.home_ned_m().unwrap();
    assert_ne!(Some(home), home0);
    assert!(
        (home.x - 10.0).abs() < 1.0 && home.z < -9.0,
        "home moved: {home:?}"
    );
}

#[test]
fn camera_interval_and_distance_triggers() {
    let mut s = Sim::new(params());
    s.load(&[
        takeoff(10.0),
        mission_item(cmd::IMAGE_START_CAPTURE, [0.0, 1.0, 3.0, NAN]),
        at(cmd::NAV_LOITER_TIME, [5.0, NAN, NAN, NAN], None, NAN),
        mission_item(cmd::DO_SET_CAM_TRIGG_DIST, [5.0, 0.0, 1.0, NAN]),
        wp(20.0, 0.0, 10.0),
        mission_item(cmd::DO_SET_CAM_TRIGG_DIST, [0.0, 0.0, 0.0, NAN]),
        wp(20.0, 20.0, 10.0),
    ]);
    s.start();
    s.run_until(120.0, |s| s.reached().contains(&6)).unwrap();
    let shots: Vec<(Real, u32, Vec3)> = s
        .log
        .iter()
        .filter_map(|(t, e, p)| match e {
            MissionEvent::CameraTrigger(k) => Some((*t, *k, *p)),
            _ => None,
        })
        .collect();
    let seqs: Vec<u32> = shots.iter().map(|x| x.1).collect();
    assert_eq!(
        seqs,
        (0..seqs.len() as u32).collect::<Vec<_>>(),
        "seq counts up"
    );
    // Interval: 3 pictures 1 s apart.
    let dt: Vec<Real> = shots.windows(2).take(2).map(|w| w[1].0 - w[0].0).collect();
    assert!(
        dt.iter().all(|d| (d - 1.0).abs() < 0.05),
        "interval: {dt:?}"
    );
    // Distance: one at once, then one per 5 m over the 20 m leg; none on the last leg.
    let dist: Vec<Vec3> = shots[3..].iter().map(|x| x.2).collect();
    // (at 0, 5, 10, 15 m: the waypoint is reached within its 1 m radius before 20 m)
    assert_eq!(dist.len(), 4, "1 + 15 m / 5 m: {dist:?}");
    for w in dist.windows(2) {
        let d = (w[1].x - w[0].x).hypot(w[1].y - w[0].y);
        assert!((5.0..5.5).contains(&d), "spacing {d}");
    }
    assert!(dist.iter().all(|p| p.y.abs() < 0.5), "not on the last leg");
}

fn landing_mission() -> Vec<ItemInput> {
    vec![
        takeoff(10.0),
        wp(30.0, 0.0, 10.0),
        wp(30.0, 30.0, 10.0),
        mission_item(cmd::DO_LAND_START, [NAN; 4]),
        wp(-20.0, -20.0, 8.0),
        land_at(-20.0, -20.0),
    ]
}

#[test]
fn rtl_type_1_flies_the_mission_landing() {
    let mut s = Sim::new(params_with(&[
        (ParamId::RtlReturnAlt, 15.0),
        (ParamId::RtlDescendAlt, 5.0),
        (ParamId::RtlType, 1.0),
    ]));
    s.load(&landing_mission());
    assert_eq!(s.m.land_start_index(), Some(3));
    s.start();
    s.run_until(60.0, |s| s.reached().contains(&1)).unwrap();
    s.request(Request::ReturnToLaunch).unwrap();
    s.run(0.1);
    assert_eq!(
        s.c.mode(),
        FlightMode::Mission,
        "RTL_TYPE 1 flies the mission landing"
    );
    assert_eq!(s.m.current_seq(), 4, "from DO_LAND_START (done at once) on");
    let after_rtl = s
        .log
        .iter()
        .rev()
        .take(4)
        .map(|(_, e, _)| *e)
        .collect::<Vec<_>>();
    assert!(
        after_rtl.contains(&MissionEvent::Current(3)),
        "{after_rtl:?}"
    );
    s.run_until(120.0, |s| !s.c.armed())
        .expect("lands and disarms");
    let p = s.state.pos_ned_m;
    assert!(
        (p.x + 20.0).hypot(p.y + 20.0) < 1.0,
        "landed at the mission landing: {p:?}"
    );
    assert!(!s.reached().contains(&2), "item 2 skipped");
}

#[test]
fn rtl_type_0_and_no_landing_go_home() {
    for (rtl_type, items) in [
        (0.0, landing_mission()),
        (
            1.0,
            vec![takeoff(10.0), wp(30.0, 0.0, 10.0), wp(30.0, 30.0, 10.0)],
        ),
    ] {
        let mut s = Sim::new(params_with(&[
            (ParamId::RtlReturnAlt, 15.0),
            (ParamId::RtlType, rtl_type),
        ]));
        s.load(&items);
        s.start();
        s.run_until(60.0, |s| s.reached().contains(&1)).unwrap();
        s.request(Request::ReturnToLaunch).unwrap();
        s.run(0.1);
        assert_eq!(s.c.mode(), FlightMode::Rtl, "RTL_TYPE {rtl_type}");
        s.run_until(150.0, |s| !s.c.armed())
            .expect("lands and disarms");
        let p = s.state.pos_ned_m;
        assert!(p.x.hypot(p.y) < 1.0, "landed at home: {p:?}");
    }
}

#[test]
fn camera_backlog_is_bounded() {
    use firmware::mission::CAMERA_MAX_TRIGGERS_PER_UPDATE as MAX;
    let mut s = Sim::new(params());
    s.load(&[
        takeoff(5.0),
        mission_item(cmd::IMAGE_START_CAPTURE, [0.0, 0.1, 0.0, NAN]),
        at(cmd::NAV_LOITER_TIME, [2.0, NAN, NAN, NAN], None, NAN),
    ]);
    s.start();
    s.run_until(60.0, |s| s.reached().contains(&2)).unwrap();
    // A long step (10 s of 0.1 s pictures due at once): at most MAX now, none queued after.
    let before = s.log.len();
    s.t += 10.0;
    s.step();
    s.step();
    let shots = s.log[before..]
        .iter()
        .filter(|(_, e, _)| matches!(e, MissionEvent::CameraTrigger(_)))
        .count() as u32;
    assert!(
        (1..=MAX + 1).contains(&shots),
        "{shots} pictures after a 10 s gap"
    );
}
