//! The fence against the mission protocol and a mission plan (features `geofence` and
//! `mission`): the MAV_MISSION code of a refused fence item, and PX4's mission feasibility check.

use super::{FenceError, Geofence, Vec2};
use crate::mission::{ItemError, MissionItem, MissionPlan};

impl FenceError {
    /// The MAV_MISSION_RESULT this error is answered with.
    pub fn item_error(self) -> ItemError {
        match self {
            FenceError::NoSpace => ItemError::NoSpace,
            FenceError::InvalidRadius => ItemError::InvalidParam(1),
            FenceError::InvalidPosition => ItemError::InvalidParam(5),
            FenceError::Unsupported => ItemError::Unsupported,
            FenceError::TooFewVertices
            | FenceError::VertexCountMismatch
            | FenceError::OpenPolygon
            | FenceError::SelfIntersecting => ItemError::Error,
        }
    }
}

impl Geofence {
    /// PX4's mission feasibility check (`checkGeofence`): the index of the first mission item
    /// whose horizontal position the zones do not allow (items without a position are skipped).
    /// A mission with such an item is not valid: Mission mode and arming in it are refused.
    pub fn first_violation(&self, plan: &MissionPlan) -> Option<usize> {
        if self.is_empty() {
            return None;
        }
        (0..plan.len()).find(|&k| {
            let ne = match plan.get(k) {
                Some(MissionItem::Waypoint { ne_m, .. }) => Some(*ne_m),
                Some(MissionItem::Takeoff { ne_m, .. })
                | Some(MissionItem::Land { ne_m, .. })
                | Some(MissionItem::LoiterTime { ne_m, .. }) => *ne_m,
                _ => None,
            };
            ne.is_some_and(|p| !self.allows(&Vec2::new(p[0], p[1])))
        })
    }
}
