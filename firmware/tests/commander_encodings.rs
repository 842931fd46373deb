//! Commander tests: mode names, the land detector and the event queue (the MAVLink encodings are
//! tested in `sitl::mavlink::px4`).

use firmware::commander::*;
use firmware::{Real, Vec3};

mod common;
use common::commander_sim::Sim;

#[test]
fn mode_names() {
    for m in FlightMode::ALL {
        assert_eq!(FlightMode::from_name(m.name()), Some(m));
        assert_eq!(FlightMode::from_name(m.px4_name()), Some(m));
    }
    assert_eq!(FlightMode::from_name("loiter"), Some(FlightMode::Hold));
    assert_eq!(FlightMode::from_name("RTL"), Some(FlightMode::Rtl));
    assert_eq!(FlightMode::from_name("nonsense"), None);
}

#[test]
fn land_detector_thrust_only() {
    let mut d = LandDetector::new();
    let hover = LandDetectorInput {
        vel_ned_m_s: Vec3::zeros(),
        alt_above_ground_m: None,
        thrust_to_weight: 1.0,
    };
    let resting = LandDetectorInput {
        thrust_to_weight: 0.1,
        ..hover
    };
    assert!(d.landed());
    assert!(!d.update(0.0, &hover), "hovering still: in the air");
    assert!(!d.update(0.1, &resting));
    assert!(!d.update(0.5, &resting));
    assert!(
        d.update(0.6, &resting),
        "landed after 0.5 s of ground contact"
    );
    let moving = LandDetectorInput {
        vel_ned_m_s: Vec3::new(0.0, 0.0, 0.5),
        ..resting
    };
    assert!(!d.update(0.7, &moving));
    let unknown = LandDetectorInput {
        thrust_to_weight: Real::NAN,
        ..hover
    };
    assert!(
        !LandDetector::ground_contact(&unknown),
        "unknown thrust and height: not landed"
    );
    let on_ground = LandDetectorInput {
        alt_above_ground_m: Some(0.0),
        ..unknown
    };
    assert!(LandDetector::ground_contact(&on_ground));
    let hovering_low = LandDetectorInput {
        alt_above_ground_m: Some(0.1),
        ..hover
    };
    assert!(
        !LandDetector::ground_contact(&hovering_low),
        "full thrust near the ground: flying"
    );
}

#[test]
fn event_queue_keeps_the_newest() {
    let mut s = Sim::new();
    s.drain();
    let mut c = s.c.clone();
    let ctx = s.ctx();
    for _ in 0..6 {
        c.request(s.t, Request::Arm { force: false }, &ctx).unwrap();
        c.request(s.t, Request::Disarm { force: false }, &ctx)
            .unwrap();
    }
    assert!(c.events_dropped() > 0);
    let mut n = 0;
    let mut last = None;
    while let Some(e) = c.pop_event() {
        n += 1;
        last = Some(e);
    }
    assert_eq!(n, EVENT_QUEUE_LEN);
    assert_eq!(last, Some(Event::Disarmed(DisarmReason::Command)));
}
