//! RTL_TYPE 1 (PX4: return via the mission landing): when Return is entered in the air and the
//! mission has a landing sequence, the executor takes over from its start, as PX4's navigator
//! flies the mission from DO_LAND_START while in AUTO.RTL. An `impl Mission` block of the
//! executor.
//!
//! The landing sequence starts at the first DO_LAND_START, or at the first NAV_LAND without one
//! (PX4's `land_start_index`). Octolink switches the commander to Mission mode at that item
//! (PX4 keeps the AUTO.RTL mode number while it flies the same items; `docs/mission-items.md`).

use super::executor::{Mission, MissionEvent, MissionState};
use super::items::MissionItem;
use crate::commander::{Commander, Context, FlightMode, Request};
use crate::params::ParamId;
use crate::Real;

/// RTL_TYPE value that returns via the mission landing.
pub const RTL_TYPE_MISSION_LANDING: i32 = 1;

impl Mission {
    /// Index of the first item of the landing sequence (`None`: the mission has none).
    pub fn land_start_index(&self) -> Option<u16> {
        let items = || (0..self.plan.len()).filter_map(|k| self.plan.get(k).map(|i| (k, i)));
        items()
            .find(|(_, i)| matches!(i, MissionItem::LandStart))
            .or_else(|| items().find(|(_, i)| matches!(i, MissionItem::Land { .. })))
            .map(|(k, _)| k as u16)
    }

    /// On entry into Return with RTL_TYPE 1, armed, in the air and with a landing sequence:
    /// jump to it and fly it in Mission mode. Returns true when it took over.
    pub(super) fn rtl_mission_landing(
        &mut self,
        now_s: Real,
        commander: &mut Commander,
        ctx: &Context,
    ) -> bool {
        let rtl = commander.mode() == FlightMode::Rtl;
        let entered = rtl && !self.was_rtl;
        self.was_rtl = rtl;
        let rtl_type = ctx.params.get_id(ParamId::RtlType) as i32;
        if !entered || rtl_type != RTL_TYPE_MISSION_LANDING {
            return false;
        }
        if !commander.armed() || commander.landed() {
            return false;
        }
        let Some(k) = self.land_start_index() else {
            return false;
        };
        if commander
            .request(now_s, Request::SetMode(FlightMode::Mission), ctx)
            .is_err()
        {
            return false;
        }
        self.was_rtl = false;
        if self.state == MissionState::Complete {
            // Not a restart from item 0: the landing sequence is flown.
            self.state = MissionState::Paused;
        }
        self.current = usize::from(k);
        self.restart_item = true;
        self.push_event(MissionEvent::Current(k));
        true
    }
}
