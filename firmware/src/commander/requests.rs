//! Requests to the commander and their refusals: arming, disarming, takeoff, mode changes,
//! reposition, home.

use super::events::{DisarmReason, Event};
use super::inputs::{opt_ok, vec_finite, Context};
use super::modes::{per_mode, FlightMode};
use super::orbit::OrbitRequest;
use super::shaper::wrap_yaw_or_zero;
use super::{AutoGoal, Commander, ARM_MAX_TILT_RAD};
use crate::estimation::EstimatorFail;
use crate::{Real, Vec3};
use nalgebra::ComplexField;

/// A request to the commander (from MAVLink commands, scenario scripts, tests).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Request {
    /// Arm; `force` skips the pre-arm checks (MAVLink p2 = 21196).
    Arm {
        /// Skip pre-arm checks.
        force: bool,
    },
    /// Disarm; `force` also in the air (kill).
    Disarm {
        /// Disarm even when not landed.
        force: bool,
    },
    /// Take off to `altitude_above_home_m` (None = MIS_TAKEOFF_ALT) and hold. The link converts
    /// an AMSL altitude (QGC p7) to above-home; NaN from MAVSDK means None.
    Takeoff {
        /// Target altitude above home, m, >= 0.
        altitude_above_home_m: Option<Real>,
    },
    /// Land at the current position.
    Land,
    /// Return home and land (same as `SetMode(Rtl)`).
    ReturnToLaunch,
    /// Switch mode.
    SetMode(FlightMode),
    /// Fly to a position and hold there (DO_REPOSITION, MAVSDK goto): mode becomes Hold.
    Reposition {
        /// Target, NED, m. NaN north and east (both) or NaN down: that coordinate of the point
        /// where the vehicle stops braking now (QGC's Pause and Change Altitude).
        pos_ned_m: Vec3,
        /// Heading at the target, rad; None keeps the heading.
        yaw_rad: Option<Real>,
        /// Horizontal speed, m/s; None = MPC_XY_CRUISE.
        speed_m_s: Option<Real>,
    },
    /// Set home (DO_SET_HOME): `None` = the current position.
    SetHome {
        /// Home, NED, m.
        pos_ned_m: Option<Vec3>,
    },
    /// Point the heading of Hold, Mission and Orbit at a location (DO_SET_ROI_LOCATION), or
    /// stop (`None`, DO_SET_ROI_NONE). See `commander::roi`.
    SetRoi {
        /// Region of interest, NED, m.
        roi_ned_m: Option<Vec3>,
    },
    /// Change the horizontal speed of the auto modes (DO_CHANGE_SPEED); `None` = MPC_XY_CRUISE.
    /// See `commander::cruise`.
    ChangeSpeed {
        /// Speed, m/s, in (0, MPC_XY_VEL_MAX].
        speed_m_s: Option<Real>,
    },
    /// Flight termination (MAV_CMD_DO_FLIGHTTERMINATION p1 = 1): motors off at once, latched
    /// until `Vehicle::reboot` (arming refused meanwhile). Refused while disarmed
    /// ([`Refusal::TerminationNotArmed`], PX4 answers DENIED).
    FlightTermination,
    /// Orbit (MAV_CMD_DO_ORBIT): enter Orbit mode or change the running orbit (`orbit.rs`).
    /// Needs armed and flying ([`Refusal::OrbitNotFlying`]); out-of-range values are
    /// [`Refusal::InvalidParameter`].
    Orbit(OrbitRequest),
}

/// Why a request was refused; a refused request changed nothing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Refusal {
    /// Arm while armed (no-op; PX4 ACKs ACCEPTED).
    AlreadyArmed,
    /// Disarm while disarmed (no-op; PX4 ACKs ACCEPTED).
    AlreadyDisarmed,
    /// Arming while not landed.
    ArmNotLanded,
    /// Arming with tilt above 30 deg.
    ArmNotLevel,
    /// Arming with battery at or below BAT_LOW_THR.
    ArmBatteryLow,
    /// Arming with a non-finite state.
    ArmInvalidState,
    /// Arming in a mode that needs a position without one.
    ArmNoPosition,
    /// Arming in a manual mode without manual input.
    ArmNoManualControl,
    /// Arming in Offboard without a recent setpoint.
    ArmNoOffboardSetpoint,
    /// Arming in Mission without a mission.
    ArmNoMission,
    /// Arming in a mode that prevents it (Land, Return).
    ArmModePrevents(FlightMode),
    /// Arming outside the geofence zones while GF_ACTION is not 0 (PX4's pre-arm check).
    ArmOutsideGeofence,
    /// Disarming (not forced) while not landed.
    DisarmNotLanded,
    /// Takeoff while disarmed.
    TakeoffNotArmed,
    /// Mode needs a position estimate.
    NoPosition(FlightMode),
    /// Mode needs manual input.
    NoManualControl(FlightMode),
    /// Offboard without a setpoint younger than COM_OF_LOSS_T.
    NoOffboardSetpoint,
    /// Mission mode without a valid mission.
    NoMission,
    /// Return without a home position.
    NoHome,
    /// Reposition while not flying.
    RepositionNotFlying,
    /// A command that needs the current position without a valid estimate (DO_SET_HOME current).
    NoPositionEstimate,
    /// A parameter of the request is not finite or out of range.
    InvalidParameter,
    /// A setpoint or manual input with non-finite or out-of-range values (ignored).
    InvalidSetpoint,
    /// Flight termination requested while disarmed.
    TerminationNotArmed,
    /// Arming (forced or not) after a flight termination, before a reboot.
    Terminated,
    /// Orbit while disarmed or landed.
    OrbitNotFlying,
    /// Arming while the onboard estimator is not ready (PX4's "Preflight Fail: ..." texts).
    ArmEstimator(EstimatorFail),
}

impl Refusal {
    /// Text for STATUSTEXT (at most 50 characters).
    pub fn reason(self) -> &'static str {
        match self {
            Refusal::AlreadyArmed => "Arming denied: already armed",
            Refusal::AlreadyDisarmed => "Disarming denied: already disarmed",
            Refusal::ArmNotLanded => "Arming denied: not landed",
            Refusal::ArmNotLevel => "Arming denied: attitude not level",
            Refusal::ArmBatteryLow => "Arming denied: low battery",
            Refusal::ArmInvalidState => "Arming denied: invalid state estimate",
            Refusal::ArmNoPosition => "Arming denied: no position estimate",
            Refusal::ArmNoManualControl => "Arming denied: no manual control input",
            Refusal::ArmNoOffboardSetpoint => "Arming denied: no offboard setpoint",
            Refusal::ArmNoMission => "Arming denied: no valid mission",
            Refusal::ArmOutsideGeofence => "Arming denied: vehicle outside geofence",
            Refusal::ArmModePrevents(m) => per_mode!(m, "Arming denied: not possible in ", " mode"),
            Refusal::DisarmNotLanded => "Disarming denied: not landed",
            Refusal::TakeoffNotArmed => "Takeoff denied: not armed",
            Refusal::NoPosition(m) => per_mode!(m, "Switching to ", " denied: no position"),
            Refusal::NoManualControl(m) => {
                per_mode!(m, "Switching to ", " denied: no manual input")
            }
            Refusal::NoOffboardSetpoint => "Switching to Offboard denied: no setpoint",
            Refusal::NoMission => "Switching to Mission denied: no valid mission",
            Refusal::NoHome => "Switching to Return denied: no home position",
            Refusal::RepositionNotFlying => "Reposition denied: not flying",
            Refusal::NoPositionEstimate => "Command denied: no position estimate",
            Refusal::InvalidParameter => "Command denied: invalid parameter",
            Refusal::InvalidSetpoint => "Setpoint ignored: invalid value",
            Refusal::TerminationNotArmed => "Termination denied: not armed",
            Refusal::Terminated => "Arming denied: flight terminated, reboot",
            Refusal::OrbitNotFlying => "Orbit command rejected: not flying",
            Refusal::ArmEstimator(e) => e.text(),
        }
    }

    /// The request asked for the state the vehicle is already in. PX4 ACKs these ACCEPTED
    /// (TRANSITION_NOT_CHANGED); the link should too, without a STATUSTEXT.
    pub fn is_no_op(self) -> bool {
        matches!(self, Refusal::AlreadyArmed | Refusal::AlreadyDisarmed)
    }
}

impl core::fmt::Display for Refusal {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.reason())
    }
}

impl Commander {
    /// Handle a request. On `Err` nothing changed.
    pub fn request(&mut self, now_s: Real, req: Request, ctx: &Context) -> Result<(), Refusal> {
        match req {
            Request::Arm { force } => self.try_arm(now_s, force, ctx),
            Request::Disarm { force } => {
                if !self.armed {
                    return Err(Refusal::AlreadyDisarmed);
                }
                if !force && !self.land.landed() {
                    return Err(Refusal::DisarmNotLanded);
                }
                self.disarm(
                    if force {
                        DisarmReason::Forced
                    } else {
                        DisarmReason::Command
                    },
                    ctx,
                );
                Ok(())
            }
            Request::Takeoff {
                altitude_above_home_m,
            } => self.takeoff_request(altitude_above_home_m, now_s, ctx),
            Request::Land => self.user_mode(FlightMode::Land, now_s, ctx),
            Request::ReturnToLaunch => self.user_mode(FlightMode::Rtl, now_s, ctx),
            Request::SetMode(m) => self.user_mode(m, now_s, ctx),
            Request::Reposition {
                pos_ned_m,
                yaw_rad,
                speed_m_s,
            } => {
                let q = pos_ned_m;
                if q.iter().any(|c| c.is_infinite())
                    || q.x.is_nan() != q.y.is_nan()
                    || !opt_ok(yaw_rad)
                    || !speed_m_s.is_none_or(|s| s.is_finite() && s > 0.0)
                {
                    return Err(Refusal::InvalidParameter);
                }
                if !self.armed || self.land.landed() {
                    return Err(Refusal::RepositionNotFlying);
                }
                self.check_mode(FlightMode::Hold, now_s, ctx)?;
                // NaN: where the vehicle stops braking (QGC's Pause; PX4 navigator's braking
                // point for a reposition without a position).
                let stop = self.stop_point(ctx);
                let keep = |c: Real, s: Real| if c.is_nan() { s } else { c };
                let target = Vec3::new(keep(q.x, stop.x), keep(q.y, stop.y), keep(q.z, stop.z));
                if self.mode != FlightMode::Hold {
                    self.set_mode(FlightMode::Hold, None, ctx);
                }
                self.failsafe.action = None;
                let p = ctx.params;
                self.auto = AutoGoal {
                    pos: target,
                    yaw: yaw_rad.map(wrap_yaw_or_zero).unwrap_or(self.auto.yaw),
                    speed_xy: speed_m_s.unwrap_or(p.mpc_xy_cruise_m_s()),
                    climb: p.mpc_z_vel_max_up_m_s(),
                };
                Ok(())
            }
            Request::SetHome { pos_ned_m } => {
                let home = match pos_ned_m {
                    Some(h) if vec_finite(&h) => h,
                    Some(_) => return Err(Refusal::InvalidParameter),
                    None if ctx.position_valid && vec_finite(&ctx.state.pos_ned_m) => {
                        ctx.state.pos_ned_m
                    }
                    None => return Err(Refusal::NoPositionEstimate),
                };
                self.home = Some(home);
                self.events.push(Event::HomeSet);
                Ok(())
            }
            Request::Orbit(o) => self.request_orbit(now_s, o, ctx),
            Request::SetRoi { roi_ned_m } => self.set_roi(roi_ned_m, ctx),
            Request::ChangeSpeed { speed_m_s } => self.change_speed(speed_m_s, ctx),
            Request::FlightTermination => {
                if !self.armed {
                    return Err(Refusal::TerminationNotArmed);
                }
                self.terminate(ctx);
                Ok(())
            }
        }
    }

    /// Flight termination (command, failure detector, or a Terminate failsafe): latched, event
    /// [`Event::Terminated`], then disarm (motors off). Arming is refused until a new commander.
    /// Out of line (cold, three callers).
    #[inline(never)]
    pub(super) fn terminate(&mut self, ctx: &Context) {
        if !self.terminated {
            self.terminated = true;
            self.events.push(Event::Terminated);
        }
        if self.armed {
            self.disarm(DisarmReason::Failsafe, ctx);
        }
    }

    pub(super) fn try_arm(
        &mut self,
        now_s: Real,
        force: bool,
        ctx: &Context,
    ) -> Result<(), Refusal> {
        if self.armed {
            return Err(Refusal::AlreadyArmed);
        }
        if self.terminated {
            return Err(Refusal::Terminated);
        }
        let s = ctx.state;
        if !force {
            let finite = vec_finite(&s.pos_ned_m)
                && vec_finite(&s.vel_ned_m_s)
                && vec_finite(&s.rate_frd_rad_s)
                && s.rot_frd_to_ned.iter().all(|c| c.is_finite());
            if !finite {
                return Err(Refusal::ArmInvalidState);
            }
            if !self.land.landed() {
                return Err(Refusal::ArmNotLanded);
            }
            if s.rot_frd_to_ned[(2, 2)] < crate::fastmath::cos(ARM_MAX_TILT_RAD) {
                return Err(Refusal::ArmNotLevel);
            }
            if let Some(b) = ctx.sensors.battery_remaining {
                if b.is_nan() || b <= ctx.params.bat_low_thr() {
                    return Err(Refusal::ArmBatteryLow);
                }
            }
            if self.mode.prevents_arming() {
                return Err(Refusal::ArmModePrevents(self.mode));
            }
            if ctx.geofence.outside_now && ctx.params.gf_action() != 0 {
                return Err(Refusal::ArmOutsideGeofence);
            }
            if let Some(e) = ctx.estimator_fail {
                if e.blocks_all_modes() || self.mode.needs_position() {
                    return Err(Refusal::ArmEstimator(e));
                }
            }
            self.check_mode(self.mode, now_s, ctx)
                .map_err(|e| match e {
                    Refusal::NoPosition(_) => Refusal::ArmNoPosition,
                    Refusal::NoManualControl(_) => Refusal::ArmNoManualControl,
                    Refusal::NoOffboardSetpoint => Refusal::ArmNoOffboardSetpoint,
                    Refusal::NoMission => Refusal::ArmNoMission,
                    other => other,
                })?;
        }
        self.armed = true;
        self.armed_at_s = now_s;
        self.has_taken_off = !self.land.landed();
        self.landed_since_s = now_s;
        self.failsafe.action = None;
        self.failsafe.manual_lost = false;
        self.failsafe.gf_breach = false;
        self.shaper = None;
        self.events.push(Event::Armed { forced: force });
        if self.land.landed() && ctx.position_valid && vec_finite(&s.pos_ned_m) {
            self.home = Some(s.pos_ned_m);
            self.events.push(Event::HomeSet);
        }
        self.on_enter(self.mode, ctx);
        Ok(())
    }

    pub(super) fn disarm(&mut self, reason: DisarmReason, ctx: &Context) {
        self.armed = false;
        self.has_taken_off = false;
        self.failsafe.action = None;
        self.shaper = None;
        self.takeoff_alt_req = None;
        self.events.push(Event::Disarmed(reason));
        if self.mode != self.mode_after_disarm {
            let m = self.mode_after_disarm;
            self.set_mode(m, None, ctx);
        }
    }
}
