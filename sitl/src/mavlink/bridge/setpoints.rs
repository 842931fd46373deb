//! Setpoints: SET_POSITION_TARGET_LOCAL_NED, SET_POSITION_TARGET_GLOBAL_INT and
//! SET_ATTITUDE_TARGET -> firmware offboard setpoints; MANUAL_CONTROL -> manual input.
//!
//! A setpoint with a used field that is not finite, or in an unsupported frame, is ignored (and
//! counted in [`Bridge::setpoints_ignored`]). May use the bridge, the context, geo and `firmware`.

use super::Bridge;
use crate::mavlink::context::LinkCtx;
use crate::mavlink::geo::GeoOrigin;
use ::mavlink::dialects::common::{
    MavFrame, MANUAL_CONTROL_DATA, SET_ATTITUDE_TARGET_DATA, SET_POSITION_TARGET_GLOBAL_INT_DATA,
    SET_POSITION_TARGET_LOCAL_NED_DATA,
};
use firmware::commander::{
    AttitudeSetpoint, LocalSetpoint, ManualInput, OffboardSetpoint, RatesSetpoint,
};
use firmware::state::VehicleState;
use firmware::{Mat3, Vec3};
use nalgebra::{Quaternion, UnitQuaternion};

/// POSITION_TARGET_TYPEMASK bits: x, y, z ignored.
const IGNORE_POS: u16 = 0b111;
/// vx, vy, vz ignored.
const IGNORE_VEL: u16 = 0b111_000;
/// afx, afy, afz ignored.
const IGNORE_ACC: u16 = 0b111_000_000;
/// yaw ignored.
const IGNORE_YAW: u16 = 1024;
/// yaw rate ignored.
const IGNORE_YAW_RATE: u16 = 2048;

/// ATTITUDE_TARGET_TYPEMASK: body yaw rate ignored.
const ATT_IGNORE_YAW_RATE: u8 = 4;
/// throttle ignored.
const ATT_IGNORE_THRUST: u8 = 64;
/// attitude ignored (then body rates are the setpoint).
const ATT_IGNORE_ATTITUDE: u8 = 128;

/// MANUAL_CONTROL: an axis with this value is invalid (not sent).
const AXIS_UNUSED: i16 = i16::MAX;

impl Bridge {
    pub(super) fn position_target_local(
        &mut self,
        s: &SET_POSITION_TARGET_LOCAL_NED_DATA,
        ctx: &mut LinkCtx,
    ) {
        let sp = local_setpoint(s, ctx.state);
        self.offboard(ctx, sp);
    }

    pub(super) fn position_target_global(
        &mut self,
        s: &SET_POSITION_TARGET_GLOBAL_INT_DATA,
        ctx: &mut LinkCtx,
    ) {
        let sp = global_setpoint(s, &self.origin, ctx.home_z_m());
        self.offboard(ctx, sp);
    }

    pub(super) fn attitude_target(&mut self, s: &SET_ATTITUDE_TARGET_DATA, ctx: &mut LinkCtx) {
        let sp = attitude_setpoint(s);
        self.offboard(ctx, sp);
    }

    fn offboard(&mut self, ctx: &mut LinkCtx, sp: Option<OffboardSetpoint>) {
        match sp {
            Some(sp) if ctx.vehicle.set_offboard_setpoint(ctx.now_s, sp).is_ok() => {}
            _ => self.setpoints_ignored += 1,
        }
    }

    /// MANUAL_CONTROL: x, y, r in -1000..1000, z (throttle) in 0..1000, to -1..1 and 0..1;
    /// unused axes centred (throttle 0.5).
    pub(super) fn manual_control(&mut self, m: &MANUAL_CONTROL_DATA, ctx: &mut LinkCtx) {
        if m.target != 0 && m.target != self.system_id {
            return;
        }
        let axis = |a: i16| {
            if a == AXIS_UNUSED {
                0.0
            } else {
                f64::from(a) / 1000.0
            }
        };
        let z = if m.z == AXIS_UNUSED {
            0.5
        } else {
            f64::from(m.z) / 1000.0
        };
        let input = ManualInput {
            x: axis(m.x),
            y: axis(m.y),
            z,
            r: axis(m.r),
        };
        if ctx.vehicle.set_manual_input(ctx.now_s, input).is_err() {
            self.setpoints_ignored += 1;
        }
    }
}

fn finite(v: f32) -> bool {
    v.is_finite()
}

/// SET_POSITION_TARGET_LOCAL_NED: LOCAL_NED / LOCAL_OFFSET_NED (world NED, m, m/s, m/s^2) or
/// BODY_NED / BODY_OFFSET_NED (heading-aligned; positions are offsets from the vehicle `st`).
pub fn local_setpoint(
    s: &SET_POSITION_TARGET_LOCAL_NED_DATA,
    st: &VehicleState,
) -> Option<OffboardSetpoint> {
    let mask = s.type_mask.bits();
    let yaw_now = firmware::so3::euler_zyx(&st.rot_frd_to_ned).z;
    let (rot, body) = match s.coordinate_frame {
        MavFrame::MAV_FRAME_LOCAL_NED | MavFrame::MAV_FRAME_LOCAL_OFFSET_NED => {
            (Mat3::identity(), false)
        }
        MavFrame::MAV_FRAME_BODY_NED | MavFrame::MAV_FRAME_BODY_OFFSET_NED => {
            (firmware::so3::rot_from_euler_zyx(0.0, 0.0, yaw_now), true)
        }
        _ => return None,
    };
    let vec = |a: f32, b: f32, c: f32| -> Option<Vec3> {
        (finite(a) && finite(b) && finite(c))
            .then(|| rot * Vec3::new(f64::from(a), f64::from(b), f64::from(c)))
    };
    let pos = if mask & IGNORE_POS != IGNORE_POS {
        let p = vec(s.x, s.y, s.z)?;
        Some(if body { st.pos_ned_m + p } else { p })
    } else {
        None
    };
    let vel = if mask & IGNORE_VEL != IGNORE_VEL {
        Some(vec(s.vx, s.vy, s.vz)?)
    } else {
        None
    };
    let acc = if mask & IGNORE_ACC != IGNORE_ACC {
        Some(vec(s.afx, s.afy, s.afz)?)
    } else {
        None
    };
    let yaw = optional(mask & IGNORE_YAW == 0, s.yaw)?;
    let yaw_rate = optional(mask & IGNORE_YAW_RATE == 0, s.yaw_rate)?;
    if pos.is_none() && vel.is_none() && acc.is_none() {
        return None;
    }
    Some(OffboardSetpoint::Local(LocalSetpoint {
        pos_ned_m: pos,
        vel_ned_m_s: vel,
        acc_ned_m_s2: acc,
        yaw_rad: yaw,
        yaw_rate_rad_s: yaw_rate,
    }))
}

/// A used scalar: `Some(None)` unused, `Some(Some(x))` used and finite, `None` used and not finite.
fn optional(used: bool, x: f32) -> Option<Option<f64>> {
    if used {
        finite(x).then_some(Some(f64::from(x)))
    } else {
        Some(None)
    }
}

/// SET_POSITION_TARGET_GLOBAL_INT: lat/lon 1e-7 deg, alt m AMSL (GLOBAL, GLOBAL_INT) or above home
/// (RELATIVE_ALT*, TERRAIN_ALT*; `home_z_m` is home's local z), velocity NED m/s, yaw rad.
pub fn global_setpoint(
    s: &SET_POSITION_TARGET_GLOBAL_INT_DATA,
    origin: &GeoOrigin,
    home_z_m: f64,
) -> Option<OffboardSetpoint> {
    let mask = s.type_mask.bits();
    let pos = if mask & IGNORE_POS != IGNORE_POS {
        if !finite(s.alt) || (s.lat_int == 0 && s.lon_int == 0) {
            return None;
        }
        let (n, e, d_amsl) = origin.to_local(
            f64::from(s.lat_int) * 1e-7,
            f64::from(s.lon_int) * 1e-7,
            f64::from(s.alt),
        );
        let d = match s.coordinate_frame {
            MavFrame::MAV_FRAME_GLOBAL | MavFrame::MAV_FRAME_GLOBAL_INT => d_amsl,
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
            | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
            | MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT
            | MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT => home_z_m - f64::from(s.alt),
            _ => return None,
        };
        Some(Vec3::new(n, e, d))
    } else {
        None
    };
    let vel = if mask & IGNORE_VEL != IGNORE_VEL {
        if !(finite(s.vx) && finite(s.vy) && finite(s.vz)) {
            return None;
        }
        Some(Vec3::new(f64::from(s.vx), f64::from(s.vy), f64::from(s.vz)))
    } else {
        None
    };
    let yaw = optional(mask & IGNORE_YAW == 0, s.yaw)?;
    if pos.is_none() && vel.is_none() {
        return None;
    }
    Some(OffboardSetpoint::Local(LocalSetpoint {
        pos_ned_m: pos,
        vel_ned_m_s: vel,
        acc_ned_m_s2: None,
        yaw_rad: yaw,
        yaw_rate_rad_s: None,
    }))
}

/// SET_ATTITUDE_TARGET: quaternion FRD -> NED (w, x, y, z; norm within 0.1 of 1) with optional
/// body yaw rate, or body rates FRD rad/s; thrust 0..1 (required).
pub fn attitude_setpoint(s: &SET_ATTITUDE_TARGET_DATA) -> Option<OffboardSetpoint> {
    let mask = s.type_mask.bits();
    if !finite(s.thrust) || !(0.0..=1.0).contains(&s.thrust) || mask & ATT_IGNORE_THRUST != 0 {
        return None;
    }
    let thrust = f64::from(s.thrust);
    if mask & ATT_IGNORE_ATTITUDE == 0 {
        let q = s.q;
        if !q.iter().all(|c| c.is_finite()) {
            return None;
        }
        let q = Quaternion::new(
            f64::from(q[0]),
            f64::from(q[1]),
            f64::from(q[2]),
            f64::from(q[3]),
        );
        if (q.norm() - 1.0).abs() > 0.1 {
            return None;
        }
        let r = UnitQuaternion::from_quaternion(q)
            .to_rotation_matrix()
            .into_inner();
        let yaw_rate = if mask & ATT_IGNORE_YAW_RATE == 0 && finite(s.body_yaw_rate) {
            f64::from(s.body_yaw_rate)
        } else {
            0.0
        };
        Some(OffboardSetpoint::Attitude(AttitudeSetpoint {
            rot_frd_to_ned: r,
            yaw_rate_rad_s: yaw_rate,
            thrust,
        }))
    } else {
        let rates = [s.body_roll_rate, s.body_pitch_rate, s.body_yaw_rate];
        if rates.iter().any(|r| !r.is_finite()) {
            return None;
        }
        Some(OffboardSetpoint::Rates(RatesSetpoint {
            rate_frd_rad_s: Vec3::new(
                f64::from(rates[0]),
                f64::from(rates[1]),
                f64::from(rates[2]),
            ),
            thrust,
        }))
    }
}
