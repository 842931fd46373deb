//! Rally points (PX4 "safe points", MAV_MISSION_TYPE_RALLY) and the Return destination:
//! RTL_TYPE 0 returns to the closest of home and the rally points. No heap.
//!
//! Hook for RTL_TYPE 1 (mission landing, `DO_LAND_START`): [`rtl_destination_ne_m`] is the one
//! place the destination is chosen; a mission-landing case joins its `match` there.

use super::Vec2;
use crate::fastmath::FastNorm;
use crate::Real;

/// Rally points one vehicle holds (PX4's DM_KEY_SAFE_POINTS_MAX).
pub const RALLY_CAPACITY: usize = 8;

/// Why a rally point was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RallyError {
    /// More than [`RALLY_CAPACITY`] points (MAV_MISSION_NO_SPACE).
    NoSpace,
    /// A position that is not finite (MAV_MISSION_INVALID_PARAM5_X).
    InvalidPosition,
}

/// Up to [`RALLY_CAPACITY`] rally points, north-east, m, local frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RallyPoints {
    points_ne_m: [Vec2; RALLY_CAPACITY],
    len: usize,
    opaque_id: u32,
}

impl Default for RallyPoints {
    fn default() -> Self {
        Self::new()
    }
}

impl RallyPoints {
    /// None.
    pub const fn new() -> Self {
        Self {
            points_ne_m: [Vec2::new(0.0, 0.0); RALLY_CAPACITY],
            len: 0,
            opaque_id: 0,
        }
    }

    /// Add a point (north-east, m).
    pub fn push(&mut self, ne_m: [Real; 2]) -> Result<(), RallyError> {
        if self.len >= RALLY_CAPACITY {
            return Err(RallyError::NoSpace);
        }
        if !ne_m[0].is_finite() || !ne_m[1].is_finite() {
            return Err(RallyError::InvalidPosition);
        }
        let Some(slot) = self.points_ne_m.get_mut(self.len) else {
            return Err(RallyError::NoSpace);
        };
        *slot = Vec2::new(ne_m[0], ne_m[1]);
        self.len += 1;
        Ok(())
    }

    /// The points, north-east, m.
    pub fn points_ne_m(&self) -> &[Vec2] {
        self.points_ne_m.get(..self.len).unwrap_or(&[])
    }

    /// Set the link's CRC of the uploaded items (MISSION_CURRENT rally_points_id).
    pub fn with_opaque_id(mut self, id: u32) -> Self {
        self.opaque_id = id;
        self
    }

    /// The link's CRC of the items; 0 when empty.
    pub fn opaque_id(&self) -> u32 {
        self.opaque_id
    }
}

/// Where Return goes, north-east, m, seen from `pos_ne_m`: RTL_TYPE 0 (and any type without
/// its own case yet) the closest of `home_ne_m` and the rally points (PX4 `RTL::findRtlDestination`).
#[allow(clippy::match_single_binding)] // the RTL_TYPE 1 case joins this match
pub fn rtl_destination_ne_m(
    rtl_type: i32,
    home_ne_m: &Vec2,
    rally: &RallyPoints,
    pos_ne_m: &Vec2,
) -> Vec2 {
    match rtl_type {
        // 1 (mission landing) joins here (H11b's DO_LAND_START).
        _ => {
            let mut best = *home_ne_m;
            let mut best_d = (home_ne_m - pos_ne_m).fast_norm();
            for p in rally.points_ne_m() {
                let d = (p - pos_ne_m).fast_norm();
                if d < best_d {
                    best = *p;
                    best_d = d;
                }
            }
            best
        }
    }
}
