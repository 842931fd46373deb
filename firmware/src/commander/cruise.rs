//! Speed changes (MAV_CMD_DO_CHANGE_SPEED, MAVSDK `Action.set_current_speed`).
//!
//! As PX4's navigator (`set_cruising_speed`): the horizontal speed of the current auto mode
//! (Hold's reposition, Mission, Return, Takeoff) changes at once, and later mission legs fly at
//! it too. `None` goes back to MPC_XY_CRUISE. The override ends at the next mode change (a new
//! mode starts at its default speed). A speed that is not finite, not > 0 or above
//! MPC_XY_VEL_MAX is refused and changes nothing.

use super::inputs::Context;
use super::requests::Refusal;
use super::Commander;
use crate::Real;

impl Commander {
    /// The DO_CHANGE_SPEED override in effect, m/s (`None`: the modes' defaults).
    pub fn speed_override_m_s(&self) -> Option<Real> {
        self.speed_override
    }

    pub(super) fn change_speed(
        &mut self,
        speed_m_s: Option<Real>,
        ctx: &Context,
    ) -> Result<(), Refusal> {
        let p = ctx.params;
        if let Some(s) = speed_m_s {
            if !(s.is_finite() && s > 0.0 && s <= p.mpc_xy_vel_max_m_s()) {
                return Err(Refusal::InvalidParameter);
            }
        }
        self.speed_override = speed_m_s;
        if self.mode.is_auto() {
            self.auto.speed_xy = speed_m_s.unwrap_or(p.mpc_xy_cruise_m_s());
        }
        Ok(())
    }
}
