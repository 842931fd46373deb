//! Circle geometry in the local north-east plane (m). No heap.

use super::Vec2;
use crate::fastmath::FastNorm;
use crate::Real;

/// A circle: centre north-east, m (local frame about the origin), radius m (> 0, finite).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    /// Centre, north-east, m.
    pub center_ne_m: Vec2,
    /// Radius, m, > 0.
    pub radius_m: Real,
}

impl Circle {
    /// `p` (north-east, m) inside the closed disc (the boundary counts as inside).
    pub fn contains(&self, p: &Vec2) -> bool {
        (p - self.center_ne_m).fast_norm() <= self.radius_m
    }
}
