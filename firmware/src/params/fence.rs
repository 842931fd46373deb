//! Typed access to the geofence's parameters (GF_*; feature `geofence`). Without the fence
//! GF_ACTION is absent and [`Params::gf_action`] is 0 (None): nothing is ever breached.

use super::Params;
#[cfg(feature = "geofence")]
use {super::ParamId, crate::Real};

#[cfg(feature = "geofence")]
impl Params {
    /// GF_ACTION (see its description for the values).
    pub fn gf_action(&self) -> i32 {
        self.int(ParamId::GfAction)
    }
    /// GF_MAX_HOR_DIST, m; 0 disables.
    pub fn gf_max_hor_dist_m(&self) -> Real {
        self.real(ParamId::GfMaxHorDist)
    }
    /// GF_MAX_VER_DIST, m; 0 disables.
    pub fn gf_max_ver_dist_m(&self) -> Real {
        self.real(ParamId::GfMaxVerDist)
    }
    /// GF_PREDICT: test the predicted stopping point instead of the position.
    pub fn gf_predict(&self) -> bool {
        self.int(ParamId::GfPredict) != 0
    }
}

#[cfg(not(feature = "geofence"))]
impl Params {
    /// GF_ACTION without the fence (feature `geofence` off): 0, None (there is no breach to act on).
    pub fn gf_action(&self) -> i32 {
        0
    }
}
