//! Mission tests: upload-time validation (which [`ItemError`] each bad item gets; the link's
//! MAV_MISSION_* codes are tested in `sitl::mavlink::px4`).
// The mission executor's tests: built with the feature `mission` (default on).
#![cfg(feature = "mission")]

use firmware::mission::*;
use firmware::Real;

mod common;
use common::mission_sim::{item, jump, speed, wp, NAN};

#[test]
fn validation_codes() {
    let parse = |i: ItemInput| MissionItem::parse(&i);
    let ok = wp(1.0, 2.0, 3.0);
    assert!(parse(ok).is_ok());
    let err = |i: ItemInput| parse(i).unwrap_err();
    // Unsupported command (MAV_CMD_NAV_LOITER_TURNS 18, PX4 does not parse it) -> UNSUPPORTED 3.
    assert_eq!(err(ItemInput { command: 18, ..ok }), ItemError::Unsupported);
    // A waypoint without coordinates frame -> UNSUPPORTED_FRAME 2.
    assert_eq!(
        err(ItemInput {
            frame: ItemFrame::Mission,
            ..ok
        }),
        ItemError::UnsupportedFrame
    );
    // NaN / infinite coordinates -> INVALID_PARAM5_X 10, PARAM6_Y 11, PARAM7 12.
    assert_eq!(
        err(ItemInput {
            ne_m: Some([NAN, 2.0]),
            ..ok
        }),
        ItemError::InvalidParam(5)
    );
    assert_eq!(
        err(ItemInput {
            ne_m: Some([1.0, Real::INFINITY]),
            ..ok
        }),
        ItemError::InvalidParam(6)
    );
    assert_eq!(err(ItemInput { z: NAN, ..ok }), ItemError::InvalidParam(7));
    // lat = lon = 0 (no horizontal position) for a waypoint -> PARAM5_X.
    assert_eq!(
        err(ItemInput { ne_m: None, ..ok }),
        ItemError::InvalidParam(5)
    );
    // ... but "here" for takeoff and land.
    assert!(parse(item(
        cmd::NAV_TAKEOFF,
        ItemFrame::AboveHome,
        [NAN; 4],
        None,
        5.0
    ))
    .is_ok());
    assert!(parse(item(
        cmd::NAV_LAND,
        ItemFrame::AboveHome,
        [NAN; 4],
        None,
        NAN
    ))
    .is_ok());
    // Negative hold time, negative acceptance radius -> PARAM1, PARAM2.
    assert_eq!(
        err(ItemInput {
            params: [-1.0, 0.0, 0.0, 0.0],
            ..ok
        }),
        ItemError::InvalidParam(1)
    );
    assert_eq!(
        err(ItemInput {
            params: [0.0, -3.0, 0.0, 0.0],
            ..ok
        }),
        ItemError::InvalidParam(2)
    );
    // DO_CHANGE_SPEED with a bad speed -> PARAM2; NAV_DELAY by time of day -> PARAM1.
    assert_eq!(err(speed(-5.0)), ItemError::InvalidParam(2));
    assert_eq!(err(speed(NAN)), ItemError::InvalidParam(2));
    assert_eq!(
        err(item(
            cmd::NAV_DELAY,
            ItemFrame::Mission,
            [-1.0, 12.0, 0.0, 0.0],
            Some([0.0, 0.0]),
            0.0
        )),
        ItemError::InvalidParam(1)
    );
    // DO_JUMP: non-integer target or repeat.
    assert_eq!(err(jump(1.5, 1.0)), ItemError::InvalidParam(1));
    assert_eq!(err(jump(1.0, -2.0)), ItemError::InvalidParam(2));
    assert!(parse(jump(0.0, -1.0)).is_ok(), "-1: forever");
    // Camera: IMAGE_START_CAPTURE of one picture, a camera trigger, not navigation.
    let photo = parse(item(
        2000,
        ItemFrame::Mission,
        [0.0, 0.0, 1.0, NAN],
        Some([0.0, 0.0]),
        NAN,
    ))
    .unwrap();
    assert_eq!(
        photo,
        MissionItem::Camera(CameraCommand::StartCapture {
            interval_s: 0.0,
            count: Some(1)
        })
    );
    assert!(!photo.is_nav());

    // Whole-mission checks: jump targets.
    let mut plan = MissionPlan::new();
    plan.push(parse(ok).unwrap(), true).unwrap();
    plan.push(parse(jump(5.0, 1.0)).unwrap(), true).unwrap();
    assert_eq!(
        plan.validate(),
        Err((1, ItemError::InvalidParam(1))),
        "target out of range"
    );
    let mut plan = MissionPlan::new();
    plan.push(parse(ok).unwrap(), true).unwrap();
    plan.push(parse(jump(1.0, 1.0)).unwrap(), true).unwrap();
    assert_eq!(
        plan.validate(),
        Err((1, ItemError::InvalidParam(1))),
        "jump to itself"
    );

    // Capacity.
    let mut plan = MissionPlan::new();
    for _ in 0..MISSION_CAPACITY {
        plan.push(parse(ok).unwrap(), true).unwrap();
    }
    assert_eq!(plan.push(parse(ok).unwrap(), true), Err(ItemError::NoSpace));
    for e in [
        ItemError::Error,
        ItemError::UnsupportedFrame,
        ItemError::Unsupported,
        ItemError::NoSpace,
        ItemError::InvalidParam(1),
        ItemError::InvalidParam(7),
        ItemError::InvalidSequence,
        ItemError::Cancelled,
    ] {
        assert!(e.reason().len() <= 30, "{e:?}");
    }
}

#[test]
fn new_mission_is_empty() {
    let m = Mission::new();
    assert_eq!(m.state(), MissionState::NoMission);
    assert!(!m.is_valid());
}
