//! Navigation commands: DO_REPOSITION (COMMAND_LONG and COMMAND_INT), DO_CHANGE_SPEED,
//! DO_SET_HOME, DO_SET_ROI_LOCATION / DO_SET_ROI_NONE, DO_SET_MODE. Decisions (with PX4's source
//! for each): docs/commands.md.
//!
//! Positions arrive as lat/lon degrees ([`Command::lat_lon_deg`], COMMAND_INT already scaled by
//! 1e-7 with INT32_MAX = NaN = unset) and altitude p7, AMSL (COMMAND_LONG, COMMAND_INT global
//! frames) or above home (COMMAND_INT relative-altitude frames). A latitude outside [-90, 90], a
//! longitude outside [-180, 180], an infinite value, or NaN where NaN does not mean "unset" is
//! DENIED and changes nothing.
//!
//! May use the bridge, the context, px4 encodings, geo and `firmware`.

use super::commands::Command;
use super::Bridge;
use crate::mavlink::context::LinkCtx;
use crate::mavlink::px4;
use ::mavlink::dialects::common::{MavFrame, MavResult};
use firmware::commander::{FlightMode, Refusal, Request};
use firmware::Vec3;

use MavResult::{
    MAV_RESULT_ACCEPTED as ACCEPTED, MAV_RESULT_DENIED as DENIED,
    MAV_RESULT_TEMPORARILY_REJECTED as TEMPORARILY_REJECTED,
};

/// MAV_DO_REPOSITION_FLAGS_CHANGE_MODE: DO_REPOSITION p2 bit 0, switch to Hold.
pub const REPOSITION_FLAG_CHANGE_MODE: u32 = 1;

/// A valid geodetic position: |lat| <= 90, |lon| <= 180 deg, both finite.
pub fn lat_lon_valid(lat_deg: f64, lon_deg: f64) -> bool {
    lat_deg.is_finite() && lon_deg.is_finite() && lat_deg.abs() <= 90.0 && lon_deg.abs() <= 180.0
}

impl Bridge {
    /// The result of `req` now: the commander's refusal of a bad parameter is DENIED, any other
    /// refusal TEMPORARILY_REJECTED (with its STATUSTEXT).
    pub(super) fn request_result(&mut self, req: Request, ctx: &mut LinkCtx) -> MavResult {
        match ctx.vehicle.request(ctx.now_s, req, ctx.state, ctx.sensors) {
            Ok(()) => ACCEPTED,
            Err(r) if r.is_no_op() => ACCEPTED,
            Err(r) => {
                self.refused(r);
                if r == Refusal::InvalidParameter {
                    DENIED
                } else {
                    TEMPORARILY_REJECTED
                }
            }
        }
    }

    /// Local z (NED, m) of altitude `alt_m` in `frame` (COMMAND_LONG: `None`, AMSL).
    fn local_z(&self, frame: Option<MavFrame>, alt_m: f64, ctx: &LinkCtx) -> Option<f64> {
        match frame {
            None | Some(MavFrame::MAV_FRAME_GLOBAL | MavFrame::MAV_FRAME_GLOBAL_INT) => {
                Some(self.origin.alt_amsl_m - alt_m)
            }
            Some(
                MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
                | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            ) => Some(ctx.home_z_m() - alt_m),
            _ => None,
        }
    }

    /// DO_REPOSITION (MAVSDK `goto_location`, QGC Pause / Change Altitude / Go to location):
    /// p1 ground speed m/s (NaN or <= 0: default), p2 flags (bit 0: switch to Hold), p4 yaw rad
    /// (NaN: keep), p5/p6 lat/lon and p7 altitude (NaN: keep, i.e. where the vehicle stops
    /// braking now, PX4's braking point).
    /// As PX4: the commander switches to Hold when the flag is set (always allowed while
    /// disarmed); the navigator flies to the point only while armed and in Hold.
    pub(super) fn reposition(&mut self, c: &Command, ctx: &mut LinkCtx) -> MavResult {
        let p = &c.params;
        let (lat, lon) = c.lat_lon_deg;
        let flags = if p[1].is_nan() {
            0
        } else if p[1].is_finite() && p[1] >= 0.0 {
            p[1] as u32
        } else {
            return DENIED;
        };
        let keep_xy = lat.is_nan() && lon.is_nan();
        if (!keep_xy && !lat_lon_valid(lat, lon))
            || p[6].is_infinite()
            || p[3].is_infinite()
            || p[0].is_infinite()
        {
            return DENIED;
        }
        let alt = f64::from(p[6]);
        // NaN stays NaN: the commander keeps that coordinate (the point where it stops).
        let Some(z_target) = (if alt.is_nan() {
            Some(f64::NAN)
        } else {
            self.local_z(c.frame, alt, ctx)
        }) else {
            return DENIED;
        };
        let change_mode = flags & REPOSITION_FLAG_CHANGE_MODE != 0;
        let cmdr = ctx.vehicle.commander();
        if !cmdr.armed() {
            return if change_mode {
                self.request_result(Request::SetMode(FlightMode::Hold), ctx)
            } else {
                ACCEPTED
            };
        }
        if !change_mode && cmdr.mode() != FlightMode::Hold {
            return ACCEPTED;
        }
        let (n, e) = if keep_xy {
            (f64::NAN, f64::NAN)
        } else {
            let (n, e, _) = self.origin.to_local(lat, lon, 0.0);
            (n, e)
        };
        // p4 yaw in radians, as PX4's navigator reads it and MAVSDK's goto_location sends it
        // (the MAVLink spec says degrees; PX4 and its clients use radians).
        let req = Request::Reposition {
            pos_ned_m: Vec3::new(n, e, z_target),
            yaw_rad: p[3].is_finite().then(|| f64::from(p[3])),
            speed_m_s: (p[0].is_finite() && p[0] > 0.0).then(|| f64::from(p[0])),
        };
        self.request_result(req, ctx)
    }

    /// DO_SET_HOME: p1 > 0.5 the current position (TEMPORARILY_REJECTED without one); else
    /// p5/p6 lat/lon and p7 altitude AMSL, all finite and valid (else DENIED).
    pub(super) fn set_home(&mut self, c: &Command, ctx: &mut LinkCtx) -> MavResult {
        let p = &c.params;
        if p[0].is_infinite() {
            return DENIED;
        }
        let pos = if p[0] > 0.5 {
            None
        } else {
            let (lat, lon) = c.lat_lon_deg;
            if !lat_lon_valid(lat, lon) || !p[6].is_finite() {
                return DENIED;
            }
            let (n, e, d) = self.origin.to_local(lat, lon, f64::from(p[6]));
            Some(Vec3::new(n, e, d))
        };
        self.request_result(Request::SetHome { pos_ned_m: pos }, ctx)
    }

    /// DO_SET_ROI_LOCATION (p5/p6 lat/lon required, p7 altitude, NaN: home's) or
    /// DO_SET_ROI_NONE.
    pub(super) fn roi(&mut self, c: &Command, ctx: &LinkCtx) -> Result<Request, MavResult> {
        if c.command == ::mavlink::dialects::common::MavCmd::MAV_CMD_DO_SET_ROI_NONE {
            return Ok(Request::SetRoi { roi_ned_m: None });
        }
        let (lat, lon) = c.lat_lon_deg;
        let alt = f64::from(c.params[6]);
        if !lat_lon_valid(lat, lon) || alt.is_infinite() {
            return Err(DENIED);
        }
        let z = if alt.is_nan() {
            Some(ctx.home_z_m())
        } else {
            self.local_z(c.frame, alt, ctx)
        };
        let z = z.ok_or(DENIED)?;
        let (n, e, _) = self.origin.to_local(lat, lon, 0.0);
        Ok(Request::SetRoi {
            roi_ned_m: Some(Vec3::new(n, e, z)),
        })
    }
}

/// DO_SET_MODE: p1 base mode, p2 PX4 main mode, p3 sub mode (NaN: 0). With
/// CUSTOM_MODE_ENABLED the PX4 custom mode; without it the base-mode flags as PX4 reads them
/// (AUTO -> Mission, MANUAL_INPUT + GUIDED -> Position, + STABILIZE -> Stabilized, else Manual).
/// NaN p1/p2 or values outside 0..=255: DENIED; an unknown main or sub mode:
/// TEMPORARILY_REJECTED (PX4 "Unsupported auto mode").
pub fn do_set_mode(p: &[f32; 7]) -> Result<Request, MavResult> {
    let byte = |x: f32| (x.is_finite() && (0.0..=255.0).contains(&x)).then_some(x as u8);
    let sub = if p[2].is_nan() { Some(0) } else { byte(p[2]) };
    let (Some(base), Some(main), Some(sub)) = (byte(p[0]), byte(p[1]), sub) else {
        return Err(DENIED);
    };
    if base & 1 == 0 {
        const GUIDED: u8 = 8;
        const STABILIZE: u8 = 16;
        const AUTO: u8 = 4;
        const MANUAL_INPUT: u8 = 64;
        let mode = if base & AUTO != 0 {
            FlightMode::Mission
        } else if base & MANUAL_INPUT != 0 && base & GUIDED != 0 {
            FlightMode::PosCtl
        } else if base & MANUAL_INPUT != 0 && base & STABILIZE != 0 {
            FlightMode::Stabilized
        } else if base & MANUAL_INPUT != 0 {
            FlightMode::Manual
        } else {
            return Err(ACCEPTED);
        };
        return Ok(Request::SetMode(mode));
    }
    px4::mode_from_main_sub(main, sub)
        .map(Request::SetMode)
        .ok_or(TEMPORARILY_REJECTED)
}

/// DO_CHANGE_SPEED: p1 speed type (0 airspeed, 1 ground speed: the horizontal speed; 2 climb,
/// 3 descent: accepted and ignored, PX4 multicopters fly MPC_Z_* limits), p2 speed m/s (> 0; -1
/// no change; -2 the default), p3 throttle (ignored). `Ok(None)`: ACCEPTED, nothing to do;
/// NaN, a bad type or a speed <= 0 other than -1/-2: DENIED.
pub fn change_speed(p: &[f32; 7]) -> Result<Option<Request>, MavResult> {
    let kind = p[0];
    if !(kind.is_finite() && kind.fract() == 0.0 && (0.0..=3.0).contains(&kind)) {
        return Err(DENIED);
    }
    let s = p[1];
    if !s.is_finite() {
        return Err(DENIED);
    }
    let speed = if s == -1.0 {
        return Ok(None);
    } else if s == -2.0 {
        None
    } else if s > 0.0 {
        Some(f64::from(s))
    } else {
        return Err(DENIED);
    };
    if kind >= 2.0 {
        return Ok(None);
    }
    Ok(Some(Request::ChangeSpeed { speed_m_s: speed }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mavlink::bridge::commands::int_to_deg;

    #[test]
    fn command_int_xy_are_deg_e7_and_int32_max_is_unset() {
        assert_eq!(int_to_deg(473_977_420), 47.397742);
        assert_eq!(int_to_deg(-1_800_000_000), -180.0);
        assert!(int_to_deg(i32::MAX).is_nan());
    }

    #[test]
    fn lat_lon_out_of_range_is_invalid() {
        assert!(lat_lon_valid(47.4, 8.5));
        assert!(lat_lon_valid(-90.0, 180.0));
        for (lat, lon) in [
            (91.0, 0.0),
            (0.0, 180.5),
            (f64::NAN, 0.0),
            (f64::INFINITY, 0.0),
        ] {
            assert!(!lat_lon_valid(lat, lon), "{lat} {lon}");
        }
    }

    #[test]
    fn change_speed_follows_the_mavlink_special_values() {
        let p = |t: f32, s: f32| [t, s, -1.0, 0.0, 0.0, 0.0, 0.0];
        assert_eq!(
            change_speed(&p(1.0, 3.0)),
            Ok(Some(Request::ChangeSpeed {
                speed_m_s: Some(3.0)
            }))
        );
        assert_eq!(change_speed(&p(1.0, -1.0)), Ok(None));
        assert_eq!(
            change_speed(&p(0.0, -2.0)),
            Ok(Some(Request::ChangeSpeed { speed_m_s: None }))
        );
        assert_eq!(change_speed(&p(2.0, 1.0)), Ok(None));
        for bad in [
            p(1.0, f32::NAN),
            p(1.0, 0.0),
            p(1.0, -3.0),
            p(4.0, 1.0),
            p(f32::NAN, 1.0),
        ] {
            assert_eq!(change_speed(&bad), Err(DENIED), "{bad:?}");
        }
    }
}
