//! Flight modes, landed state, system status and Return phases, and the commander's mode
//! transitions: requirement checks, entering a mode, and mode-internal progress (takeoff done,
//! Return phases, mission targets).

use super::events::Event;
use super::failsafe::FailsafeAction;
use super::inputs::Context;
use super::requests::Refusal;
use super::shaper::{wrap_yaw_or_zero, xy};
use super::{AutoGoal, Commander, TAKEOFF_ALT_TOLERANCE_M, TAKEOFF_VZ_TOLERANCE_M_S};
use crate::fastmath::{max, min, FastNorm};
use crate::so3;
use crate::{Real, Vec3};
use nalgebra::ComplexField;

/// Flight mode (PX4 names in the docs; the MAVLink encoding, PX4's `custom_mode`, is in
/// `sitl::mavlink::px4`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FlightMode {
    /// MANUAL: for multicopters the same as Stabilized (attitude from sticks, direct throttle).
    Manual,
    /// ALTCTL: attitude from sticks, climb rate from throttle, altitude held at centre.
    AltCtl,
    /// POSCTL: horizontal velocity from sticks, climb rate from throttle; centred sticks hold.
    PosCtl,
    /// STABILIZED: attitude from sticks, direct throttle.
    Stabilized,
    /// AUTO.TAKEOFF: climb to the takeoff altitude, then Hold.
    Takeoff,
    /// AUTO.LOITER ("Hold"): hold a position (or fly to a reposition target and hold there).
    Hold,
    /// AUTO.MISSION: fly the mission executor's current target ([`Commander::set_mission_target`]).
    Mission,
    /// AUTO.RTL ("Return"): return home and land.
    Rtl,
    /// AUTO.LAND: land where the vehicle is.
    Land,
    /// OFFBOARD: follow setpoints from a companion computer or GCS.
    Offboard,
    /// ORBIT: circle a centre (MAV_CMD_DO_ORBIT, PX4's FlightTaskOrbit; `orbit.rs`).
    Orbit,
    /// AUTO.FOLLOW_TARGET ("Follow Me"): follow FOLLOW_TARGET reports (`follow.rs`).
    FollowTarget,
}

macro_rules! per_mode {
    ($mode:expr, $pre:literal, $post:literal) => {
        match $mode {
            FlightMode::Manual => concat!($pre, "Manual", $post),
            FlightMode::AltCtl => concat!($pre, "Altitude", $post),
            FlightMode::PosCtl => concat!($pre, "Position", $post),
            FlightMode::Stabilized => concat!($pre, "Stabilized", $post),
            FlightMode::Takeoff => concat!($pre, "Takeoff", $post),
            FlightMode::Hold => concat!($pre, "Hold", $post),
            FlightMode::Mission => concat!($pre, "Mission", $post),
            FlightMode::Rtl => concat!($pre, "Return", $post),
            FlightMode::Land => concat!($pre, "Land", $post),
            FlightMode::Offboard => concat!($pre, "Offboard", $post),
            FlightMode::Orbit => concat!($pre, "Orbit", $post),
            FlightMode::FollowTarget => concat!($pre, "Follow Me", $post),
        }
    };
}
pub(super) use per_mode;

impl FlightMode {
    /// Every mode.
    pub const ALL: [FlightMode; 12] = [
        FlightMode::Manual,
        FlightMode::AltCtl,
        FlightMode::PosCtl,
        FlightMode::Stabilized,
        FlightMode::Takeoff,
        FlightMode::Hold,
        FlightMode::Mission,
        FlightMode::Rtl,
        FlightMode::Land,
        FlightMode::Offboard,
        FlightMode::Orbit,
        FlightMode::FollowTarget,
    ];

    /// Name as QGroundControl shows it ("Position", "Hold", "Return", ...).
    pub fn name(self) -> &'static str {
        per_mode!(self, "", "")
    }

    /// PX4 internal name ("POSCTL", "AUTO.LOITER", ...).
    pub fn px4_name(self) -> &'static str {
        match self {
            FlightMode::Manual => "MANUAL",
            FlightMode::AltCtl => "ALTCTL",
            FlightMode::PosCtl => "POSCTL",
            FlightMode::Stabilized => "STABILIZED",
            FlightMode::Takeoff => "AUTO.TAKEOFF",
            FlightMode::Hold => "AUTO.LOITER",
            FlightMode::Mission => "AUTO.MISSION",
            FlightMode::Rtl => "AUTO.RTL",
            FlightMode::Land => "AUTO.LAND",
            FlightMode::Offboard => "OFFBOARD",
            FlightMode::Orbit => "ORBIT",
            FlightMode::FollowTarget => "AUTO.FOLLOW_TARGET",
        }
    }

    /// Parse [`FlightMode::name`], [`FlightMode::px4_name`] or a pymavlink PX4 mode name
    /// ("LOITER", "RTL", "TAKEOFF", ...), ignoring ASCII case.
    pub fn from_name(s: &str) -> Option<FlightMode> {
        let aliases: [(&str, FlightMode); 8] = [
            ("LOITER", FlightMode::Hold),
            ("MISSION", FlightMode::Mission),
            ("RTL", FlightMode::Rtl),
            ("TAKEOFF", FlightMode::Takeoff),
            ("LAND", FlightMode::Land),
            ("ALTITUDE", FlightMode::AltCtl),
            ("POSITION", FlightMode::PosCtl),
            ("STABILIZE", FlightMode::Stabilized),
        ];
        FlightMode::ALL
            .iter()
            .copied()
            .find(|m| s.eq_ignore_ascii_case(m.name()) || s.eq_ignore_ascii_case(m.px4_name()))
            .or_else(|| {
                aliases
                    .iter()
                    .find(|(n, _)| s.eq_ignore_ascii_case(n))
                    .map(|(_, m)| *m)
            })
    }

    /// AUTO modes (Takeoff, Hold, Mission, Return, Land, Follow Me).
    pub fn is_auto(self) -> bool {
        matches!(
            self,
            FlightMode::Takeoff
                | FlightMode::Hold
                | FlightMode::Mission
                | FlightMode::Rtl
                | FlightMode::Land
                | FlightMode::FollowTarget
        )
    }

    /// Modes driven by MANUAL_CONTROL sticks (Manual, Stabilized, Altitude, Position).
    pub fn uses_manual_input(self) -> bool {
        matches!(
            self,
            FlightMode::Manual | FlightMode::Stabilized | FlightMode::AltCtl | FlightMode::PosCtl
        )
    }

    /// Modes that need a valid position estimate.
    pub fn needs_position(self) -> bool {
        matches!(
            self,
            FlightMode::PosCtl
                | FlightMode::Takeoff
                | FlightMode::Hold
                | FlightMode::Mission
                | FlightMode::Rtl
                | FlightMode::Orbit
                | FlightMode::FollowTarget
        )
    }

    /// Modes in which arming is refused (PX4: Land and Return).
    pub fn prevents_arming(self) -> bool {
        matches!(self, FlightMode::Land | FlightMode::Rtl)
    }
}

/// Landed state (MAVLink EXTENDED_SYS_STATE `landed_state`, encoded in `sitl::mavlink::px4`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LandedState {
    /// On the ground (the land detector says landed).
    OnGround,
    /// Flying.
    InAir,
    /// Flying and climbing to a takeoff altitude (Takeoff mode, mission takeoff).
    Takeoff,
    /// Flying and landing (Land mode, landing phase of Return or of a mission).
    Landing,
}

/// System status as HEARTBEAT reports it (MAV_STATE, encoded in `sitl::mavlink::px4`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SystemStatus {
    /// Disarmed, ready.
    Standby,
    /// Armed.
    Active,
    /// Armed with a failsafe action in effect or a critical battery.
    Critical,
}

/// Phase of Return mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RtlPhase {
    /// Climbing to the return altitude above the current position.
    Climb,
    /// Flying home at the return altitude.
    Return,
    /// Descending to RTL_DESCEND_ALT above home.
    Descend,
    /// Landing at home.
    Land,
}

impl Commander {
    #[inline(never)]
    pub(super) fn check_mode(
        &self,
        m: FlightMode,
        now_s: Real,
        ctx: &Context,
    ) -> Result<(), Refusal> {
        let p = ctx.params;
        if m.needs_position() && !ctx.position_valid {
            return Err(Refusal::NoPosition(m));
        }
        if m.uses_manual_input() && self.manual_fresh(now_s, p).is_none() {
            return Err(Refusal::NoManualControl(m));
        }
        match m {
            FlightMode::Offboard if self.offboard_fresh(now_s, p).is_none() => {
                Err(Refusal::NoOffboardSetpoint)
            }
            FlightMode::Mission if !ctx.sensors.mission_valid => Err(Refusal::NoMission),
            FlightMode::Rtl if self.home.is_none() => Err(Refusal::NoHome),
            _ => Ok(()),
        }
    }

    pub(super) fn user_mode(
        &mut self,
        m: FlightMode,
        now_s: Real,
        ctx: &Context,
    ) -> Result<(), Refusal> {
        if m == self.mode {
            // Same mode: accepted, nothing changes (PX4: TRANSITION_NOT_CHANGED), except that the
            // user has taken over from a failsafe.
            self.failsafe.action = None;
            return Ok(());
        }
        // PX4 (UserModeIntention::change): always allowed while disarmed; arming checks the mode.
        if self.armed {
            self.check_mode(m, now_s, ctx)?;
        }
        if m == FlightMode::Takeoff {
            self.takeoff_alt_req = None;
        }
        self.set_mode(m, None, ctx);
        Ok(())
    }

    /// Enter mode `m`; `failsafe` is the failsafe action that switches (`None`: the user or the
    /// mode logic). Out of line, as [`Self::on_enter`]: mode changes are cold and happen from
    /// several places (requests, failsafes, the mode logic of the step).
    #[inline(never)]
    pub(super) fn set_mode(
        &mut self,
        m: FlightMode,
        failsafe: Option<FailsafeAction>,
        ctx: &Context,
    ) {
        let from = self.mode;
        self.mode = m;
        self.failsafe.action = failsafe;
        if from != m {
            self.speed_override = None;
        }
        if !m.prevents_arming() {
            self.mode_after_disarm = m;
        }
        self.on_enter(m, ctx);
        if from != m {
            self.events.push(Event::ModeChanged {
                from,
                to: m,
                failsafe: failsafe.is_some(),
            });
        }
    }

    #[inline(never)]
    pub(super) fn on_enter(&mut self, m: FlightMode, ctx: &Context) {
        let p = ctx.params;
        let (_, _, yaw) = self.current(ctx);
        match m {
            FlightMode::Hold | FlightMode::Mission => {
                self.auto = AutoGoal {
                    pos: self.stop_point(ctx),
                    yaw,
                    speed_xy: p.mpc_xy_cruise_m_s(),
                    climb: p.mpc_z_vel_max_up_m_s(),
                };
                self.mission_dirty = m == FlightMode::Mission && self.mission_target.is_some();
                self.mission_landing = false;
                self.mission_climb = false;
            }
            FlightMode::Takeoff => {
                if self.armed {
                    self.start_takeoff(ctx);
                }
            }
            FlightMode::Land => {
                self.land_xy = xy(&self.stop_point(ctx));
                self.land_yaw = yaw;
            }
            FlightMode::Rtl => self.start_rtl(ctx),
            FlightMode::Manual | FlightMode::Stabilized => {
                self.att_yaw = wrap_yaw_or_zero(so3::yaw_of(&ctx.state.rot_frd_to_ned))
            }
            FlightMode::Offboard => {
                self.offboard_yaw = wrap_yaw_or_zero(so3::yaw_of(&ctx.state.rot_frd_to_ned))
            }
            FlightMode::FollowTarget => self.follow_enter(),
            FlightMode::PosCtl | FlightMode::AltCtl | FlightMode::Orbit => {}
        }
    }

    pub(super) fn home_z(&self, ctx: &Context) -> Real {
        self.home.map(|h| h.z).unwrap_or(ctx.state.pos_ned_m.z)
    }

    pub(super) fn start_takeoff(&mut self, ctx: &Context) {
        let p = ctx.params;
        let alt = self.takeoff_alt_req.unwrap_or(p.mis_takeoff_alt_m());
        let z_target = self.home_z(ctx) - alt;
        let (pos, _, yaw) = self.current(ctx);
        let (start_xy, z) = if self.land.landed() {
            (xy(&ctx.state.pos_ned_m), z_target)
        } else {
            // In the air: never descend.
            (xy(&self.stop_point(ctx)), min(z_target, pos.z))
        };
        self.auto = AutoGoal {
            pos: Vec3::new(start_xy.x, start_xy.y, z),
            yaw,
            speed_xy: p.mpc_xy_cruise_m_s(),
            climb: p.mpc_tko_speed_m_s(),
        };
    }

    pub(super) fn start_rtl(&mut self, ctx: &Context) {
        let p = ctx.params;
        let (pos, _, yaw) = self.current(ctx);
        let home = self.home.unwrap_or(pos);
        if self.land.landed() {
            self.rtl_phase = RtlPhase::Land;
            self.land_xy = xy(&pos);
            self.land_yaw = yaw;
            return;
        }
        let z_ret = min(home.z - p.rtl_return_alt_m(), pos.z);
        let stop = self.stop_point(ctx);
        self.rtl_dest_ne_m =
            crate::geofence::rtl_destination_ne_m(p.rtl_type(), &xy(&home), ctx.rally, &xy(&pos));
        self.rtl_phase = RtlPhase::Climb;
        self.auto = AutoGoal {
            pos: Vec3::new(stop.x, stop.y, z_ret),
            yaw,
            speed_xy: p.mpc_xy_cruise_m_s(),
            climb: p.mpc_z_vel_max_up_m_s(),
        };
    }

    /// Mode-internal transitions: takeoff done, Return phases, mission target handling.
    pub(super) fn progress(&mut self, ctx: &Context) {
        let p = ctx.params;
        let s = ctx.state;
        let pos = s.pos_ned_m;
        match self.mode {
            FlightMode::Takeoff
                if self.armed
                    && !self.land.landed()
                    && ComplexField::abs(pos.z - self.auto.pos.z) <= TAKEOFF_ALT_TOLERANCE_M
                    && ComplexField::abs(s.vel_ned_m_s.z) <= TAKEOFF_VZ_TOLERANCE_M_S =>
            {
                let goal = self.auto;
                self.events.push(Event::TakeoffDone);
                self.set_mode(FlightMode::Hold, None, ctx);
                self.auto = goal;
                self.auto.climb = p.mpc_z_vel_max_up_m_s();
            }
            FlightMode::Rtl if self.armed => {
                let home = self.home.unwrap_or(pos);
                let dest = self.rtl_dest_ne_m;
                let near_z = ComplexField::abs(pos.z - self.auto.pos.z) <= p.nav_mc_alt_rad_m();
                let near_xy = (xy(&pos) - xy(&self.auto.pos)).fast_norm() <= p.nav_acc_rad_m();
                match self.rtl_phase {
                    RtlPhase::Climb if near_z => {
                        self.rtl_phase = RtlPhase::Return;
                        self.auto.pos = Vec3::new(dest.x, dest.y, self.auto.pos.z);
                    }
                    RtlPhase::Return if near_xy && near_z => {
                        self.rtl_phase = RtlPhase::Descend;
                        let z_desc = home.z - p.rtl_descend_alt_m();
                        self.auto.pos.z = max(z_desc, self.auto.pos.z);
                    }
                    RtlPhase::Descend if near_xy && near_z => {
                        self.rtl_phase = RtlPhase::Land;
                        self.land_xy = xy(&self.auto.pos);
                        self.land_yaw = self.auto.yaw;
                    }
                    _ => {}
                }
            }
            FlightMode::Mission => {
                if self.mission_dirty {
                    self.mission_dirty = false;
                    self.mission_landing = false;
                    if let Some(t) = self.mission_target {
                        let (cur, _, yaw) = self.current(ctx);
                        self.auto = AutoGoal {
                            pos: if t.land {
                                Vec3::new(t.pos_ned_m.x, t.pos_ned_m.y, cur.z)
                            } else {
                                t.pos_ned_m
                            },
                            yaw: t.yaw_rad.map(wrap_yaw_or_zero).unwrap_or(yaw),
                            speed_xy: self
                                .speed_override
                                .or(t.speed_m_s)
                                .unwrap_or(p.mpc_xy_cruise_m_s()),
                            climb: p.mpc_z_vel_max_up_m_s(),
                        };
                        // From the ground, climb vertically first.
                        self.mission_climb = self.armed
                            && self.land.landed()
                            && !t.land
                            && t.pos_ned_m.z < pos.z - 0.5;
                    }
                }
                if let Some(t) = self.mission_target {
                    if t.land
                        && !self.mission_landing
                        && (xy(&pos) - xy(&t.pos_ned_m)).fast_norm() <= p.nav_acc_rad_m()
                    {
                        self.mission_landing = true;
                        self.land_xy = xy(&t.pos_ned_m);
                        self.land_yaw = self.auto.yaw;
                    }
                    if self.mission_climb
                        && ComplexField::abs(pos.z - self.auto.pos.z) <= p.nav_mc_alt_rad_m()
                    {
                        self.mission_climb = false;
                    }
                }
            }
            _ => {}
        }
    }
}
