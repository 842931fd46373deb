//! Commander: region of interest (DO_SET_ROI_LOCATION / NONE) and DO_CHANGE_SPEED
//! (docs/commands.md), on the perfect-tracking commander simulation.

use firmware::commander::*;
use firmware::so3;
use firmware::{Real, Vec3};

mod common;
use common::commander_sim::Sim;

fn yaw_err(a: Real, b: Real) -> Real {
    so3::wrap_pi(a - b).abs()
}

#[test]
fn hold_yaws_toward_the_roi_and_keeps_the_heading_when_cleared() {
    let mut s = Sim::new();
    s.take_off();
    let p = s.state.pos_ned_m;
    // ROI 20 m east: heading +pi/2.
    s.request(Request::SetRoi {
        roi_ned_m: Some(Vec3::new(p.x, p.y + 20.0, 0.0)),
    })
    .unwrap();
    assert_eq!(s.c.roi_ned_m(), Some(Vec3::new(p.x, p.y + 20.0, 0.0)));
    s.run(8.0);
    let yaw = s.track().yaw_rad;
    assert!(yaw_err(yaw, so3::PI / 2.0) < 0.02, "yaw {yaw}");
    // A non-finite ROI is refused and changes nothing.
    s.refused(
        Request::SetRoi {
            roi_ned_m: Some(Vec3::new(Real::NAN, 0.0, 0.0)),
        },
        Refusal::InvalidParameter,
    );
    assert!(s.c.roi_ned_m().is_some());
    // Cleared: the heading stays east.
    s.request(Request::SetRoi { roi_ned_m: None }).unwrap();
    s.run(3.0);
    assert!(yaw_err(s.track().yaw_rad, so3::PI / 2.0) < 0.02);
    assert!(s.c.roi_yaw_rad(&s.state.pos_ned_m).is_none());
}

#[test]
fn roi_bearing_is_held_within_one_metre() {
    let mut s = Sim::new();
    s.request(Request::SetRoi {
        roi_ned_m: Some(Vec3::new(10.0, 0.0, 0.0)),
    })
    .unwrap();
    let y = s.c.roi_yaw_rad(&Vec3::new(0.0, 0.0, -3.0)).unwrap();
    assert!(yaw_err(y, 0.0) < 1e-12);
    let y = s.c.roi_yaw_rad(&Vec3::new(10.0, 5.0, -3.0)).unwrap();
    assert!(yaw_err(y, -so3::PI / 2.0) < 1e-12);
    assert!(s.c.roi_yaw_rad(&Vec3::new(10.5, 0.0, -3.0)).is_none());
}

#[test]
fn change_speed_sets_the_reposition_speed_and_ends_with_the_mode() {
    let mut s = Sim::new();
    s.take_off();
    let p = s.state.pos_ned_m;
    s.request(Request::Reposition {
        pos_ned_m: Vec3::new(p.x + 60.0, p.y, p.z),
        yaw_rad: None,
        speed_m_s: None,
    })
    .unwrap();
    s.run(8.0);
    let cruise = s.params.mpc_xy_cruise_m_s();
    let v = s.track().vel_ned_m_s.x;
    assert!((v - cruise).abs() < 0.05, "cruise {v}");
    s.request(Request::ChangeSpeed {
        speed_m_s: Some(2.0),
    })
    .unwrap();
    assert_eq!(s.c.speed_override_m_s(), Some(2.0));
    s.run(4.0);
    let v = s.track().vel_ned_m_s.x;
    assert!((v - 2.0).abs() < 0.05, "after DO_CHANGE_SPEED {v}");
    // Out of range: refused, the speed stays.
    for bad in [0.0, -1.0, Real::NAN, 1000.0] {
        s.refused(
            Request::ChangeSpeed {
                speed_m_s: Some(bad),
            },
            Refusal::InvalidParameter,
        );
    }
    assert_eq!(s.c.speed_override_m_s(), Some(2.0));
    // A mode change ends the override.
    s.request(Request::SetMode(FlightMode::Rtl)).unwrap();
    assert_eq!(s.c.speed_override_m_s(), None);
}

#[test]
fn mission_legs_yaw_toward_the_roi_over_their_own_heading() {
    let mut s = Sim::new();
    s.take_off();
    let p = s.state.pos_ned_m;
    s.mission_valid = true;
    s.c.set_mission_target(Some(NavTarget {
        pos_ned_m: Vec3::new(p.x + 30.0, p.y, p.z),
        yaw_rad: Some(0.0),
        speed_m_s: None,
        land: false,
    }))
    .unwrap();
    s.request(Request::SetMode(FlightMode::Mission)).unwrap();
    // ROI to the west of the whole leg: heading pi (the item's yaw 0 is overridden).
    s.request(Request::SetRoi {
        roi_ned_m: Some(Vec3::new(p.x, p.y - 50.0, 0.0)),
    })
    .unwrap();
    s.run(3.0);
    let pos = s.state.pos_ned_m;
    let want = nalgebra::RealField::atan2(p.y - 50.0 - pos.y, p.x - pos.x);
    let yaw = s.track().yaw_rad;
    // The bearing turns as the vehicle flies the leg; the shaped heading follows it a little
    // behind (0.07 rad measured here), far from the item's own heading 0.
    assert!(yaw_err(yaw, want) < 0.1, "yaw {yaw} want {want}");
    assert!(
        yaw_err(yaw, 0.0) > 1.5,
        "the item's heading won over the ROI: {yaw}"
    );
    assert!(pos.x > p.x + 1.0, "the leg is flown while yawing");
}

/// A ROI set while orbiting overrides the orbit's yaw behaviour: the nose follows the bearing to
/// the ROI around the circle (issue 10: "yaw toward the point in Hold, Orbit and missions").
#[test]
fn orbit_yaws_toward_the_roi() {
    let mut s = Sim::new();
    s.take_off();
    let p = s.state.pos_ned_m;
    s.request(Request::Orbit(OrbitRequest {
        radius_m: Some(8.0),
        speed_m_s: Some(2.0),
        yaw: Some(OrbitYaw::FrontToCenter),
        center_ned_m: Some(nalgebra::Vector2::new(p.x + 8.0, p.y)),
        z_ned_m: None,
    }))
    .unwrap();
    s.run(10.0);
    // ROI 60 m south-west of the circle: far from the centre, so "front to centre" and "toward
    // the ROI" differ by a large angle around most of the circle.
    let roi = Vec3::new(p.x - 60.0, p.y - 60.0, 0.0);
    s.request(Request::SetRoi {
        roi_ned_m: Some(roi),
    })
    .unwrap();
    s.run(4.0);
    let mut worst: Real = 0.0;
    let mut centre_gap: Real = 0.0;
    for _ in 0..300 {
        s.step();
        let q = s.state.pos_ned_m;
        let to_roi = (roi.y - q.y).atan2(roi.x - q.x);
        let to_centre = (p.y - q.y).atan2(p.x + 8.0 - q.x);
        let yaw = s.track().yaw_rad;
        worst = worst.max(yaw_err(yaw, to_roi));
        centre_gap = centre_gap.max(yaw_err(yaw, to_centre));
    }
    assert_eq!(s.c.mode(), FlightMode::Orbit);
    assert!(worst < 0.15, "heading off the ROI bearing by {worst} rad");
    assert!(
        centre_gap > 0.5,
        "the nose still points at the centre ({centre_gap} rad)"
    );
}
