//! Rally points (MAV_MISSION_TYPE_RALLY, NAV_RALLY_POINT 5100): one uploaded item -> a point of
//! `firmware::geofence::RallyPoints` (north-east, m, local frame). The transfer itself (upload,
//! download, clear) is the fence's ([`super::fence`]), shared by both types.
//!
//! May use the mission module's conversion and `firmware`.

use super::convert::{RawItem, Xy};
use super::fence::local_position;
use crate::mavlink::geo::GeoOrigin;
use firmware::geofence::{cmd, RallyError, RallyPoints};
use firmware::mission::ItemError;

/// Add one uploaded rally item to `points`: NAV_RALLY_POINT only (else UNSUPPORTED), a valid
/// global or local position (lat beyond +-90 or NaN: INVALID_PARAM5_X, lon: _PARAM6_Y), a
/// finite altitude (INVALID_PARAM7), at most `RALLY_CAPACITY` points (NO_SPACE).
pub fn push_rally(
    points: &mut RallyPoints,
    raw: &RawItem,
    xy: Xy,
    origin: &GeoOrigin,
) -> Result<(), ItemError> {
    if raw.command != cmd::RALLY_POINT {
        return Err(ItemError::Unsupported);
    }
    let (ne_m, z) = local_position(raw, xy, origin)?;
    if !z.is_finite() {
        return Err(ItemError::InvalidParam(7));
    }
    points.push(ne_m).map_err(|e| match e {
        RallyError::NoSpace => ItemError::NoSpace,
        RallyError::InvalidPosition => ItemError::InvalidParam(5),
    })
}
