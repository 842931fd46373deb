//! The geofence as PX4 keeps it (MAV_MISSION_TYPE_FENCE) and the rally points
//! (MAV_MISSION_TYPE_RALLY), with no heap: inclusion / exclusion polygons and circles in the
//! local north-east frame (m, about the origin; the SITL converts lat/lon), the fence return
//! point, validation with typed errors, breach detection on the position and on the predicted
//! position (GF_PREDICT), combined with GF_MAX_HOR_DIST / GF_MAX_VER_DIST (this is their one
//! home), and the Return destination (home or the closest rally point).
//!
//! Capacity: [`RALLY_CAPACITY`] rally points (DM_KEY_SAFE_POINTS_MAX) and, with the fence,
//! `FENCE_CAPACITY` fence items in total (vertices + circles + return point, PX4's dataman
//! DM_KEY_FENCE_POINTS_MAX). Decisions and codes: `docs/geofence.md`.
//!
//! Files: this one ([`FenceStatus`], what the commander reads), `fence` (store, builder, errors,
//! status), `polygon` and `circle` (geometry), `predict` (the GF_PREDICT test point), `rally`
//! (rally points, Return destination), `plan_check` (the fence against a mission).
//! The fence is the Cargo feature `geofence` (default on): without it only this file and
//! `rally` are built, the commander sees [`FenceStatus::default`] (no breach) and the Return
//! destination is still the closest of home and the rally points (docs/embedded.md).
//! Uses only `crate::{Real, Vec3}`, `crate::params`, `crate::mission` (with the feature
//! `mission`) and nalgebra.

#[cfg(feature = "geofence")]
mod fence;
mod rally;

#[cfg(feature = "geofence")]
pub use fence::*;
pub use rally::{rtl_destination_ne_m, RallyError, RallyPoints, RALLY_CAPACITY};

use crate::Real;
use nalgebra::Vector2;

/// North-east vector, m.
pub type Vec2 = Vector2<Real>;

/// What the fence says about the vehicle, evaluated once per control step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FenceStatus {
    /// The position, or (GF_PREDICT 1) the predicted stopping point, breaks a zone,
    /// GF_MAX_HOR_DIST or GF_MAX_VER_DIST: GF_ACTION applies.
    pub breached: bool,
    /// The current position is outside the zones (outside every inclusion zone, or inside an
    /// exclusion zone): arming is refused (PX4's pre-arm geofence check).
    pub outside_now: bool,
}
