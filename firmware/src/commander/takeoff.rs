//! The takeoff request (MAV_CMD_NAV_TAKEOFF, QGroundControl's Takeoff button, MAVSDK
//! `Action.takeoff`).
//!
//! As PX4 (Commander `VEHICLE_CMD_NAV_TAKEOFF` switches the user intention to AUTO_TAKEOFF, which
//! is always allowed while disarmed): while **disarmed** the request is accepted, the mode becomes
//! Takeoff and the altitude is remembered; arming in Takeoff then climbs to it. While **armed**
//! the Takeoff requirements (a position) are checked first; a takeoff in the air never descends.
//! The altitude (above home, m, 0..=10 000; `None` = MIS_TAKEOFF_ALT) is validated before
//! anything changes.

use super::inputs::Context;
use super::modes::FlightMode;
use super::requests::Refusal;
use super::Commander;
use crate::Real;

/// Highest takeoff altitude above home the commander takes, m.
pub const MAX_TAKEOFF_ALT_M: Real = 10_000.0;

impl Commander {
    pub(super) fn takeoff_request(
        &mut self,
        altitude_above_home_m: Option<Real>,
        now_s: Real,
        ctx: &Context,
    ) -> Result<(), Refusal> {
        if let Some(a) = altitude_above_home_m {
            if !(a.is_finite() && (0.0..=MAX_TAKEOFF_ALT_M).contains(&a)) {
                return Err(Refusal::InvalidParameter);
            }
        }
        if self.armed {
            self.check_mode(FlightMode::Takeoff, now_s, ctx)?;
        }
        self.takeoff_alt_req = altitude_above_home_m;
        if self.mode == FlightMode::Takeoff {
            self.failsafe.action = None;
            if self.armed {
                self.start_takeoff(ctx);
            }
        } else {
            self.set_mode(FlightMode::Takeoff, None, ctx);
        }
        Ok(())
    }
}
