//! Orbit mode (PX4's FlightTaskOrbit): fly a circle of a given radius and tangential speed about
//! a centre, at a fixed altitude, with one of MAVLink's five ORBIT_YAW_BEHAVIOUR headings.
//!
//! The law is FlightTaskOrbit's (PX4 `flight_mode_manager/tasks/Orbit/FlightTaskOrbit.cpp`,
//! `generate_circle_setpoints`): with `c2p` the horizontal vector from the centre to the vehicle,
//! the velocity setpoint is `v * unit(-c2p.y, c2p.x) + (r - |c2p|) * unit(c2p)` (tangential speed
//! plus a radial correction of gain 1 1/s); positive `v` is clockwise seen from above. Far from
//! the circle (more than [`ORBIT_APPROACH_M`] off the radius) the vehicle first flies straight to
//! the closest point of the circle at MPC_XY_CRUISE (`generate_circle_approach_setpoints`).
//! Limits as FlightTaskOrbit.hpp: radius 1..100 m, |v| <= 10 m/s, centripetal acceleration
//! v^2 / r <= 2 m/s^2 (a faster orbit is slowed to sqrt(2 r), "small radius is more important than
//! high velocity"). Decisions: `docs/orbit-follow-calibration.md`.
//!
//! NED world, m, m/s; headings rad in (-pi, pi]. No heap.

use super::inputs::{vec_finite, Context};
use super::modes::FlightMode;
use super::requests::Refusal;
use super::shaper::{wrap_yaw_or_zero, xy, Limits, ShaperGains, XyCmd, YawCmd, ZCmd};
use super::{Commander, Guidance, Vec2};
use crate::fastmath::FastNorm;
use crate::Real;
use nalgebra::ComplexField;

/// Smallest orbit radius, m (FlightTaskOrbit `_radius_min`).
pub const ORBIT_RADIUS_MIN_M: Real = 1.0;
/// Largest orbit radius, m (FlightTaskOrbit `_radius_max`).
pub const ORBIT_RADIUS_MAX_M: Real = 100.0;
/// Largest tangential speed, m/s (FlightTaskOrbit `_velocity_max`).
pub const ORBIT_SPEED_MAX_M_S: Real = 10.0;
/// Largest centripetal acceleration, m/s^2 (FlightTaskOrbit `_acceleration_max`).
pub const ORBIT_ACC_MAX_M_S2: Real = 2.0;
/// Radius and speed of an orbit started without them, m and m/s (FlightTaskOrbit `activate`).
pub const ORBIT_DEFAULT_RADIUS_M: Real = 1.0;
/// See [`ORBIT_DEFAULT_RADIUS_M`].
pub const ORBIT_DEFAULT_SPEED_M_S: Real = 1.0;
/// Off the circle by more than this, the vehicle first approaches it in a straight line, m
/// (FlightTaskOrbit `_horizontal_acceptance_radius`).
pub const ORBIT_APPROACH_M: Real = 2.0;

/// MAVLink ORBIT_YAW_BEHAVIOUR (the values are MAVLink's).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum OrbitYaw {
    /// 0: nose to the centre (PX4's default).
    FrontToCenter = 0,
    /// 1: keep the heading the vehicle had when the orbit was commanded.
    HoldInitialHeading = 1,
    /// 2: yaw not controlled (rate 0).
    Uncontrolled = 2,
    /// 3: nose along the direction of travel.
    FrontTangent = 3,
    /// 4: yaw rate from the manual yaw stick.
    RcControlled = 4,
}

impl OrbitYaw {
    /// From MAVLink's value (0..=4); `None` otherwise.
    pub fn from_mavlink(v: u8) -> Option<Self> {
        Some(match v {
            0 => OrbitYaw::FrontToCenter,
            1 => OrbitYaw::HoldInitialHeading,
            2 => OrbitYaw::Uncontrolled,
            3 => OrbitYaw::FrontTangent,
            4 => OrbitYaw::RcControlled,
            _ => return None,
        })
    }
}

/// An orbit request (MAV_CMD_DO_ORBIT). `None` = "unset": the current orbit's value when
/// already orbiting, else PX4's default (radius 1 m, 1 m/s, nose to centre, centre = the current
/// position, altitude = the current one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitRequest {
    /// Radius, m, |r| in [1, 100]; negative = counter-clockwise (MAVLink p1).
    pub radius_m: Option<Real>,
    /// Tangential speed, m/s, |v| <= 10; its sign multiplies the direction of the radius.
    pub speed_m_s: Option<Real>,
    /// Heading behaviour.
    pub yaw: Option<OrbitYaw>,
    /// Centre, NED north/east, m.
    pub center_ned_m: Option<Vec2>,
    /// Altitude as NED z, m.
    pub z_ned_m: Option<Real>,
}

/// The orbit being flown, as ORBIT_EXECUTION_STATUS reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitStatus {
    /// Centre, NED north/east, m.
    pub center_ned_m: Vec2,
    /// Altitude, NED z, m.
    pub z_ned_m: Real,
    /// Radius, m, > 0.
    pub radius_m: Real,
    /// Tangential speed, m/s; > 0 clockwise seen from above, < 0 counter-clockwise.
    pub speed_m_s: Real,
    /// Heading behaviour.
    pub yaw: OrbitYaw,
    /// Heading when the orbit was commanded, rad (for [`OrbitYaw::HoldInitialHeading`]).
    pub initial_yaw_rad: Real,
    /// Still flying to the circle (true) or on it (false).
    pub approaching: bool,
}

impl Commander {
    /// The orbit being flown (`None` outside Orbit mode).
    pub fn orbit_status(&self) -> Option<OrbitStatus> {
        (self.mode == FlightMode::Orbit).then_some(self.orbit)
    }

    /// Handle an orbit request: validate, then enter Orbit mode (or change the running orbit).
    /// On `Err` nothing changed.
    pub(super) fn request_orbit(
        &mut self,
        now_s: Real,
        r: OrbitRequest,
        ctx: &Context,
    ) -> Result<(), Refusal> {
        let fin = |v: Option<Real>| v.is_none_or(|x| x.is_finite());
        let ok_radius = r
            .radius_m
            .is_none_or(|x| (ORBIT_RADIUS_MIN_M..=ORBIT_RADIUS_MAX_M).contains(&x.abs()));
        let ok_speed = r.speed_m_s.is_none_or(|x| x.abs() <= ORBIT_SPEED_MAX_M_S);
        let ok_centre = r
            .center_ned_m
            .is_none_or(|c| c.iter().all(|x| x.is_finite()));
        if !fin(r.radius_m) || !fin(r.speed_m_s) || !fin(r.z_ned_m) || !ok_centre {
            return Err(Refusal::InvalidParameter);
        }
        if !ok_radius || !ok_speed {
            return Err(Refusal::InvalidParameter);
        }
        if !self.armed || self.land.landed() {
            return Err(Refusal::OrbitNotFlying);
        }
        self.check_mode(FlightMode::Orbit, now_s, ctx)?;
        let pos = ctx.state.pos_ned_m;
        if !vec_finite(&pos) {
            return Err(Refusal::NoPositionEstimate);
        }
        let (_, _, yaw_now) = self.current(ctx);
        let orbiting = self.mode == FlightMode::Orbit;
        let prev = if orbiting {
            self.orbit
        } else {
            OrbitStatus {
                center_ned_m: xy(&pos),
                z_ned_m: self.stop_point(ctx).z,
                radius_m: ORBIT_DEFAULT_RADIUS_M,
                speed_m_s: ORBIT_DEFAULT_SPEED_M_S,
                yaw: OrbitYaw::FrontToCenter,
                initial_yaw_rad: yaw_now,
                approaching: true,
            }
        };
        let clockwise = r.radius_m.map_or(prev.speed_m_s >= 0.0, |x| x > 0.0);
        let radius = r.radius_m.map_or(prev.radius_m, ComplexField::abs);
        let speed_abs = r
            .speed_m_s
            .map_or(ComplexField::abs(prev.speed_m_s), |v| v.abs());
        let flip = r.speed_m_s.is_some_and(|v| v < 0.0);
        let dir: Real = if clockwise != flip { 1.0 } else { -1.0 };
        // Centripetal limit: slow down rather than refuse (FlightTaskOrbit::setRadius).
        let speed_abs = crate::fastmath::min(
            speed_abs,
            crate::fastmath::sqrt_cold(ORBIT_ACC_MAX_M_S2 * radius),
        );
        self.orbit = OrbitStatus {
            center_ned_m: r.center_ned_m.unwrap_or(prev.center_ned_m),
            z_ned_m: r.z_ned_m.unwrap_or(prev.z_ned_m),
            radius_m: radius,
            speed_m_s: dir * speed_abs,
            yaw: r.yaw.unwrap_or(prev.yaw),
            initial_yaw_rad: yaw_now,
            // Approach the circle perpendicularly again after new parameters, as PX4.
            approaching: true,
        };
        if !orbiting {
            self.set_mode(FlightMode::Orbit, None, ctx);
        }
        self.failsafe.action = None;
        Ok(())
    }

    /// Orbit guidance (FlightTaskOrbit's law, see the module docs).
    pub(super) fn orbit_guidance(
        &mut self,
        now_s: Real,
        lim: &Limits,
        dt: Real,
        ctx: &Context,
    ) -> Guidance {
        let p = ctx.params;
        let o = self.orbit;
        let c2p = xy(&ctx.state.pos_ned_m) - o.center_ned_m;
        let dist = c2p.fast_norm();
        let radial = if dist > 1e-6 {
            c2p / dist
        } else {
            Vec2::new(1.0, 0.0)
        };
        let z_cmd = ZCmd::Goal {
            z: o.z_ned_m,
            up: p.mpc_z_vel_max_up_m_s(),
            down: p.mpc_z_vel_max_dn_m_s(),
        };
        if o.approaching && ComplexField::abs(dist - o.radius_m) > ORBIT_APPROACH_M {
            let target = o.center_ned_m + radial * o.radius_m;
            let to = target - xy(&ctx.state.pos_ned_m);
            let yaw = wrap_yaw_or_zero(crate::fastmath::atan2(to.y, to.x));
            let xy_cmd = XyCmd::Goal {
                xy: target,
                speed: crate::fastmath::min(p.mpc_xy_cruise_m_s(), p.mpc_xy_vel_max_m_s()),
            };
            return self.track(xy_cmd, z_cmd, YawCmd::Goal(yaw), lim, dt, ctx);
        }
        self.orbit.approaching = false;
        let (r, v) = (o.radius_m, o.speed_m_s);
        let tangent = Vec2::new(-radial.y, radial.x);
        let vel = tangent * v + radial * (r - dist);
        // Yaw-rate feed-forward v / r as a lead on the heading goal (the shaper tracks a heading
        // with a first-order lag of gain `yaw_1_s`).
        let lead = (v / r) / ShaperGains::DEFAULT.yaw_1_s;
        let s = v.signum();
        let yaw_cmd = match o.yaw {
            OrbitYaw::FrontToCenter => YawCmd::Goal(wrap_yaw_or_zero(
                crate::fastmath::atan2(-c2p.y, -c2p.x) + lead,
            )),
            OrbitYaw::FrontTangent => YawCmd::Goal(wrap_yaw_or_zero(
                crate::fastmath::atan2(s * c2p.x, -s * c2p.y) + lead,
            )),
            OrbitYaw::HoldInitialHeading => YawCmd::Goal(o.initial_yaw_rad),
            OrbitYaw::Uncontrolled => YawCmd::Rate(0.0),
            OrbitYaw::RcControlled => {
                let m = self.manual_fresh(now_s, p);
                YawCmd::Rate(m.map_or(0.0, |m| m.r.clamp(-1.0, 1.0) * p.mpc_man_y_max_rad_s()))
            }
        };
        // A region of interest (DO_SET_ROI_LOCATION, `roi`) overrides the yaw behaviour: the nose
        // points at it, as in Hold and Mission.
        let yaw_cmd = self
            .roi_yaw_rad(&ctx.state.pos_ned_m)
            .map_or(yaw_cmd, YawCmd::Goal);
        self.track(XyCmd::Velocity(vel), z_cmd, yaw_cmd, lim, dt, ctx)
    }
}
