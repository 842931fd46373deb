//! Guidance: what the controller must do each step ([`Guidance`]), from the mode, the sticks,
//! offboard setpoints and the auto goals, through the reference shaper.

use super::inputs::{AttitudeSetpoint, Context, LocalSetpoint, ManualInput, OffboardSetpoint};
use super::modes::{FlightMode, RtlPhase};
use super::shaper::{clamp_norm, wrap_yaw_or_zero, xy, Limits, Shaper, XyCmd, YawCmd, ZCmd};
use super::{AutoGoal, Commander, Vec2};
use crate::fastmath::clamp;
use crate::fastmath::FastNorm;
use crate::so3;
use crate::trajectory::FlatOutput;
use crate::{Real, Vec3, GRAVITY_M_S2};
use nalgebra::ComplexField;

/// What the position / attitude controller must do this step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Guidance {
    /// Disarmed: motors stopped.
    Idle,
    /// Armed on the ground: rotors at idle, no control (and no integrator wind-up).
    SpoolIdle,
    /// Follow this reference with the position controller: position, velocity and acceleration
    /// (NED, consistent with each other), yaw and yaw rate; jerk, snap and yaw acceleration are 0.
    /// All auto modes and Position mode. In Altitude mode the horizontal position and velocity
    /// equal the vehicle's (no horizontal feedback) and the horizontal acceleration is the stick
    /// command g tan(tilt).
    Track(FlatOutput),
    /// Stabilized / Manual: attitude from sticks, thrust from the throttle curve
    /// (stick 0 -> 0, 0.5 -> `ctx.hover_thrust`, 1 -> 1).
    Attitude(AttitudeSetpoint),
    /// Offboard: the latest valid setpoint, as received (a local setpoint without yaw and yaw rate
    /// gets `yaw_rad` = the heading to hold).
    Offboard(OffboardSetpoint),
}

impl Commander {
    /// Reference position/velocity/yaw to start from: the reference when it is live, else the
    /// vehicle. Out of line: seven callers, mostly mode entries and requests (inlined, 1.4 kB
    /// of copies; docs/embedded.md "Flash (H14j)").
    #[inline(never)]
    pub(super) fn current(&self, ctx: &Context) -> (Vec3, Vec3, Real) {
        let s = match &self.shaper {
            Some(s) => *s,
            None => Shaper::at(ctx.state),
        };
        (s.pos, s.vel, s.yaw)
    }

    /// Where the vehicle stops when braking now at the acceleration limits.
    pub(super) fn stop_point(&self, ctx: &Context) -> Vec3 {
        let (pos, vel, _) = self.current(ctx);
        if self.land.landed() {
            return pos;
        }
        let lim = Limits::of(ctx.params);
        let v_xy = xy(&vel);
        let b_xy = v_xy * (crate::fastmath::norm2(&v_xy) / (2.0 * lim.acc_xy));
        let b_z = if vel.z < 0.0 {
            -vel.z * vel.z / (2.0 * lim.acc_down)
        } else {
            vel.z * vel.z / (2.0 * lim.acc_up)
        };
        pos + Vec3::new(b_xy.x, b_xy.y, b_z)
    }

    pub(super) fn guidance(&mut self, now_s: Real, dt: Real, ctx: &Context) -> Guidance {
        let g = if self.armed {
            self.armed_guidance(now_s, dt, ctx)
        } else {
            Guidance::Idle
        };
        if !matches!(g, Guidance::Track(_)) {
            self.shaper = None;
        }
        g
    }

    pub(super) fn landing_speed(&self, ctx: &Context) -> Real {
        let p = ctx.params;
        let alt = self.home_z(ctx) - ctx.state.pos_ned_m.z;
        let (slow, fast) = (
            p.mpc_land_speed_m_s(),
            crate::fastmath::max(p.mpc_z_vel_max_dn_m_s(), p.mpc_land_speed_m_s()),
        );
        let (a1, a2) = (p.mpc_land_alt1_m(), p.mpc_land_alt2_m());
        if alt <= a2 {
            slow
        } else if alt >= a1 || a1 <= a2 {
            fast
        } else {
            slow + (fast - slow) * (alt - a2) / (a1 - a2)
        }
    }

    pub(super) fn armed_guidance(&mut self, now_s: Real, dt: Real, ctx: &Context) -> Guidance {
        let p = ctx.params;
        let landed = self.land.landed();
        let lim = Limits::of(p);
        let goal_xy = |g: &AutoGoal| XyCmd::Goal {
            xy: xy(&g.pos),
            speed: crate::fastmath::min(g.speed_xy, p.mpc_xy_vel_max_m_s()),
        };
        let goal_z = |g: &AutoGoal| ZCmd::Goal {
            z: g.pos.z,
            up: g.climb,
            down: p.mpc_z_vel_max_dn_m_s(),
        };
        match self.mode {
            FlightMode::Manual | FlightMode::Stabilized => {
                let m = self.manual_fresh(now_s, p).unwrap_or(ManualInput::CENTERED);
                Guidance::Attitude(self.manual_attitude(m, dt, ctx))
            }
            FlightMode::Offboard => match self.offboard_fresh(now_s, p) {
                Some(OffboardSetpoint::Local(l)) => self.offboard_track(&l, &lim, dt, ctx),
                Some(sp) => Guidance::Offboard(sp),
                None => {
                    // Unreachable after the failsafe check; hold where the vehicle stops.
                    let g = AutoGoal {
                        pos: self.stop_point(ctx),
                        ..self.auto
                    };
                    self.track(
                        goal_xy(&g),
                        goal_z(&g),
                        YawCmd::Goal(self.offboard_yaw),
                        &lim,
                        dt,
                        ctx,
                    )
                }
            },
            FlightMode::PosCtl | FlightMode::AltCtl => {
                let m = self.manual_fresh(now_s, p).unwrap_or(ManualInput::CENTERED);
                let dz = p.mpc_hold_dz();
                let climb = deadzone((m.z - 0.5) * 2.0, dz);
                if landed && climb <= 0.0 {
                    return Guidance::SpoolIdle;
                }
                let vz = if climb > 0.0 {
                    -climb * p.mpc_z_vel_max_up_m_s()
                } else {
                    -climb * p.mpc_z_vel_max_dn_m_s()
                };
                let yaw_rate = deadzone(m.r, dz) * p.mpc_man_y_max_rad_s();
                let (_, _, yaw) = self.current(ctx);
                let (sn, cs) = (crate::fastmath::sin(yaw), crate::fastmath::cos(yaw));
                let stick = clamp_norm(Vec2::new(m.x, m.y), 1.0);
                let n = stick.fast_norm();
                let stick = if n > dz && n > 0.0 {
                    stick * ((n - dz) / crate::fastmath::max(1.0 - dz, 1e-3) / n)
                } else {
                    Vec2::zeros()
                };
                let stick = if landed { Vec2::zeros() } else { stick };
                let ned = Vec2::new(cs * stick.x - sn * stick.y, sn * stick.x + cs * stick.y);
                let xy_cmd = if self.mode == FlightMode::PosCtl {
                    XyCmd::Velocity(
                        ned * crate::fastmath::min(p.mpc_vel_manual_m_s(), p.mpc_xy_vel_max_m_s()),
                    )
                } else {
                    XyCmd::Free(
                        ned * (GRAVITY_M_S2
                            * crate::fastmath::tan(crate::fastmath::min(
                                p.mpc_man_tilt_max_rad(),
                                1.4,
                            ))),
                    )
                };
                self.track(
                    xy_cmd,
                    ZCmd::Velocity(vz),
                    YawCmd::Rate(yaw_rate),
                    &lim,
                    dt,
                    ctx,
                )
            }
            FlightMode::Takeoff => {
                let g = self.auto;
                self.track(goal_xy(&g), goal_z(&g), YawCmd::Goal(g.yaw), &lim, dt, ctx)
            }
            FlightMode::Hold => {
                if landed {
                    return Guidance::SpoolIdle;
                }
                let g = self.auto;
                self.track(goal_xy(&g), goal_z(&g), YawCmd::Goal(g.yaw), &lim, dt, ctx)
            }
            FlightMode::Mission => {
                let g = self.auto;
                if self.mission_landing {
                    if landed {
                        return Guidance::SpoolIdle;
                    }
                    return self.landing_track(&lim, dt, ctx);
                }
                if self.mission_climb {
                    let here = xy(&ctx.state.pos_ned_m);
                    let xy_cmd = XyCmd::Goal {
                        xy: self.shaper.as_ref().map_or(here, |s| xy(&s.pos)),
                        speed: 0.0,
                    };
                    let z_cmd = ZCmd::Goal {
                        z: g.pos.z,
                        up: p.mpc_tko_speed_m_s(),
                        down: p.mpc_z_vel_max_dn_m_s(),
                    };
                    return self.track(xy_cmd, z_cmd, YawCmd::Goal(g.yaw), &lim, dt, ctx);
                }
                if landed && g.pos.z >= ctx.state.pos_ned_m.z - 0.5 {
                    return Guidance::SpoolIdle;
                }
                self.track(goal_xy(&g), goal_z(&g), YawCmd::Goal(g.yaw), &lim, dt, ctx)
            }
            FlightMode::Rtl => {
                if landed {
                    return Guidance::SpoolIdle;
                }
                if self.rtl_phase == RtlPhase::Land {
                    return self.landing_track(&lim, dt, ctx);
                }
                let g = self.auto;
                // Climb first: no horizontal motion until the return altitude.
                let xy_cmd = if self.rtl_phase == RtlPhase::Climb {
                    XyCmd::Goal {
                        xy: xy(&g.pos),
                        speed: 0.0,
                    }
                } else {
                    goal_xy(&g)
                };
                self.track(xy_cmd, goal_z(&g), YawCmd::Goal(g.yaw), &lim, dt, ctx)
            }
            FlightMode::Land => {
                if landed {
                    return Guidance::SpoolIdle;
                }
                self.landing_track(&lim, dt, ctx)
            }
            FlightMode::Orbit => {
                if landed {
                    return Guidance::SpoolIdle;
                }
                self.orbit_guidance(now_s, &lim, dt, ctx)
            }
            FlightMode::FollowTarget => {
                if landed {
                    return Guidance::SpoolIdle;
                }
                self.follow_guidance(now_s, &lim, dt, ctx)
            }
        }
    }

    /// Offboard position / velocity / acceleration setpoints go through the same shaper as the auto
    /// modes, so that a setpoint far away is flown at MPC_XY_CRUISE and the Z velocity limits, with
    /// the acceleration limits, rather than as a step (PX4 limits velocity in its position
    /// controller; we also limit acceleration). Position wins over velocity, velocity over
    /// acceleration, per axis group (horizontal, vertical).
    pub(super) fn offboard_track(
        &mut self,
        l: &LocalSetpoint,
        lim: &Limits,
        dt: Real,
        ctx: &Context,
    ) -> Guidance {
        let p = ctx.params;
        let yaw_cmd = match (l.yaw_rad, l.yaw_rate_rad_s) {
            (Some(y), _) => {
                self.offboard_yaw = wrap_yaw_or_zero(y);
                YawCmd::Goal(self.offboard_yaw)
            }
            (None, Some(r)) => {
                self.offboard_yaw = wrap_yaw_or_zero(so3::yaw_of(&ctx.state.rot_frd_to_ned));
                YawCmd::Rate(clamp(r, -lim.yaw_rate, lim.yaw_rate))
            }
            (None, None) => YawCmd::Goal(self.offboard_yaw),
        };
        let vmax_xy = p.mpc_xy_vel_max_m_s();
        let xy_cmd = match (l.pos_ned_m, l.vel_ned_m_s, l.acc_ned_m_s2) {
            (Some(pos), _, _) => XyCmd::Goal {
                xy: xy(&pos),
                speed: crate::fastmath::min(p.mpc_xy_cruise_m_s(), vmax_xy),
            },
            (None, Some(v), _) => XyCmd::Velocity(clamp_norm(xy(&v), vmax_xy)),
            (None, None, Some(a)) => XyCmd::Free(clamp_norm(xy(&a), lim.acc_xy)),
            (None, None, None) => XyCmd::Velocity(Vec2::zeros()),
        };
        let (up, down) = (p.mpc_z_vel_max_up_m_s(), p.mpc_z_vel_max_dn_m_s());
        let z_cmd = match (l.pos_ned_m, l.vel_ned_m_s, l.acc_ned_m_s2) {
            (Some(pos), _, _) => ZCmd::Goal { z: pos.z, up, down },
            (None, Some(v), _) => ZCmd::Velocity(clamp(v.z, -up, down)),
            (None, None, Some(a)) => {
                let vz = self
                    .shaper
                    .as_ref()
                    .map_or(ctx.state.vel_ned_m_s.z, |s| s.vel.z);
                ZCmd::Velocity(clamp(
                    vz + clamp(a.z, -lim.acc_up, lim.acc_down) * dt,
                    -up,
                    down,
                ))
            }
            (None, None, None) => ZCmd::Velocity(0.0),
        };
        self.track(xy_cmd, z_cmd, yaw_cmd, lim, dt, ctx)
    }

    pub(super) fn landing_track(&mut self, lim: &Limits, dt: Real, ctx: &Context) -> Guidance {
        let p = ctx.params;
        // Without a valid horizontal position (GPS lost, EKF2_NOAID_TOUT elapsed) no horizontal
        // feedback and no horizontal acceleration: a level descent, as PX4's FlightTaskDescend.
        // Chasing the dead-reckoned drift slid the vehicle along the ground (issue 18).
        let xy_cmd = if ctx.position_valid {
            XyCmd::Goal {
                xy: self.land_xy,
                speed: crate::fastmath::min(p.mpc_xy_cruise_m_s(), p.mpc_xy_vel_max_m_s()),
            }
        } else {
            XyCmd::Free(Vec2::zeros())
        };
        // FlightTaskDescend descends at MPC_LAND_SPEED from any height (no MPC_LAND_ALT1/2 profile).
        let vz = if ctx.position_valid {
            self.landing_speed(ctx)
        } else {
            p.mpc_land_speed_m_s()
        };
        self.track(
            xy_cmd,
            ZCmd::Velocity(vz),
            YawCmd::Goal(self.land_yaw),
            lim,
            dt,
            ctx,
        )
    }

    pub(super) fn track(
        &mut self,
        xy_cmd: XyCmd,
        z_cmd: ZCmd,
        yaw: YawCmd,
        lim: &Limits,
        dt: Real,
        ctx: &Context,
    ) -> Guidance {
        let shaper = self.shaper.get_or_insert_with(|| Shaper::at(ctx.state));
        shaper.step(xy_cmd, z_cmd, yaw, lim, ctx.state, dt);
        Guidance::Track(shaper.output())
    }

    pub(super) fn manual_attitude(
        &mut self,
        m: ManualInput,
        dt: Real,
        ctx: &Context,
    ) -> AttitudeSetpoint {
        let p = ctx.params;
        let tilt = p.mpc_man_tilt_max_rad();
        let stick = clamp_norm(Vec2::new(m.x, m.y), 1.0);
        let roll = stick.y * tilt;
        let pitch = -stick.x * tilt;
        let yaw_rate = deadzone(m.r, p.mpc_hold_dz()) * p.mpc_man_y_max_rad_s();
        if self.land.landed() {
            self.att_yaw = wrap_yaw_or_zero(so3::yaw_of(&ctx.state.rot_frd_to_ned));
        } else {
            self.att_yaw = wrap_yaw_or_zero(self.att_yaw + yaw_rate * dt);
        }
        let hover = if ctx.hover_thrust.is_finite() {
            ctx.hover_thrust.clamp(0.05, 0.95)
        } else {
            0.5
        };
        let thrust = if m.z <= 0.5 {
            2.0 * m.z * hover
        } else {
            hover + (m.z - 0.5) * 2.0 * (1.0 - hover)
        };
        AttitudeSetpoint {
            rot_frd_to_ned: so3::rot_from_euler_zyx(roll, pitch, self.att_yaw),
            yaw_rate_rad_s: yaw_rate,
            thrust: thrust.clamp(0.0, 1.0),
        }
    }
}

/// Stick deadzone: 0 inside |u| <= dz, rescaled to reach +-1 at full stick.
#[cfg_attr(octolink_size, inline(never))]
fn deadzone(u: Real, dz: Real) -> Real {
    let a = ComplexField::abs(u);
    if a <= dz || dz >= 1.0 {
        0.0
    } else {
        u.signum() * (a - dz) / (1.0 - dz)
    }
}
