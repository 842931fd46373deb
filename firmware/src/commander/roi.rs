//! Region of interest (MAV_CMD_DO_SET_ROI_LOCATION / DO_SET_ROI_NONE): the heading of the auto
//! modes points at a location.
//!
//! As PX4's navigator (`vehicle_roi` ROI_LOCATION): the ROI stays set across mode changes until
//! cleared (or a reboot). While it is set, Hold and Mission (and Orbit, through
//! [`Commander::roi_yaw_rad`]) yaw toward it: heading = atan2(east, north) of the horizontal
//! vector from the vehicle to the ROI. Within [`ROI_MIN_DIST_M`] horizontally the bearing is
//! undefined and the last heading is kept. Clearing the ROI keeps the current heading (no
//! snap back). The other modes ignore it.

use super::inputs::{vec_finite, Context};
use super::modes::FlightMode;
use super::requests::Refusal;
use super::shaper::wrap_yaw_or_zero;
use super::Commander;
use crate::{so3, Real, Vec3};

/// Closer than this horizontally to the ROI the heading is held, m.
pub const ROI_MIN_DIST_M: Real = 1.0;

impl Commander {
    /// The region of interest, NED, m (`None`: no ROI).
    pub fn roi_ned_m(&self) -> Option<Vec3> {
        self.roi
    }

    /// Heading from `pos_ned_m` (NED, m) toward the ROI, rad in (-pi, pi]; `None` without a ROI,
    /// within [`ROI_MIN_DIST_M`] of it horizontally, or for a non-finite position.
    pub fn roi_yaw_rad(&self, pos_ned_m: &Vec3) -> Option<Real> {
        let roi = self.roi?;
        let (dn, de) = (roi.x - pos_ned_m.x, roi.y - pos_ned_m.y);
        let d = crate::fastmath::sqrt_cold(dn * dn + de * de);
        (d.is_finite() && d >= ROI_MIN_DIST_M).then(|| so3::wrap_pi(crate::fastmath::atan2(de, dn)))
    }

    /// Set (`Some`, NED, m, finite) or clear (`None`) the ROI.
    pub(super) fn set_roi(
        &mut self,
        roi_ned_m: Option<Vec3>,
        ctx: &Context,
    ) -> Result<(), Refusal> {
        if let Some(r) = roi_ned_m {
            if !vec_finite(&r) {
                return Err(Refusal::InvalidParameter);
            }
        } else if self.roi.is_some() {
            // Keep the heading the vehicle has now.
            self.auto.yaw = wrap_yaw_or_zero(so3::yaw_of(&ctx.state.rot_frd_to_ned));
        }
        self.roi = roi_ned_m;
        Ok(())
    }

    /// Point the auto goal's heading at the ROI (Hold and Mission), once per update.
    pub(super) fn apply_roi(&mut self, ctx: &Context) {
        if matches!(self.mode, FlightMode::Hold | FlightMode::Mission) {
            if let Some(y) = self.roi_yaw_rad(&ctx.state.pos_ned_m) {
                self.auto.yaw = y;
            }
        }
    }
}
