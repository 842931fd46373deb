//! Orbit and Follow Me in the commander, driven directly (tests/common's synthetic vehicle that
//! follows the guidance perfectly): FlightTaskOrbit's limits and refusals (no state change),
//! the circle flown, and Follow Me's follow point.

use firmware::commander::*;
use firmware::{Real, Vec3};
use nalgebra::Vector2;

mod common;
use common::commander_sim::Sim;

fn flying() -> Sim {
    let mut s = Sim::new();
    s.request(Request::Arm { force: false }).unwrap();
    s.request(Request::Takeoff {
        altitude_above_home_m: Some(5.0),
    })
    .unwrap();
    s.run_until(20.0, |s| s.c.mode() == FlightMode::Hold)
        .expect("takeoff done");
    s.run(1.0);
    s
}

fn orbit(r: Option<Real>, v: Option<Real>) -> Request {
    Request::Orbit(OrbitRequest {
        radius_m: r,
        speed_m_s: v,
        yaw: None,
        center_ned_m: None,
        z_ned_m: None,
    })
}

#[test]
fn orbit_refusals_change_nothing() {
    let mut s = Sim::new();
    s.refused(orbit(Some(5.0), Some(1.0)), Refusal::OrbitNotFlying);
    let mut s2 = flying();
    let before = s2.c.clone();
    for (r, v) in [
        (Some(0.5), Some(1.0)),
        (Some(101.0), Some(1.0)),
        (Some(5.0), Some(10.5)),
        (Some(Real::INFINITY), None),
        (Some(5.0), Some(Real::NAN)),
    ] {
        s2.refused(orbit(r, v), Refusal::InvalidParameter);
    }
    assert_eq!(s2.c, before, "a refused orbit changed the commander");
    assert_eq!(s.c.mode(), FlightMode::Hold);
}

#[test]
fn orbit_flies_the_circle_clockwise_and_slows_to_the_centripetal_limit() {
    let mut s = flying();
    let p0 = s.state.pos_ned_m;
    let centre = Vector2::new(p0.x + 10.0, p0.y);
    s.request(Request::Orbit(OrbitRequest {
        radius_m: Some(10.0),
        speed_m_s: Some(2.0),
        yaw: Some(OrbitYaw::FrontToCenter),
        center_ned_m: Some(centre),
        z_ned_m: Some(-5.0),
    }))
    .unwrap();
    assert_eq!(s.c.mode(), FlightMode::Orbit);
    s.run(10.0);
    let mut worst: Real = 0.0;
    let b0 = {
        let d = s.state.pos_ned_m;
        (d.y - centre.y).atan2(d.x - centre.x)
    };
    for _ in 0..500 {
        s.step();
        let d = Vector2::new(s.state.pos_ned_m.x, s.state.pos_ned_m.y) - centre;
        worst = worst.max((d.norm() - 10.0).abs());
    }
    let d = s.state.pos_ned_m;
    let b1 = (d.y - centre.y).atan2(d.x - centre.x);
    assert!(worst < 0.3, "radius error {worst}");
    let db = (b1 - b0 + std::f64::consts::PI as Real)
        .rem_euclid(2.0 * std::f64::consts::PI as Real)
        - std::f64::consts::PI as Real;
    assert!(
        db > 0.0,
        "clockwise seen from above: bearing grows ({b0} -> {b1})"
    );
    let st = s.c.orbit_status().unwrap();
    assert_eq!(st.radius_m, 10.0);
    assert_eq!(st.speed_m_s, 2.0);

    // 9 m/s on a 4 m circle: slowed to sqrt(2 * 4) = 2.83 m/s (counter-clockwise).
    s.request(orbit(Some(-4.0), Some(9.0))).unwrap();
    let st = s.c.orbit_status().unwrap();
    assert!(
        (st.speed_m_s + (ORBIT_ACC_MAX_M_S2 * 4.0).sqrt()).abs() < 1e-9,
        "{st:?}"
    );
    s.request(Request::SetMode(FlightMode::Hold)).unwrap();
    assert!(s.c.orbit_status().is_none());
}

#[test]
fn follow_me_keeps_the_follow_point_behind_a_moving_target() {
    let mut s = flying();
    s.request(Request::SetMode(FlightMode::FollowTarget))
        .unwrap();
    let start = s.state.pos_ned_m + Vec3::new(10.0, 0.0, 0.0);
    let mut worst: Real = 0.0;
    for i in 0..4000 {
        let t = s.t;
        let target = start + Vec3::new(0.0, 1.0, 0.0) * (i as Real * common::DT);
        if i % 20 == 0 {
            s.c.set_follow_target(
                t,
                FollowTarget {
                    pos_ned_m: target,
                    vel_ned_m_s: Some(Vec3::new(0.0, 1.0, 0.0)),
                },
            )
            .unwrap();
        }
        s.step();
        if i > 3000 {
            // Default FLW_TGT_DST 8 m behind (west of) a target heading east, FLW_TGT_HT 8 m.
            let want = target - Vec3::new(0.0, 8.0, 0.0);
            let e = s.state.pos_ned_m - want;
            worst = worst.max((e.x * e.x + e.y * e.y).sqrt());
            assert!(
                (s.state.pos_ned_m.z + 8.0).abs() < 0.3,
                "height {}",
                -s.state.pos_ned_m.z
            );
        }
    }
    assert!(worst < 1.0, "follow point error {worst} m");
    assert_eq!(
        s.c.set_follow_target(
            s.t,
            FollowTarget {
                pos_ned_m: Vec3::new(Real::NAN, 0.0, 0.0),
                vel_ned_m_s: None
            }
        ),
        Err(Refusal::InvalidSetpoint)
    );
}
