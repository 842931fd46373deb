//! Typed access to the Follow Me parameters (FLW_TGT_*, PX4's FlightTaskAutoFollowTarget), in SI
//! units (angles in rad; the table stores PX4's degrees). Kept apart from `access` so that the
//! Follow Me work touches only its own file.

use super::{ParamId, Params};
use crate::Real;

impl Params {
    fn flw(&self, id: ParamId) -> Real {
        self.real_of(id)
    }
    /// FLW_TGT_HT, m, >= 8 (PX4 and MAVSDK minimum): height above home (altitude mode 0) or above the target (2).
    pub fn flw_tgt_ht_m(&self) -> Real {
        self.flw(ParamId::FlwTgtHt)
    }
    /// FLW_TGT_DST, m, >= 1: horizontal distance to the target.
    pub fn flw_tgt_dst_m(&self) -> Real {
        self.flw(ParamId::FlwTgtDst)
    }
    /// FLW_TGT_FA converted to rad, [-pi, pi]: angle about the target from its heading (pi = behind).
    pub fn flw_tgt_fa_rad(&self) -> Real {
        self.flw(ParamId::FlwTgtFa) * (crate::so3::PI / 180.0)
    }
    /// FLW_TGT_RS, [0, 1]: 0 follows the target's raw position, 1 smooths the most.
    pub fn flw_tgt_rs(&self) -> Real {
        self.flw(ParamId::FlwTgtRs)
    }
    /// FLW_TGT_ALT_M: 0 fixed height above home, 1 terrain (= 0 in a flat world), 2 target + height.
    pub fn flw_tgt_alt_m(&self) -> i32 {
        self.int_of(ParamId::FlwTgtAltM)
    }
    /// FLW_TGT_MAX_VEL, m/s, >= 0.
    pub fn flw_tgt_max_vel_m_s(&self) -> Real {
        self.flw(ParamId::FlwTgtMaxVel)
    }
}
