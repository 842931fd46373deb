//! Where the current mission item sends the vehicle ([`NavTarget`]) and when a position is
//! reached: an `impl Mission` block of the executor.

use super::executor::Mission;
use super::items::{Altitude, MissionItem};
use crate::commander::{Commander, Context, NavTarget};
use crate::{Real, Vec3};
use nalgebra::ComplexField;

impl Mission {
    /// Home altitude, NED z, m (the vehicle's own without a home).
    pub(super) fn home_z(commander: &Commander, ctx: &Context) -> Real {
        commander
            .home_ned_m()
            .map(|h| h.z)
            .unwrap_or(ctx.state.pos_ned_m.z)
    }

    /// NED z of an item altitude, m.
    pub(super) fn resolve(&self, alt: Altitude, commander: &Commander, ctx: &Context) -> Real {
        match alt {
            Altitude::Ned(z) => z,
            Altitude::AboveHome(a) => Self::home_z(commander, ctx) - a,
        }
    }

    /// The item's north/east, or where the vehicle was when the item started, m.
    pub(super) fn ne_or_here(&self, ne: Option<[Real; 2]>) -> [Real; 2] {
        ne.unwrap_or([self.here_ned_m.x, self.here_ned_m.y])
    }

    /// The commander target of the current item (`None` for items without one).
    pub(super) fn target(&self, commander: &Commander, ctx: &Context) -> Option<NavTarget> {
        let item = *self.plan.get(self.current)?;
        let mk = |ne: [Real; 2], z: Real, yaw: Option<Real>, land: bool| NavTarget {
            pos_ned_m: Vec3::new(ne[0], ne[1], z),
            yaw_rad: yaw,
            speed_m_s: self.speed_m_s,
            land,
        };
        match item {
            MissionItem::Waypoint {
                ne_m, alt, yaw_rad, ..
            } => Some(mk(ne_m, self.resolve(alt, commander, ctx), yaw_rad, false)),
            MissionItem::Takeoff { ne_m, alt, yaw_rad } => {
                // Never descend to a takeoff altitude below the vehicle.
                let z = crate::fastmath::min(self.resolve(alt, commander, ctx), self.here_ned_m.z);
                Some(mk(self.ne_or_here(ne_m), z, yaw_rad, false))
            }
            MissionItem::Land { ne_m, yaw_rad } => {
                Some(mk(self.ne_or_here(ne_m), self.here_ned_m.z, yaw_rad, true))
            }
            MissionItem::LoiterTime { ne_m, alt, .. } => {
                let z = alt
                    .map(|a| self.resolve(a, commander, ctx))
                    .unwrap_or(self.here_ned_m.z);
                Some(mk(self.ne_or_here(ne_m), z, None, false))
            }
            MissionItem::LoiterUnlimited { ne_m, alt, yaw_rad } => {
                let z = alt
                    .map(|a| self.resolve(a, commander, ctx))
                    .unwrap_or(self.here_ned_m.z);
                Some(mk(self.ne_or_here(ne_m), z, yaw_rad, false))
            }
            MissionItem::LoiterToAlt { ne_m, alt } => {
                let z = self.resolve(alt, commander, ctx);
                Some(mk(self.ne_or_here(ne_m), z, None, false))
            }
            _ => None,
        }
    }

    /// Within `radius` (`None`: NAV_ACC_RAD) horizontally and NAV_MC_ALT_RAD vertically of the
    /// current item's target (true for items without one).
    pub(super) fn position_reached(
        &self,
        radius: Option<Real>,
        commander: &Commander,
        ctx: &Context,
    ) -> bool {
        let Some(t) = self.target(commander, ctx) else {
            return true;
        };
        let p = ctx.params;
        let d = ctx.state.pos_ned_m - t.pos_ned_m;
        let r = radius.unwrap_or(p.nav_acc_rad_m());
        crate::fastmath::sqrt_cold(d.x * d.x + d.y * d.y) <= r
            && ComplexField::abs(d.z) <= p.nav_mc_alt_rad_m()
    }
}
