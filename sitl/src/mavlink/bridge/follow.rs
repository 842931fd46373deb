//! FOLLOW_TARGET (MAVSDK `FollowMe.set_target_location`, QGC's Follow Me) -> the commander's
//! Follow Me target ([`firmware::commander::FollowTarget`]).
//!
//! `est_capabilities` bit 0 (POS) must be set and lat/lon (1e-7 deg) be a real place; `alt` is
//! AMSL, m; `vel` (NED, m/s) is used when bit 1 (VEL) is set and all three are finite. Anything
//! else is ignored and counted in [`Bridge::setpoints_ignored`], as a bad setpoint is. The mode
//! itself is entered with DO_SET_MODE / SET_MODE (AUTO, sub mode 8), as PX4.
//! May use the bridge, the context and firmware.

use super::Bridge;
use crate::mavlink::context::LinkCtx;
use ::mavlink::dialects::common::FOLLOW_TARGET_DATA;
use firmware::commander::FollowTarget;
use firmware::Vec3;

/// `est_capabilities` bit: position valid.
const EST_POS: u8 = 1;
/// `est_capabilities` bit: velocity valid.
const EST_VEL: u8 = 2;

impl Bridge {
    /// Handle FOLLOW_TARGET.
    pub(super) fn follow_target(&mut self, f: &FOLLOW_TARGET_DATA, ctx: &mut LinkCtx) {
        let (lat, lon) = (f64::from(f.lat) * 1e-7, f64::from(f.lon) * 1e-7);
        let valid = f.est_capabilities & EST_POS != 0
            && (-90.0..=90.0).contains(&lat)
            && (-180.0..=180.0).contains(&lon)
            && f.alt.is_finite();
        if !valid {
            self.setpoints_ignored += 1;
            return;
        }
        let (n, e, d) = self.origin.to_local(lat, lon, f64::from(f.alt));
        let vel =
            (f.est_capabilities & EST_VEL != 0 && f.vel.iter().all(|v| v.is_finite())).then(|| {
                Vec3::new(
                    f64::from(f.vel[0]),
                    f64::from(f.vel[1]),
                    f64::from(f.vel[2]),
                )
            });
        let t = FollowTarget {
            pos_ned_m: Vec3::new(n, e, d),
            vel_ned_m_s: vel,
        };
        if ctx.vehicle.set_follow_target(ctx.now_s, t).is_err() {
            self.setpoints_ignored += 1;
        }
    }
}
