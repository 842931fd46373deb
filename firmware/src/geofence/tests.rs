//! Geometry, builder, status and Return-destination tests.

use super::*;
use crate::geofence::*;
use crate::params::Params;

fn v(pts: &[(Real, Real)]) -> [Vec2; 8] {
    let mut out = [Vec2::zeros(); 8];
    for (o, p) in out.iter_mut().zip(pts) {
        *o = Vec2::new(p.0, p.1);
    }
    out
}

fn p(x: Real, y: Real) -> Vec2 {
    Vec2::new(x, y)
}

#[test]
fn point_in_convex_polygon() {
    let sq = v(&[(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]);
    let sq = &sq[..4];
    assert!(polygon::contains(sq, &p(5.0, 5.0)));
    assert!(polygon::contains(sq, &p(0.001, 9.999)));
    assert!(!polygon::contains(sq, &p(-0.001, 5.0)));
    assert!(!polygon::contains(sq, &p(5.0, 10.001)));
    assert!(!polygon::contains(sq, &p(20.0, 5.0)));
}

#[test]
fn point_in_concave_polygon() {
    // A "U": the notch (4..6 east, 3..10 north) is outside.
    let u = v(&[
        (0.0, 0.0),
        (10.0, 0.0),
        (10.0, 4.0),
        (3.0, 4.0),
        (3.0, 6.0),
        (10.0, 6.0),
        (10.0, 10.0),
        (0.0, 10.0),
    ]);
    let u = &u[..8];
    assert!(polygon::is_simple(u));
    assert!(polygon::contains(u, &p(8.0, 2.0)), "left arm");
    assert!(polygon::contains(u, &p(8.0, 8.0)), "right arm");
    assert!(polygon::contains(u, &p(1.0, 5.0)), "base");
    assert!(!polygon::contains(u, &p(8.0, 5.0)), "in the notch");
    assert!(
        !polygon::contains(u, &p(3.5, 5.0)),
        "notch, near its bottom"
    );
}

#[test]
fn vertices_and_edges_count_as_inside() {
    let tri = v(&[(0.0, 0.0), (10.0, 0.0), (0.0, 10.0)]);
    let tri = &tri[..3];
    // On vertices and edges: inside (closed set).
    for q in [
        p(0.0, 0.0),
        p(10.0, 0.0),
        p(0.0, 10.0),
        p(5.0, 0.0),
        p(5.0, 5.0),
    ] {
        assert!(polygon::contains(tri, &q), "{q:?}");
    }
    // Near a vertex, just outside / inside.
    assert!(!polygon::contains(tri, &p(10.0 + 1e-3, 0.0)));
    assert!(!polygon::contains(tri, &p(10.0, 1e-3)));
    assert!(polygon::contains(tri, &p(10.0 - 1e-3, 1e-4)));
    // The ray through a vertex (north = 0 is the first vertex's north) counts once.
    assert!(polygon::contains(tri, &p(0.0, 3.0)));
    assert!(!polygon::contains(tri, &p(0.0, -3.0)));
    assert!(!polygon::contains(tri, &p(10.0, -3.0)));
}

#[test]
fn simple_polygon_check() {
    let bow = v(&[(0.0, 0.0), (10.0, 10.0), (10.0, 0.0), (0.0, 10.0)]);
    assert!(!polygon::is_simple(&bow[..4]), "bow tie");
    let line = v(&[(0.0, 0.0), (5.0, 0.0), (10.0, 0.0)]);
    assert!(!polygon::is_simple(&line[..3]), "no area");
    let dup = v(&[(0.0, 0.0), (0.0, 0.0), (10.0, 0.0), (0.0, 10.0)]);
    assert!(!polygon::is_simple(&dup[..4]), "repeated vertex");
    let sq = v(&[(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]);
    assert!(polygon::is_simple(&sq[..4]));
}

#[test]
fn circle_boundary_is_inside() {
    let c = Circle {
        center_ne_m: p(10.0, -5.0),
        radius_m: 3.0,
    };
    assert!(c.contains(&p(10.0, -5.0)));
    assert!(c.contains(&p(13.0, -5.0)));
    assert!(!c.contains(&p(13.001, -5.0)));
    assert!(!c.contains(&p(12.2, -2.8)));
}

fn item(command: u16, param1: Real, n: Real, e: Real) -> FenceItem {
    FenceItem {
        command,
        param1,
        ne_m: [n, e],
    }
}

fn square(b: &mut GeofenceBuilder, command: u16, c: Vec2, half: Real) -> Result<(), FenceError> {
    for (dn, de) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        b.push(&item(command, 4.0, c.x + dn * half, c.y + de * half))?;
    }
    Ok(())
}

#[test]
#[cfg(feature = "mission")]
fn builder_refusals_and_codes() {
    use crate::mission::ItemError;
    let mut b = GeofenceBuilder::new();
    assert_eq!(
        b.push(&item(cmd::POLYGON_INCLUSION, 2.0, 0.0, 0.0)),
        Err(FenceError::TooFewVertices)
    );
    assert_eq!(FenceError::TooFewVertices.item_error(), ItemError::Error);
    let mut b = GeofenceBuilder::new();
    b.push(&item(cmd::POLYGON_INCLUSION, 4.0, 0.0, 0.0))
        .unwrap();
    assert_eq!(
        b.push(&item(cmd::POLYGON_INCLUSION, 5.0, 1.0, 0.0)),
        Err(FenceError::VertexCountMismatch)
    );
    let mut b = GeofenceBuilder::new();
    b.push(&item(cmd::POLYGON_INCLUSION, 4.0, 0.0, 0.0))
        .unwrap();
    assert_eq!(
        b.push(&item(cmd::CIRCLE_EXCLUSION, 4.0, 1.0, 0.0)),
        Err(FenceError::OpenPolygon)
    );
    let mut b = GeofenceBuilder::new();
    b.push(&item(cmd::POLYGON_EXCLUSION, 3.0, 0.0, 0.0))
        .unwrap();
    assert_eq!(b.finish(1), Err(FenceError::OpenPolygon));
    let mut b = GeofenceBuilder::new();
    let bow = [(0.0, 0.0), (10.0, 10.0), (10.0, 0.0), (0.0, 10.0)];
    let r: Result<(), FenceError> = bow
        .iter()
        .try_for_each(|q| b.push(&item(cmd::POLYGON_INCLUSION, 4.0, q.0, q.1)));
    assert_eq!(r, Err(FenceError::SelfIntersecting));
    let mut b = GeofenceBuilder::new();
    for r in [-1.0, 0.0, Real::NAN, Real::INFINITY] {
        assert_eq!(
            b.push(&item(cmd::CIRCLE_INCLUSION, r, 0.0, 0.0)),
            Err(FenceError::InvalidRadius)
        );
    }
    assert_eq!(
        FenceError::InvalidRadius.item_error(),
        ItemError::InvalidParam(1)
    );
    assert_eq!(
        b.push(&item(cmd::POLYGON_INCLUSION, 3.0, Real::NAN, 0.0)),
        Err(FenceError::InvalidPosition)
    );
    assert_eq!(
        b.push(&item(16, 0.0, 0.0, 0.0)),
        Err(FenceError::Unsupported)
    );
    // Capacity: 64 items, then NO_SPACE; a polygon that cannot fit is refused at its first vertex.
    let mut b = GeofenceBuilder::new();
    for k in 0..FENCE_CAPACITY {
        b.push(&item(cmd::CIRCLE_EXCLUSION, 1.0, 10.0 * k as Real, 0.0))
            .unwrap();
    }
    assert_eq!(
        b.push(&item(cmd::CIRCLE_EXCLUSION, 1.0, 0.0, 0.0)),
        Err(FenceError::NoSpace)
    );
    let mut b = GeofenceBuilder::new();
    assert_eq!(
        b.push(&item(cmd::POLYGON_INCLUSION, 65.0, 0.0, 0.0)),
        Err(FenceError::NoSpace)
    );
}

fn fence() -> Geofence {
    // Inclusion square +-50 m about the origin, exclusion circle r 5 at (20, 0), return point.
    let mut b = GeofenceBuilder::new();
    square(&mut b, cmd::POLYGON_INCLUSION, p(0.0, 0.0), 50.0).unwrap();
    b.push(&item(cmd::CIRCLE_EXCLUSION, 5.0, 20.0, 0.0))
        .unwrap();
    b.push(&item(cmd::RETURN_POINT, 0.0, 1.0, 2.0)).unwrap();
    b.finish(7).unwrap()
}

#[test]
fn zones_combine_as_px4() {
    let f = fence();
    assert_eq!(f.zones().len(), 2);
    assert_eq!(f.return_point_ne_m(), Some(p(1.0, 2.0)));
    assert_eq!(f.opaque_id(), 7);
    assert!(f.allows(&p(0.0, 0.0)));
    assert!(!f.allows(&p(20.0, 0.0)), "in the exclusion circle");
    assert!(!f.allows(&p(60.0, 0.0)), "outside the inclusion square");
    // Two inclusion zones: inside either is enough.
    let mut b = GeofenceBuilder::new();
    square(&mut b, cmd::POLYGON_INCLUSION, p(0.0, 0.0), 5.0).unwrap();
    b.push(&item(cmd::CIRCLE_INCLUSION, 5.0, 100.0, 0.0))
        .unwrap();
    let f = b.finish(1).unwrap();
    assert!(f.allows(&p(0.0, 0.0)) && f.allows(&p(103.0, 0.0)));
    assert!(!f.allows(&p(50.0, 0.0)));
    assert!(
        Geofence::new().allows(&p(1e6, 1e6)),
        "no fence allows everything"
    );
}

#[test]
fn prediction_triggers_before_the_boundary() {
    let mut params = Params::default();
    let f = fence();
    let pos = Vec3::new(40.0, -20.0, -10.0);
    let vel = Vec3::new(5.0, 0.0, 0.0);
    // Without prediction, 40 m north is inside.
    assert!(!f.status(&params, None, &pos, &vel).breached);
    params
        .set("GF_PREDICT", 1.0, crate::params::ParamType::I32)
        .unwrap();
    // Braking distance at 5 m/s and MPC_ACC_HOR 3: 25/6 + 1 = 5.17 m -> 45.2 m: inside.
    let d = braking_distance_m(&params, 5.0);
    assert!((d - (25.0 / 6.0 + 1.0)).abs() < 1e-9, "{d}");
    assert!(!f.status(&params, None, &pos, &vel).breached);
    let fast = Vec3::new(10.0, 0.0, 0.0); // 100/6 + 2 = 18.7 m -> 58.7 m: outside
    let s = f.status(&params, None, &pos, &fast);
    assert!(s.breached && !s.outside_now);
    // Moving away from the boundary: no breach.
    assert!(!f.status(&params, None, &pos, &-fast).breached);
    // Test point along the velocity.
    let t = test_point_ne_m(&params, &p(0.0, 0.0), &p(0.0, 10.0));
    assert!((t - p(0.0, 100.0 / 6.0 + 2.0)).norm() < 1e-9);
    // NaN velocity: the position is tested.
    let nan = Vec3::new(Real::NAN, 0.0, 0.0);
    assert!(!f.status(&params, None, &pos, &nan).breached);
}

#[test]
fn max_distance_is_part_of_the_status() {
    let mut params = Params::default();
    let f = Geofence::new();
    let home = Some(Vec3::zeros());
    let ty = crate::params::ParamType::F32;
    params.set("GF_MAX_HOR_DIST", 12.0, ty).unwrap();
    params.set("GF_MAX_VER_DIST", 8.0, ty).unwrap();
    let still = Vec3::zeros();
    assert!(
        !f.status(&params, home, &Vec3::new(11.0, 0.0, -7.0), &still)
            .breached
    );
    assert!(
        f.status(&params, home, &Vec3::new(12.5, 0.0, -7.0), &still)
            .breached
    );
    assert!(
        f.status(&params, home, &Vec3::new(0.0, 0.0, -8.5), &still)
            .breached
    );
    assert!(
        !f.status(&params, None, &Vec3::new(99.0, 0.0, -99.0), &still)
            .breached
    );
    assert!(
        !f.status(&params, home, &Vec3::new(12.5, 0.0, 0.0), &still)
            .outside_now
    );
}

#[test]
fn return_goes_to_the_closest_safe_point() {
    let mut r = RallyPoints::new();
    r.push([100.0, 0.0]).unwrap();
    r.push([0.0, -30.0]).unwrap();
    assert_eq!(r.push([Real::NAN, 0.0]), Err(RallyError::InvalidPosition));
    let home = p(0.0, 0.0);
    assert_eq!(
        rtl_destination_ne_m(0, &home, &r, &p(90.0, 5.0)),
        p(100.0, 0.0)
    );
    assert_eq!(
        rtl_destination_ne_m(0, &home, &r, &p(-5.0, -20.0)),
        p(0.0, -30.0)
    );
    assert_eq!(rtl_destination_ne_m(0, &home, &r, &p(5.0, 5.0)), home);
    assert_eq!(
        rtl_destination_ne_m(0, &home, &RallyPoints::new(), &p(90.0, 5.0)),
        home
    );
    for k in 2..RALLY_CAPACITY {
        r.push([k as Real, 0.0]).unwrap();
    }
    assert_eq!(r.push([0.0, 0.0]), Err(RallyError::NoSpace));
}

#[test]
#[cfg(feature = "mission")]
fn mission_feasibility_finds_the_first_item_outside() {
    use crate::mission::{Altitude, MissionItem, MissionPlan};
    let wp = |n: Real, e: Real| MissionItem::Waypoint {
        ne_m: [n, e],
        alt: Altitude::AboveHome(10.0),
        hold_s: 0.0,
        accept_radius_m: None,
        yaw_rad: None,
    };
    let mut plan = MissionPlan::new();
    plan.push(MissionItem::Delay { time_s: 1.0 }, true).unwrap();
    plan.push(wp(0.0, 10.0), true).unwrap();
    plan.push(wp(40.0, 40.0), true).unwrap();
    let f = fence();
    assert_eq!(f.first_violation(&plan), None);
    plan.push(wp(21.0, 1.0), true).unwrap(); // in the exclusion circle
    plan.push(wp(70.0, 0.0), true).unwrap(); // outside the inclusion square
    assert_eq!(f.first_violation(&plan), Some(3));
    assert_eq!(Geofence::new().first_violation(&plan), None);
}
