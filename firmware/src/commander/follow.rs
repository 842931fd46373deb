//! Follow Me (AUTO.FOLLOW_TARGET, PX4's FlightTaskAutoFollowTarget): follow a moving target sent
//! as FOLLOW_TARGET messages, at FLW_TGT_DST from it, at the angle FLW_TGT_FA from its heading
//! (180 deg = behind), at FLW_TGT_HT above home (FLW_TGT_ALT_M 0 / 1) or above the target (2),
//! nose to the target, no faster than max(FLW_TGT_MAX_VEL, target speed) (and MPC_XY_VEL_MAX).
//!
//! The target position is low-pass filtered with time constant FLW_TGT_RS x
//! [`FOLLOW_FILTER_TAU_MAX_S`] (PX4: responsiveness, 0 = raw). The horizontal command is the
//! target's velocity plus a proportional correction toward the follow point,
//! `v = v_target + K (p_follow - p)` with K = [`FOLLOW_POS_GAIN_1_S`] (the velocity feed-forward
//! and position feedback of FlightTaskAutoFollowTarget, without its orbit-angle rate limit).
//! Without a reported velocity the target's velocity is estimated from successive reports, and
//! the last report is extrapolated to the present at that velocity (PX4's TargetEstimator). A
//! target older than [`FOLLOW_TARGET_TIMEOUT_S`] is lost: the vehicle holds where it is.
//!
//! NED world, m, m/s; headings rad. No heap. Decisions: `docs/orbit-follow-calibration.md`.

use super::inputs::{vec_finite, Context};
use super::modes::FlightMode;
use super::requests::Refusal;
use super::shaper::{clamp_norm, wrap_yaw_or_zero, xy, Limits, XyCmd, YawCmd, ZCmd};
use super::{Commander, Guidance, Vec2};
use crate::fastmath::FastNorm;
use crate::{Real, Vec3};

/// A target older than this is lost, s.
pub const FOLLOW_TARGET_TIMEOUT_S: Real = 3.0;
/// Filter time constant at FLW_TGT_RS = 1, s.
pub const FOLLOW_FILTER_TAU_MAX_S: Real = 3.0;
/// Gain of the correction toward the follow point, 1/s.
pub const FOLLOW_POS_GAIN_1_S: Real = 1.0;
/// Below this horizontal speed the target's heading is kept (not re-estimated), m/s.
pub const FOLLOW_HEADING_MIN_SPEED_M_S: Real = 0.5;

/// One FOLLOW_TARGET report.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FollowTarget {
    /// Target position, NED, m.
    pub pos_ned_m: Vec3,
    /// Target velocity, NED, m/s (`None`: not reported).
    pub vel_ned_m_s: Option<Vec3>,
}

/// The commander's Follow Me state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct FollowState {
    /// Last report and when it arrived, s.
    last: Option<(Real, FollowTarget)>,
    /// Filtered target position, NED, m.
    filtered: Option<Vec3>,
    /// Target heading, rad.
    heading: Real,
    /// Target velocity estimated from successive reports (when they carry none), NED, m/s.
    vel_est: Vec3,
}

impl FollowState {
    /// No target yet (a `const`: `Commander::new`).
    pub(super) const NEW: Self = Self {
        last: None,
        filtered: None,
        heading: 0.0,
        vel_est: Vec3::new(0.0, 0.0, 0.0),
    };
}

impl Default for FollowState {
    fn default() -> Self {
        Self::NEW
    }
}

impl Commander {
    /// Store a FOLLOW_TARGET report received at `now_s`. Non-finite values are refused
    /// ([`Refusal::InvalidSetpoint`]) and change nothing.
    pub fn set_follow_target(&mut self, now_s: Real, t: FollowTarget) -> Result<(), Refusal> {
        if !now_s.is_finite()
            || !vec_finite(&t.pos_ned_m)
            || !t.vel_ned_m_s.is_none_or(|v| vec_finite(&v))
        {
            return Err(Refusal::InvalidSetpoint);
        }
        if let Some((t0, prev)) = self.follow.last {
            let dt = now_s - t0;
            if dt > FOLLOW_TARGET_TIMEOUT_S {
                self.follow.vel_est = Vec3::zeros();
            } else if dt > 0.05 {
                let raw = (t.pos_ned_m - prev.pos_ned_m) / dt;
                self.follow.vel_est += (raw - self.follow.vel_est) * 0.5;
            }
        }
        self.follow.last = Some((now_s, t));
        Ok(())
    }

    /// The filtered target position the vehicle follows, NED, m (`None` outside Follow Me or
    /// before a report).
    pub fn follow_target_ned_m(&self) -> Option<Vec3> {
        (self.mode == FlightMode::FollowTarget)
            .then_some(self.follow.filtered)
            .flatten()
    }

    pub(super) fn follow_enter(&mut self) {
        self.follow.filtered = None;
    }

    /// Follow Me guidance (see the module docs).
    pub(super) fn follow_guidance(
        &mut self,
        now_s: Real,
        lim: &Limits,
        dt: Real,
        ctx: &Context,
    ) -> Guidance {
        let p = ctx.params;
        let fresh = self
            .follow
            .last
            .filter(|(t, _)| now_s - *t <= FOLLOW_TARGET_TIMEOUT_S);
        let Some((t_report, target)) = fresh else {
            self.follow.filtered = None;
            return self.track(
                XyCmd::Velocity(Vec2::zeros()),
                ZCmd::Velocity(0.0),
                YawCmd::Rate(0.0),
                lim,
                dt,
                ctx,
            );
        };
        let v_t = target.vel_ned_m_s.unwrap_or(self.follow.vel_est);
        // Where the target is now: its last report moved on at its velocity.
        let now_pos = target.pos_ned_m + v_t * crate::fastmath::max(now_s - t_report, 0.0);
        let tau = p.flw_tgt_rs().clamp(0.0, 1.0) * FOLLOW_FILTER_TAU_MAX_S;
        let alpha = if tau > 0.0 { dt / (tau + dt) } else { 1.0 };
        let filt = match self.follow.filtered {
            Some(f) => f + (now_pos - f) * alpha,
            None => now_pos,
        };
        self.follow.filtered = Some(filt);
        let v_xy = xy(&v_t);
        if v_xy.fast_norm() > FOLLOW_HEADING_MIN_SPEED_M_S {
            self.follow.heading = crate::fastmath::atan2(v_xy.y, v_xy.x);
        }
        let angle = self.follow.heading + p.flw_tgt_fa_rad();
        let (sn, cs) = (crate::fastmath::sin(angle), crate::fastmath::cos(angle));
        let goal = xy(&filt) + Vec2::new(cs, sn) * p.flw_tgt_dst_m();
        let pos = ctx.state.pos_ned_m;
        let vmax = crate::fastmath::min(
            crate::fastmath::max(p.flw_tgt_max_vel_m_s(), v_xy.fast_norm()),
            p.mpc_xy_vel_max_m_s(),
        );
        let v_cmd = clamp_norm(v_xy + (goal - xy(&pos)) * FOLLOW_POS_GAIN_1_S, vmax);
        let z = if p.flw_tgt_alt_m() == 2 {
            filt.z - p.flw_tgt_ht_m()
        } else {
            self.home_z(ctx) - p.flw_tgt_ht_m()
        };
        let to = xy(&filt) - xy(&pos);
        let yaw = if to.fast_norm() > 0.5 {
            YawCmd::Goal(wrap_yaw_or_zero(crate::fastmath::atan2(to.y, to.x)))
        } else {
            YawCmd::Rate(0.0)
        };
        let z_cmd = ZCmd::Goal {
            z,
            up: p.mpc_z_vel_max_up_m_s(),
            down: p.mpc_z_vel_max_dn_m_s(),
        };
        self.track(XyCmd::Velocity(v_cmd), z_cmd, yaw, lim, dt, ctx)
    }
}
