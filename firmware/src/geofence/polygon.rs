//! Polygon geometry in the local north-east plane (m): point in polygon (boundary counts as
//! inside), segment intersection and the simple-polygon check the fence upload applies.
//!
//! Uses only `crate::Real` and nalgebra's `Vector2`; no heap.

use super::Vec2;
use crate::fastmath::{max, min, FastNorm};
use crate::Real;

/// Points closer than this to an edge are on it, m.
pub const ON_EDGE_TOL_M: Real = 1e-6;

/// z of the cross product (b - a) x (c - a): > 0 when c is left of a->b (north = x, east = y).
fn orient(a: &Vec2, b: &Vec2, c: &Vec2) -> Real {
    (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x)
}

/// Distance from `p` to the segment `a`-`b`, m.
pub fn dist_to_segment_m(p: &Vec2, a: &Vec2, b: &Vec2) -> Real {
    let ab = b - a;
    let l2 = ab.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).fast_norm()
}

/// `p` inside the closed polygon `v` (vertices in order, the last joins the first; north-east,
/// m). A point on an edge or a vertex (within [`ON_EDGE_TOL_M`]) is inside. Crossing-number
/// test (a ray towards +east), valid for convex and concave simple polygons.
pub fn contains(v: &[Vec2], p: &Vec2) -> bool {
    let n = v.len();
    if n < 3 {
        return false;
    }
    let mut inside = false;
    for (a, b) in edges(v) {
        if dist_to_segment_m(p, a, b) <= ON_EDGE_TOL_M {
            return true;
        }
        // The edge straddles the ray's north coordinate (half-open: a vertex is counted once).
        if (a.x > p.x) != (b.x > p.x) {
            let y_cross = a.y + (p.x - a.x) * (b.y - a.y) / (b.x - a.x);
            if p.y < y_cross {
                inside = !inside;
            }
        }
    }
    inside
}

/// `c` on the segment `a`-`b`, given the three are collinear.
fn on_segment(a: &Vec2, b: &Vec2, c: &Vec2) -> bool {
    c.x >= min(a.x, b.x) && c.x <= max(a.x, b.x) && c.y >= min(a.y, b.y) && c.y <= max(a.y, b.y)
}

/// The closed segments `p1`-`p2` and `q1`-`q2` share a point.
pub fn segments_intersect(p1: &Vec2, p2: &Vec2, q1: &Vec2, q2: &Vec2) -> bool {
    let d1 = orient(q1, q2, p1);
    let d2 = orient(q1, q2, p2);
    let d3 = orient(p1, p2, q1);
    let d4 = orient(p1, p2, q2);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on_segment(q1, q2, p1))
        || (d2 == 0.0 && on_segment(q1, q2, p2))
        || (d3 == 0.0 && on_segment(p1, p2, q1))
        || (d4 == 0.0 && on_segment(p1, p2, q2))
}

/// Twice the signed area (shoelace), m^2: > 0 counter-clockwise in (north, east).
pub fn twice_area_m2(v: &[Vec2]) -> Real {
    edges(v).map(|(a, b)| a.x * b.y - b.x * a.y).sum()
}

/// The closed polygon's edges in order: (v[0], v[1]), .., (v[n-1], v[0]); no indexing, so no
/// bounds check survives in the embedded build.
fn edges(v: &[Vec2]) -> impl Iterator<Item = (&Vec2, &Vec2)> + Clone {
    v.iter().zip(v.iter().cycle().skip(1))
}

/// A simple polygon: at least 3 vertices, no zero-length edge, no zero area, and no two edges
/// that meet other than adjacent edges at their shared vertex. O(n^2) for n <= the fence
/// capacity.
pub fn is_simple(v: &[Vec2]) -> bool {
    let n = v.len();
    if n < 3 || twice_area_m2(v).abs() <= ON_EDGE_TOL_M {
        return false;
    }
    for (i, (a, b)) in edges(v).enumerate() {
        if (b - a).fast_norm() <= ON_EDGE_TOL_M {
            return false;
        }
        for (j, (c, d)) in edges(v).enumerate().skip(i + 1) {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            if adjacent {
                // Adjacent edges share one vertex; they must not fold back onto each other.
                let (shared, other_i, other_j) = if j == i + 1 { (b, a, d) } else { (a, b, c) };
                let folded = orient(other_i, shared, other_j) == 0.0
                    && (other_i - shared).dot(&(other_j - shared)) > 0.0;
                if folded {
                    return false;
                }
            } else if segments_intersect(a, b, c, d) {
                return false;
            }
        }
    }
    true
}
