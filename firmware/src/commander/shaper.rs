//! The reference generator ("shaper") behind [`super::Guidance::Track`]: a velocity- and
//! acceleration-limited "square-root" approach to a goal (time-optimal braking, linear final
//! approach), velocity following on a leash of the vehicle, and yaw tracking. It owns its gains
//! ([`ShaperGains`]); the limits come from the parameters each step ([`Limits`]).
//!
//! NED world, m, m/s, m/s^2; yaw in rad, (-pi, pi].

use super::inputs::vec_finite;
use super::Vec2;
use crate::fastmath::{clamp, max as fmax, min as fmin, norm2};
use crate::params::Params;
use crate::so3;
use crate::state::VehicleState;
use crate::trajectory::FlatOutput;
use crate::{Real, Vec3};
use nalgebra::ComplexField;

/// Leash of the reference to the vehicle in velocity-commanded horizontal channels, m.
pub const LEASH_XY_M: Real = 2.0;
/// Leash of the reference to the vehicle in velocity-commanded vertical channels, m.
pub const LEASH_Z_M: Real = 1.0;

/// Gains of the shaper.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct ShaperGains {
    /// Gain of the linear final approach to a goal, 1/s, > 0.
    pub(super) approach_1_s: Real,
    /// Yaw tracking gain (yaw rate per rad of heading error), 1/s, > 0.
    pub(super) yaw_1_s: Real,
    /// Horizontal leash in velocity-commanded channels, m.
    pub(super) leash_xy_m: Real,
    /// Vertical leash in velocity-commanded channels, m.
    pub(super) leash_z_m: Real,
}

impl ShaperGains {
    /// 2 1/s approach and yaw gains, [`LEASH_XY_M`], [`LEASH_Z_M`].
    pub(super) const DEFAULT: Self = Self {
        approach_1_s: 2.0,
        yaw_1_s: 2.0,
        leash_xy_m: LEASH_XY_M,
        leash_z_m: LEASH_Z_M,
    };
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum XyCmd {
    /// Approach `xy` at up to `speed`.
    Goal { xy: Vec2, speed: Real },
    /// Follow this velocity (leashed).
    Velocity(Vec2),
    /// No horizontal feedback: follow the vehicle, with this acceleration.
    Free(Vec2),
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum ZCmd {
    /// Approach `z` (NED) climbing at up to `up`, descending at up to `down` (both > 0).
    Goal { z: Real, up: Real, down: Real },
    /// Follow this vertical velocity, NED (leashed).
    Velocity(Real),
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum YawCmd {
    Goal(Real),
    Rate(Real),
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Limits {
    pub(super) acc_xy: Real,
    pub(super) acc_up: Real,
    pub(super) acc_down: Real,
    pub(super) yaw_rate: Real,
}

impl Limits {
    pub(super) fn of(p: &Params) -> Self {
        Self {
            acc_xy: p.mpc_acc_hor_m_s2(),
            acc_up: p.mpc_acc_up_max_m_s2(),
            acc_down: p.mpc_acc_down_max_m_s2(),
            yaw_rate: p.mpc_yawrauto_max_rad_s(),
        }
    }
}

/// Speed towards a goal `d` away that can still brake at `a` (linear below a/k^2).
#[cfg_attr(octolink_size, inline(never))]
pub(super) fn approach_speed(d: Real, a: Real, k: Real) -> Real {
    let d_lin = a / (k * k);
    if d <= d_lin {
        k * d
    } else {
        crate::fastmath::sqrt(2.0 * a * (d - 0.5 * d_lin))
    }
}

/// `v` scaled down to the norm `max` when longer. Out of line: nine callers (inlined, with its
/// square root, 1.7 kB of copies; docs/embedded.md "Flash (H14j)").
#[inline(never)]
pub(super) fn clamp_norm(v: Vec2, max: Real) -> Vec2 {
    let n = norm2(&v);
    if n > max && n > 0.0 {
        v * (max / n)
    } else {
        v
    }
}

/// The commander's headings: [`so3::wrap_pi`], except that a non-finite angle (NaN from a
/// non-finite attitude or setpoint) becomes 0, so that references and setpoints stay finite.
#[cfg_attr(octolink_size, inline(never))]
pub(super) fn wrap_yaw_or_zero(a: Real) -> Real {
    let w = so3::wrap_pi(a);
    if w.is_nan() {
        0.0
    } else {
        w
    }
}

pub(super) fn xy(v: &Vec3) -> Vec2 {
    Vec2::new(v.x, v.y)
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Shaper {
    pub(super) pos: Vec3,
    pub(super) vel: Vec3,
    pub(super) acc: Vec3,
    pub(super) yaw: Real,
    pub(super) yaw_rate: Real,
    pub(super) gains: ShaperGains,
}

impl Shaper {
    pub(super) fn at(state: &VehicleState) -> Self {
        let fin = |v: &Vec3| if vec_finite(v) { *v } else { Vec3::zeros() };
        Self {
            pos: fin(&state.pos_ned_m),
            vel: fin(&state.vel_ned_m_s),
            acc: Vec3::zeros(),
            yaw: wrap_yaw_or_zero(so3::yaw_of(&state.rot_frd_to_ned)),
            yaw_rate: 0.0,
            gains: ShaperGains::DEFAULT,
        }
    }

    pub(super) fn step(
        &mut self,
        xy_cmd: XyCmd,
        z_cmd: ZCmd,
        yaw_cmd: YawCmd,
        lim: &Limits,
        veh: &VehicleState,
        dt: Real,
    ) {
        let k = self.gains;
        let inv_dt = if dt > 0.0 { 1.0 / dt } else { 0.0 };
        // Horizontal.
        let p = xy(&self.pos);
        let v = xy(&self.vel);
        let (p_new, v_new, a_new) = match xy_cmd {
            XyCmd::Goal { xy: goal, speed } => {
                let e = goal - p;
                let d = norm2(&e);
                let v_des = if d > 1e-9 {
                    e * (fmin(
                        approach_speed(d, lim.acc_xy, k.approach_1_s),
                        fmax(speed, 0.0),
                    ) / d)
                } else {
                    Vec2::zeros()
                };
                let dv = clamp_norm(v_des - v, lim.acc_xy * dt);
                let mut v1 = v + dv;
                let mut p1 = p + v1 * dt;
                if norm2(&(goal - p1)) < 1e-4 && norm2(&v1) < 1e-3 {
                    p1 = goal;
                    v1 = Vec2::zeros();
                }
                (p1, v1, dv * inv_dt)
            }
            XyCmd::Velocity(v_cmd) => {
                let dv = clamp_norm(v_cmd - v, lim.acc_xy * dt);
                let v1 = v + dv;
                let mut p1 = p + v1 * dt;
                let off = p1 - xy(&veh.pos_ned_m);
                if norm2(&off) > k.leash_xy_m {
                    p1 = xy(&veh.pos_ned_m) + clamp_norm(off, k.leash_xy_m);
                }
                (p1, v1, dv * inv_dt)
            }
            XyCmd::Free(a) => (xy(&veh.pos_ned_m), xy(&veh.vel_ned_m_s), a),
        };
        // Vertical.
        let (z, vz) = (self.pos.z, self.vel.z);
        let (v_des, leash) = match z_cmd {
            ZCmd::Goal { z: goal, up, down } => {
                let e = goal - z;
                let v_des = if e < 0.0 {
                    -fmin(
                        approach_speed(-e, lim.acc_down, k.approach_1_s),
                        fmax(up, 0.0),
                    )
                } else {
                    fmin(
                        approach_speed(e, lim.acc_up, k.approach_1_s),
                        fmax(down, 0.0),
                    )
                };
                (v_des, false)
            }
            ZCmd::Velocity(v) => (v, true),
        };
        let dvz = clamp(v_des - vz, -lim.acc_up * dt, lim.acc_down * dt);
        let mut vz1 = vz + dvz;
        let mut z1 = z + vz1 * dt;
        if let ZCmd::Goal { z: goal, .. } = z_cmd {
            if ComplexField::abs(goal - z1) < 1e-4 && ComplexField::abs(vz1) < 1e-3 {
                z1 = goal;
                vz1 = 0.0;
            }
        }
        if leash {
            z1 = clamp(
                z1,
                veh.pos_ned_m.z - k.leash_z_m,
                veh.pos_ned_m.z + k.leash_z_m,
            );
        }
        // Yaw.
        let rate = match yaw_cmd {
            YawCmd::Goal(g) => clamp(
                k.yaw_1_s * wrap_yaw_or_zero(g - self.yaw),
                -lim.yaw_rate,
                lim.yaw_rate,
            ),
            YawCmd::Rate(r) => r,
        };
        self.yaw = wrap_yaw_or_zero(self.yaw + rate * dt);
        self.yaw_rate = rate;
        self.pos = Vec3::new(p_new.x, p_new.y, z1);
        self.vel = Vec3::new(v_new.x, v_new.y, vz1);
        self.acc = Vec3::new(a_new.x, a_new.y, dvz * inv_dt);
    }

    pub(super) fn output(&self) -> FlatOutput {
        let mut f = FlatOutput::hover(self.pos, self.yaw);
        f.vel_ned_m_s = self.vel;
        f.acc_ned_m_s2 = self.acc;
        f.yaw_rate_rad_s = self.yaw_rate;
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commander_headings_are_finite() {
        assert_eq!(wrap_yaw_or_zero(Real::NAN), 0.0);
        assert_eq!(wrap_yaw_or_zero(Real::INFINITY), 0.0);
        assert_eq!(wrap_yaw_or_zero(0.5), 0.5);
    }

    #[test]
    fn approach_speed_is_continuous() {
        let (a, k) = (3.0, ShaperGains::DEFAULT.approach_1_s);
        let d = a / (k * k);
        assert!(
            ComplexField::abs(approach_speed(d - 1e-6, a, k) - approach_speed(d + 1e-6, a, k))
                < 1e-4
        );
    }
}
