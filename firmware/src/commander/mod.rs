//! The commander: flight-mode state machine, arming, land detection, failsafes, and the reference
//! ("guidance") the position controller must follow.
//!
//! A plain struct with no clock and no heap: the caller passes `now_s` (s, any epoch, monotonic)
//! and a [`Context`] (vehicle state, parameters, health) on every call. It knows nothing of MAVLink:
//! `sitl::mavlink::bridge` maps commands to [`Request`]s, [`Refusal::reason`] and [`Event::text`]
//! to STATUSTEXT, and `sitl::mavlink::px4` encodes the mode as PX4's `custom_mode`.
//!
//! # Modules
//! [`FlightMode`] and the mode transitions in `modes`; [`Request`] and [`Refusal`] in `requests`;
//! [`Event`] in `events`; setpoints and [`Context`] in `inputs`; the failsafes and their latched
//! state in `failsafe`; [`Guidance`] in `guidance`, through the reference shaper in `shaper`;
//! the [`LandDetector`] in `land_detector`; the [`FailureDetector`] (motor and attitude failure)
//! in `failure_detector`. Everything the SITL uses is re-exported here.
//!
//! # Use, once per control step
//! 1. feed inputs as they arrive: [`Commander::set_offboard_setpoint`],
//!    [`Commander::set_manual_input`], [`Commander::set_mission_target`], and commands with
//!    [`Commander::request`] (a refused request changes nothing and returns the reason);
//! 2. `let guidance = commander.update(now_s, &ctx);` and hand `guidance` to the controller;
//! 3. remember the commanded collective thrust for the next `ctx.thrust_to_weight`;
//! 4. drain [`Commander::pop_event`] into STATUSTEXT / logs.
//!
//! # Decisions (PX4 multicopter behaviour unless said otherwise)
//! - **Boot** disarmed in **Hold** (AUTO.LOITER), like PX4 multicopters without RC. Home is set at
//!   the first update with a valid position and again at every arming on the ground.
//! - **Arming** needs: disarmed, landed, finite state, tilt < 30 deg, battery above BAT_LOW_THR,
//!   a mode that allows arming (not Land or Return) and whose requirements hold (position, manual
//!   input, offboard setpoint, mission). `force` (MAVLink magic 21196) skips every check, as PX4
//!   does (re-arming in the air included). Arming keeps the mode; arming in Takeoff mode takes off.
//! - Arming an armed vehicle / disarming a disarmed one is refused with a no-op refusal
//!   ([`Refusal::is_no_op`]): PX4 answers those with ACCEPTED (TRANSITION_NOT_CHANGED).
//! - **Disarming** needs landed unless `force` (force disarm in the air = kill).
//!   After any disarm the mode returns to the last mode that allows arming (PX4's "user intention
//!   after disarm"): a landing in Land mode ends in Hold, ready to arm again.
//! - **Auto-disarm**: landed and no takeoff for COM_DISARM_PRFLT s after arming, or landed for
//!   COM_DISARM_LAND s after a flight; a value <= 0 disables.
//! - **Mode switches** while armed are checked against the mode's requirements; while disarmed
//!   they are always accepted, as PX4 (`UserModeIntention::change`), and the arming checks the
//!   mode (e.g. "Arming denied: no valid mission"). Switching to the current mode is accepted and
//!   does nothing. (The link decodes DO_SET_MODE's AUTO with sub mode 0 as Mission, as PX4 does.)
//! - **Takeoff** (command, `takeoff`): disarmed, it switches to Takeoff and remembers the
//!   altitude, and arming then takes off (QGroundControl's Takeoff button, as PX4); armed, it
//!   needs a position. Target altitude = home + MIS_TAKEOFF_ALT
//!   (or the given altitude above home); climbs at MPC_TKO_SPEED; within 0.2 m of the target
//!   altitude with |v_z| < 0.3 m/s it switches to Hold at the takeoff target. In the air, a
//!   takeoff never descends (target = the higher of the two).
//! - **Land** holds the horizontal position where the vehicle stops and descends at
//!   MPC_Z_VEL_MAX_DN above MPC_LAND_ALT1, MPC_LAND_SPEED below MPC_LAND_ALT2 (linear between).
//! - **Return**: climb to max(RTL_RETURN_ALT, current altitude) above home, fly at MPC_XY_CRUISE
//!   to the closest of home and the rally points (`crate::geofence::rtl_destination_ne_m`, chosen
//!   when Return starts), descend to RTL_DESCEND_ALT above home, land (RTL_LAND_DELAY = 0, no
//!   cone). Arming is refused outside the geofence zones unless GF_ACTION is 0.
//! - **Offboard**: entering needs a setpoint younger than COM_OF_LOSS_T (armed or not). When the
//!   setpoints stop for COM_OF_LOSS_T the commander applies COM_OBL_RC_ACT (default: Position,
//!   which without manual input falls back to Hold = position hold where the vehicle stops) and
//!   queues [`Event::OffboardLost`]. A stale offboard mode also falls back to Hold when disarmed.
//! - **Manual modes** (Position, Altitude, Stabilized, Manual) need MANUAL_CONTROL input younger
//!   than COM_RC_LOSS_T. Its loss while armed applies NAV_RCL_ACT (default Return).
//! - Data link loss (NAV_DLL_ACT, COM_DL_LOSS_T), battery (COM_LOW_BAT_ACT, BAT_*_THR), geofence
//!   (GF_ACTION on [`Context::geofence`]: zones, GF_PREDICT, GF_MAX_*; `docs/geofence.md`) and loss of the position estimate (auto modes -> Land, Position ->
//!   Altitude) are failsafes too. PX4's COM_FAIL_ACT_T hold delay is not modelled.
//! - **Flight termination** ([`Request::FlightTermination`], a Terminate failsafe action, or the
//!   vehicle's failure detector through [`Commander::terminate_by_failure`]): [`Event::Terminated`],
//!   disarm, latched: arming is refused ([`Refusal::Terminated`]) until a new commander (reboot).
//!   Refused while disarmed ([`Refusal::TerminationNotArmed`]). `docs/failure-detection.md`.
//! - While a failsafe action is in effect [`Commander::system_status`] is Critical; a mode
//!   request by the user or a disarm clears it.
//! - **Most severe action wins** (PX4's failsafe order: Position < Altitude < Stabilized < Hold <
//!   Return < Land < Terminate): while one failsafe action is in effect, a later, milder one
//!   only reports its event (a data-link-loss Hold does not interrupt a critical-battery Land).
//!   No failsafe acts while disarmed; their events are still reported.
//!
//! # Guidance
//! Auto and position modes produce a smooth reference ([`Guidance::Track`]): position, velocity
//! and acceleration that respect MPC_XY_CRUISE / MPC_Z_VEL_MAX_* / MPC_ACC_* / MPC_YAWRAUTO_MAX,
//! generated by a velocity-and-acceleration-limited "square-root" approach to the goal (time-optimal
//! braking with a linear final approach of gain 2 1/s). The reference is continuous across mode
//! changes while flying, so a mode switch never steps the setpoint. In velocity-commanded channels
//! (sticks, landing descent) the reference is kept on a leash (2 m horizontal, 1 m vertical) of the
//! vehicle, so a vehicle that cannot follow (on the ground, in wind) does not run up a large error;
//! while landing this leash pushes the reference into the ground, the thrust drops and the land
//! detector sees it.

use crate::so3::PI;
use crate::{Real, Vec3};
use nalgebra::Vector2;

mod cruise;
mod events;
mod failsafe;
pub mod failure_detector;
mod follow;
mod guidance;
mod inputs;
mod land_detector;
mod modes;
mod orbit;
mod requests;
pub mod roi;
mod shaper;
mod takeoff;

pub use events::{DisarmReason, Event, Severity};
pub use failure_detector::{FailureDetector, FailureDetectorInput, FailureReport};
pub use follow::{FollowTarget, FOLLOW_TARGET_TIMEOUT_S};
pub use guidance::Guidance;
pub use inputs::{
    AttitudeSetpoint, Context, LocalSetpoint, ManualInput, NavTarget, OffboardSetpoint,
    RatesSetpoint, Sensors,
};
pub use land_detector::{LandDetector, LandDetectorInput};
pub use modes::{FlightMode, LandedState, RtlPhase, SystemStatus};
pub use orbit::{
    OrbitRequest, OrbitStatus, OrbitYaw, ORBIT_ACC_MAX_M_S2, ORBIT_RADIUS_MAX_M,
    ORBIT_RADIUS_MIN_M, ORBIT_SPEED_MAX_M_S,
};
pub use requests::{Refusal, Request};
pub use shaper::{LEASH_XY_M, LEASH_Z_M};

use events::EventQueue;
use failsafe::FailsafeState;
use inputs::vec_finite;
use shaper::Shaper;

/// A horizontal (north, east) vector, NED, m or m/s.
type Vec2 = Vector2<Real>;

/// Takeoff is done within this distance of the target altitude, m.
pub const TAKEOFF_ALT_TOLERANCE_M: Real = 0.2;
/// ... and below this vertical speed, m/s.
pub const TAKEOFF_VZ_TOLERANCE_M_S: Real = 0.3;
/// Arming refused above this tilt of the body z axis from the vertical, rad (30 deg).
pub const ARM_MAX_TILT_RAD: Real = PI / 6.0;
/// Longest time step the reference generator integrates; longer gaps are treated as this, s.
pub const MAX_DT_S: Real = 0.1;
/// Capacity of the event queue ([`Commander::pop_event`]); when full the oldest is dropped.
pub const EVENT_QUEUE_LEN: usize = 8;

/// Goal of the auto modes (Takeoff, Hold, Mission, Return before landing).
#[derive(Clone, Copy, Debug, PartialEq)]
struct AutoGoal {
    pos: Vec3,
    yaw: Real,
    speed_xy: Real,
    climb: Real,
}

/// The flight-mode state machine. See the module docs for the rules. `Clone` (snapshots for
/// tests and replays) but deliberately not `Copy`.
#[derive(Clone, Debug, PartialEq)]
pub struct Commander {
    armed: bool,
    mode: FlightMode,
    mode_after_disarm: FlightMode,
    /// Latched failsafe conditions and the failsafe action in effect.
    failsafe: FailsafeState,
    home: Option<Vec3>,
    armed_at_s: Real,
    has_taken_off: bool,
    land: LandDetector,
    landed_since_s: Real,
    last_update_s: Option<Real>,
    offboard: Option<(Real, OffboardSetpoint)>,
    offboard_yaw: Real,
    manual: Option<(Real, ManualInput)>,
    att_yaw: Real,
    mission_target: Option<NavTarget>,
    mission_dirty: bool,
    mission_landing: bool,
    mission_climb: bool,
    takeoff_alt_req: Option<Real>,
    auto: AutoGoal,
    land_xy: Vec2,
    land_yaw: Real,
    rtl_phase: RtlPhase,
    /// Where Return flies, north-east, m (home or a rally point; chosen when Return starts).
    rtl_dest_ne_m: Vec2,
    /// The reference generator while it is live (tracking modes); `None` otherwise.
    shaper: Option<Shaper>,
    events: EventQueue,
    /// Flight termination latched (until a new commander, i.e. a reboot).
    terminated: bool,
    /// The orbit of Orbit mode (meaningful only in that mode).
    orbit: OrbitStatus,
    /// Follow Me target and filter.
    follow: follow::FollowState,
    /// Region of interest, NED, m (see `roi`).
    roi: Option<Vec3>,
    /// DO_CHANGE_SPEED override of the auto modes' horizontal speed, m/s (see `cruise`).
    speed_override: Option<Real>,
}

impl Default for Commander {
    fn default() -> Self {
        Self::new()
    }
}

impl Commander {
    /// Disarmed, Hold, landed, no home yet (a `const fn`: `Vehicle::empty`).
    pub const fn new() -> Self {
        Self {
            armed: false,
            mode: FlightMode::Hold,
            mode_after_disarm: FlightMode::Hold,
            failsafe: FailsafeState::NEW,
            home: None,
            armed_at_s: 0.0,
            has_taken_off: false,
            land: LandDetector::new(),
            landed_since_s: 0.0,
            last_update_s: None,
            offboard: None,
            offboard_yaw: 0.0,
            manual: None,
            att_yaw: 0.0,
            mission_target: None,
            mission_dirty: false,
            mission_landing: false,
            mission_climb: false,
            takeoff_alt_req: None,
            auto: AutoGoal {
                pos: Vec3::new(0.0, 0.0, 0.0),
                yaw: 0.0,
                speed_xy: 0.0,
                climb: 0.0,
            },
            land_xy: Vec2::new(0.0, 0.0),
            land_yaw: 0.0,
            rtl_phase: RtlPhase::Climb,
            rtl_dest_ne_m: Vec2::new(0.0, 0.0),
            shaper: None,
            events: EventQueue::new(),
            terminated: false,
            orbit: OrbitStatus {
                center_ned_m: Vec2::new(0.0, 0.0),
                z_ned_m: 0.0,
                radius_m: orbit::ORBIT_DEFAULT_RADIUS_M,
                speed_m_s: orbit::ORBIT_DEFAULT_SPEED_M_S,
                yaw: OrbitYaw::FrontToCenter,
                initial_yaw_rad: 0.0,
                approaching: true,
            },
            follow: follow::FollowState::NEW,
            roi: None,
            speed_override: None,
        }
    }

    /// Time of the last arming, s (`None` while disarmed).
    pub fn armed_since_s(&self) -> Option<Real> {
        self.armed.then_some(self.armed_at_s)
    }

    /// Flight termination is latched: motors off, arming refused until reboot.
    pub fn is_terminated(&self) -> bool {
        self.terminated
    }

    /// Flight termination from the failure detector (the vehicle's critical-failure action):
    /// see [`Request::FlightTermination`]; also when disarmed (then only latched).
    pub fn terminate_by_failure(&mut self, ctx: &Context) {
        self.terminate(ctx);
    }

    /// Disarm at once by a failsafe (PX4: critical failure during spool-up disarms instead of
    /// terminating). Does nothing when disarmed.
    pub fn disarm_by_failure(&mut self, ctx: &Context) {
        if self.armed {
            self.disarm(events::DisarmReason::Failsafe, ctx);
        }
    }

    /// Queue an event (the vehicle's failure detector reports through the commander's queue).
    pub fn push_event(&mut self, event: Event) {
        self.events.push(event);
    }

    /// Armed.
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// Current mode.
    pub fn mode(&self) -> FlightMode {
        self.mode
    }

    /// Landed (the land detector's verdict).
    pub fn landed(&self) -> bool {
        self.land.landed()
    }

    /// Ground contact at the last update (the land detector's contact before its 0.5 s
    /// hysteresis, PX4's `ground_contact`).
    pub fn ground_contact(&self) -> bool {
        self.land.ground_contact_now()
    }

    /// Landed state for EXTENDED_SYS_STATE.
    pub fn landed_state(&self) -> LandedState {
        if self.land.landed() {
            return LandedState::OnGround;
        }
        match self.mode {
            FlightMode::Land => LandedState::Landing,
            FlightMode::Rtl if self.rtl_phase == RtlPhase::Land => LandedState::Landing,
            FlightMode::Mission if self.mission_landing => LandedState::Landing,
            FlightMode::Takeoff => LandedState::Takeoff,
            FlightMode::Mission if self.mission_climb => LandedState::Takeoff,
            _ => LandedState::InAir,
        }
    }

    /// Home, NED, m (`None` until a valid position was seen).
    pub fn home_ned_m(&self) -> Option<Vec3> {
        self.home
    }

    /// Standby / Active / Critical.
    pub fn system_status(&self) -> SystemStatus {
        if !self.armed {
            SystemStatus::Standby
        } else if self.failsafe.action.is_some() || self.failsafe.bat_crit {
            SystemStatus::Critical
        } else {
            SystemStatus::Active
        }
    }

    /// A failsafe action is in effect.
    pub fn failsafe_active(&self) -> bool {
        self.failsafe.action.is_some()
    }

    /// Phase of Return mode (`None` in other modes).
    pub fn rtl_phase(&self) -> Option<RtlPhase> {
        (self.mode == FlightMode::Rtl).then_some(self.rtl_phase)
    }

    /// Goal of the auto modes (takeoff target, hold position, ...), NED, m; `None` in other modes.
    pub fn auto_goal_ned_m(&self) -> Option<Vec3> {
        matches!(
            self.mode,
            FlightMode::Takeoff | FlightMode::Hold | FlightMode::Mission | FlightMode::Rtl
        )
        .then_some(self.auto.pos)
    }

    /// The mission executor's current target.
    pub fn mission_target(&self) -> Option<NavTarget> {
        self.mission_target
    }

    /// Age of the last offboard setpoint at `now_s`, s.
    pub fn offboard_setpoint_age_s(&self, now_s: Real) -> Option<Real> {
        self.offboard.map(|(t, _)| now_s - t)
    }

    /// Next event, oldest first.
    pub fn pop_event(&mut self) -> Option<Event> {
        self.events.pop()
    }

    /// Queue an event the vehicle observed outside the commander (the estimator's GNSS fusion
    /// transitions), reported like the commander's own.
    pub fn report(&mut self, e: Event) {
        self.events.push(e);
    }

    /// Events dropped because the queue was full.
    pub fn events_dropped(&self) -> u32 {
        self.events.dropped
    }

    /// Advance the state machine to `now_s` and return what the controller must do.
    #[must_use]
    pub fn update(&mut self, now_s: Real, ctx: &Context) -> Guidance {
        let dt_s = self.update_state(now_s, ctx);
        self.guidance(now_s, dt_s, ctx)
    }

    /// The state-machine half of [`Self::update`] (home, land detector, failsafes, auto-disarm):
    /// returns the time since the last update, s, 0..=MAX_DT_S, for [`Self::update_guidance`].
    pub(crate) fn update_state(&mut self, now_s: Real, ctx: &Context) -> Real {
        let dt = match self.last_update_s {
            Some(t) if now_s.is_finite() && t.is_finite() => (now_s - t).clamp(0.0, MAX_DT_S),
            _ => 0.0,
        };
        if now_s.is_finite() {
            self.last_update_s = Some(now_s);
        }
        let s = ctx.state;
        if self.home.is_none() && ctx.position_valid && vec_finite(&s.pos_ned_m) {
            self.home = Some(s.pos_ned_m);
            self.events.push(Event::HomeSet);
        }

        // Land detection.
        let was_landed = self.land.landed();
        let landed = self.land.update(
            now_s,
            &LandDetectorInput {
                // PX4 MulticopterLandDetector: no horizontal-movement test without a valid
                // horizontal velocity (v_xy_valid false after a GPS loss).
                vel_ned_m_s: if ctx.position_valid {
                    s.vel_ned_m_s
                } else {
                    Vec3::new(0.0, 0.0, s.vel_ned_m_s.z)
                },
                alt_above_ground_m: ctx.sensors.alt_above_ground_m,
                thrust_to_weight: ctx.thrust_to_weight,
            },
        );
        if self.armed && was_landed && !landed {
            self.has_taken_off = true;
            self.events.push(Event::TakeoffDetected);
        }
        if !was_landed && landed {
            self.landed_since_s = now_s;
            if self.armed {
                self.events.push(Event::Landed);
            }
        }

        self.progress(ctx);
        self.apply_roi(ctx);
        self.failsafes(now_s, ctx);
        self.auto_disarm(now_s, ctx);
        dt
    }

    /// The reference half of [`Self::update`]: what the controller must do, after
    /// [`Self::update_state`] returned `dt_s`.
    #[must_use]
    pub(crate) fn update_guidance(&mut self, now_s: Real, dt_s: Real, ctx: &Context) -> Guidance {
        self.guidance(now_s, dt_s, ctx)
    }

    fn auto_disarm(&mut self, now_s: Real, ctx: &Context) {
        if !self.armed || !self.land.landed() {
            return;
        }
        let p = ctx.params;
        let (prflt, land_t) = (p.com_disarm_prflt_s(), p.com_disarm_land_s());
        if !self.has_taken_off && prflt > 0.0 && now_s - self.armed_at_s >= prflt - 1e-6 {
            self.disarm(DisarmReason::AutoPreflight, ctx);
        } else if self.has_taken_off && land_t > 0.0 && now_s - self.landed_since_s >= land_t - 1e-6
        {
            self.disarm(DisarmReason::AutoLanded, ctx);
        }
    }
}
