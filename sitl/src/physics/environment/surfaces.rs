//! Surfaces: the axis-aligned [`BoxSurface`] (tables, shelves, beams) and the exact coverage of a
//! rotor disc by a box footprint (circular-segment fractions).
//!
//! May use `firmware` math types only. World frame NED (z down), m.

use firmware::Vec3;

/// An axis-aligned box, world NED, m: `min_ned_m` <= point <= `max_ned_m` componentwise. Its top
/// face is `z = min_ned_m.z` (NED z is down), its bottom face `z = max_ned_m.z`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxSurface {
    /// Smallest corner (north, east, down), m.
    pub min_ned_m: Vec3,
    /// Largest corner, m; each component > the one of `min_ned_m`.
    pub max_ned_m: Vec3,
}

impl BoxSurface {
    /// z (NED) of the top face.
    pub fn top_ned_m(&self) -> f64 {
        self.min_ned_m.z
    }

    /// z (NED) of the bottom face.
    pub fn bottom_ned_m(&self) -> f64 {
        self.max_ned_m.z
    }

    /// The horizontal footprint contains the point (x, y) (edges included).
    pub fn footprint_contains(&self, x: f64, y: f64) -> bool {
        x >= self.min_ned_m.x
            && x <= self.max_ned_m.x
            && y >= self.min_ned_m.y
            && y <= self.max_ned_m.y
    }

    /// The point is inside the box (faces included).
    pub fn contains(&self, p: &Vec3) -> bool {
        self.footprint_contains(p.x, p.y) && p.z >= self.min_ned_m.z && p.z <= self.max_ned_m.z
    }

    /// Fraction (0..=1) of a horizontal disc of centre (x, y) and radius `r` inside the footprint.
    pub fn footprint_coverage(&self, x: f64, y: f64, r: f64) -> f64 {
        disc_interval_fraction(x, r, self.min_ned_m.x, self.max_ned_m.x)
            * disc_interval_fraction(y, r, self.min_ned_m.y, self.max_ned_m.y)
    }
}

/// Fraction of the unit disc with x <= d (circular segment), d clamped to [-1, 1].
pub(super) fn disc_below_fraction(d: f64) -> f64 {
    let d = d.clamp(-1.0, 1.0);
    0.5 + (d.asin() + d * (1.0 - d * d).max(0.0).sqrt()) / core::f64::consts::PI
}

/// Fraction of a disc of centre `c`, radius `r` whose coordinate lies in [lo, hi].
fn disc_interval_fraction(c: f64, r: f64, lo: f64, hi: f64) -> f64 {
    if r.is_nan() || r <= 0.0 {
        return if c >= lo && c <= hi { 1.0 } else { 0.0 };
    }
    (disc_below_fraction((hi - c) / r) - disc_below_fraction((lo - c) / r)).clamp(0.0, 1.0)
}
