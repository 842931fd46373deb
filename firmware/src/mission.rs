//! Missions: storage without heap, validation at upload time, and the executor that flies them
//! through the commander (AUTO.MISSION).
//!
//! The link (`sitl::mavlink::mission`) speaks the MAVLink mission protocol; it converts each item's
//! wire coordinates (lat/lon 1e-7 deg, altitude frame) into an [`ItemInput`] in the local NED
//! frame, [`MissionItem::parse`] validates it, and the link collects the items in a
//! [`MissionPlan`] that replaces the executor's plan only once the whole upload succeeded (so a
//! failed or cancelled upload leaves the old mission flying). Nothing here knows MAVLink framing;
//! command ids are MAV_CMD numbers (as PX4's `NAV_CMD`) and errors map to `MAV_MISSION_RESULT`
//! with [`ItemError::mav_mission_result`].
//!
//! # Items (PX4 multicopter semantics unless said otherwise)
//! | MAV_CMD | Meaning | Done when |
//! |---|---|---|
//! | 16 NAV_WAYPOINT | fly to the position (p1 hold time s, p2 acceptance radius m, > 0 overrides NAV_ACC_RAD; p4 yaw deg, NaN keeps the heading) | within the radius horizontally and NAV_MC_ALT_RAD vertically, then held p1 s |
//! | 22 NAV_TAKEOFF | climb vertically to the altitude (lat/lon 0: where the vehicle is) | altitude within NAV_MC_ALT_RAD |
//! | 21 NAV_LAND | fly to the position at the current altitude, then land (lat/lon 0: here) | the land detector says landed |
//! | 19 NAV_LOITER_TIME | fly to the position (lat/lon 0: here; z NaN: current altitude), hold p1 s | position reached, then p1 s |
//! | 93 NAV_DELAY | hold where the vehicle is for p1 s (MAVSDK's `loiter_time_s`; p1 < 0, time of day, is unsupported) | p1 s |
//! | 20 NAV_RETURN_TO_LAUNCH | switch to Return (AUTO.RTL), as PX4 does; the mission is complete | (the mode change) |
//! | 178 DO_CHANGE_SPEED | p1 speed type (0 air, 1 ground: horizontal speed; 2/3 climb/descent: ignored), p2 speed m/s (-1 no change, -2 default MPC_XY_CRUISE) | at once |
//! | 177 DO_JUMP | p1 target seq, p2 repeat count (-1 forever): jump p2 times, then continue | at once |
//! | payload ([`cmd::PAYLOAD`]: camera, gimbal, ROI) | nothing (no payload in the SITL), as PX4 SITL without a camera | at once |
//!
//! A mission started on the ground climbs vertically to the first target's altitude first (the
//! commander's mission climb), so a mission without NAV_TAKEOFF works, as on PX4. Legs join
//! smoothly: the commander's reference shaper carries position and velocity across target
//! changes, within MPC_XY_CRUISE (or the DO_CHANGE_SPEED speed), MPC_Z_VEL_MAX_* and MPC_ACC_*.
//! An item with autocontinue 0 is held once reached until MISSION_SET_CURRENT or a mode change.
//!
//! # Progress
//! [`Mission::pop_event`] gives [`MissionEvent::Current`] whenever the current item changes and
//! [`MissionEvent::Reached`] when a navigation item, DO_CHANGE_SPEED or a payload command is done
//! (PX4 sends MISSION_ITEM_REACHED for those; not for DO_JUMP, and not for NAV_RETURN_TO_LAUNCH, whose
//! flight belongs to Return mode — MAVSDK's `is_mission_finished` counts on exactly that).
//! [`Mission::state`] is MAVLink's MISSION_STATE: no mission, not started, active, paused (left
//! Mission mode part-way), complete (last item done, or handed over to Return). Entering Mission
//! mode again after completion restarts at item 0.

use crate::commander::{Commander, Context, FlightMode, NavTarget, Request};
use crate::so3;
use crate::{Real, Vec3};
use nalgebra::ComplexField;

/// Most items a mission can hold (MAVLink MISSION_COUNT above it: MAV_MISSION_NO_SPACE).
pub const MISSION_CAPACITY: usize = 128;
/// Capacity of the progress event queue (oldest dropped when full).
pub const MISSION_EVENT_QUEUE_LEN: usize = 16;

/// MAV_CMD ids of the commands the executor flies.
pub mod cmd {
    /// MAV_CMD_NAV_WAYPOINT.
    pub const NAV_WAYPOINT: u16 = 16;
    /// MAV_CMD_NAV_LOITER_TIME.
    pub const NAV_LOITER_TIME: u16 = 19;
    /// MAV_CMD_NAV_RETURN_TO_LAUNCH.
    pub const NAV_RETURN_TO_LAUNCH: u16 = 20;
    /// MAV_CMD_NAV_LAND.
    pub const NAV_LAND: u16 = 21;
    /// MAV_CMD_NAV_TAKEOFF.
    pub const NAV_TAKEOFF: u16 = 22;
    /// MAV_CMD_NAV_DELAY.
    pub const NAV_DELAY: u16 = 93;
    /// MAV_CMD_DO_JUMP.
    pub const DO_JUMP: u16 = 177;
    /// MAV_CMD_DO_CHANGE_SPEED.
    pub const DO_CHANGE_SPEED: u16 = 178;

    /// Payload commands (camera, gimbal, region of interest) a SITL without payload accepts and
    /// completes at once, as PX4 SITL without a camera does, so that QGroundControl surveys and
    /// MAVSDK camera/gimbal actions upload and fly: DO_DIGICAM_CONTROL 203, DO_MOUNT_CONFIGURE 204,
    /// DO_MOUNT_CONTROL 205, DO_SET_CAM_TRIGG_DIST 206, DO_SET_ROI 201, DO_SET_CAM_TRIGG_INTERVAL
    /// 214, SET_CAMERA_MODE 530, DO_GIMBAL_MANAGER_PITCHYAW 1000, DO_GIMBAL_MANAGER_CONFIGURE 1001,
    /// IMAGE_START_CAPTURE 2000, IMAGE_STOP_CAPTURE 2001, VIDEO_START_CAPTURE 2500,
    /// VIDEO_STOP_CAPTURE 2501.
    pub const PAYLOAD: [u16; 13] = [
        201, 203, 204, 205, 206, 214, 530, 1000, 1001, 2000, 2001, 2500, 2501,
    ];
}

// ------------------------------------------------------------------------------------------------
// Items and their validation
// ------------------------------------------------------------------------------------------------

/// How an item's coordinates are given (after the link's conversion of the wire frame).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ItemFrame {
    /// No coordinates (MAV_FRAME_MISSION 2): DO commands, Return, delay.
    Mission,
    /// North/east in the local frame, m; `z` is local NED down, m (MAV_FRAME_LOCAL_NED 1, and
    /// the AMSL global frames 0/5 once the link has converted the altitude).
    Local,
    /// North/east in the local frame, m; `z` is the altitude above home, up, m
    /// (MAV_FRAME_GLOBAL_RELATIVE_ALT 3 / _INT 6): resolved against home when flown.
    AboveHome,
}

/// One item as the link hands it over, coordinates already local.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ItemInput {
    /// MAV_CMD id.
    pub command: u16,
    /// Frame of `ne_m` and `z`.
    pub frame: ItemFrame,
    /// param1..param4 as received (NaN where MAVLink allows "not set").
    pub params: [Real; 4],
    /// North, east, m, in the local frame; `None` when the item has no horizontal position
    /// (lat = lon = 0 in a global frame: "here" for takeoff, land and loiter). For `Mission`
    /// frame items: param5 and param6 as received.
    pub ne_m: Option<[Real; 2]>,
    /// param7: altitude as `frame` says (NaN allowed only where the command does not need it).
    pub z: Real,
    /// Continue with the next item once this one is done.
    pub autocontinue: bool,
}

/// Altitude of a mission position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Altitude {
    /// Local NED z (down), m.
    Ned(Real),
    /// Above home (up), m; resolved when the item is flown.
    AboveHome(Real),
}

/// What DO_CHANGE_SPEED does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpeedChange {
    /// Horizontal speed from now on, m/s, > 0.
    Set(Real),
    /// Back to MPC_XY_CRUISE (p2 = -2).
    Default,
    /// Nothing (p2 = -1, or a climb/descent speed type).
    Unchanged,
}

/// A validated mission item.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MissionItem {
    /// NAV_WAYPOINT.
    Waypoint {
        /// North, east, m.
        ne_m: [Real; 2],
        /// Altitude.
        alt: Altitude,
        /// Time to stay once reached, s, >= 0.
        hold_s: Real,
        /// Acceptance radius, m (`None`: NAV_ACC_RAD).
        accept_radius_m: Option<Real>,
        /// Heading at the waypoint, rad (`None`: keep).
        yaw_rad: Option<Real>,
    },
    /// NAV_TAKEOFF.
    Takeoff {
        /// North, east, m (`None`: where the vehicle is).
        ne_m: Option<[Real; 2]>,
        /// Altitude.
        alt: Altitude,
        /// Heading, rad (`None`: keep).
        yaw_rad: Option<Real>,
    },
    /// NAV_LAND.
    Land {
        /// North, east, m (`None`: where the vehicle is).
        ne_m: Option<[Real; 2]>,
        /// Heading, rad (`None`: keep).
        yaw_rad: Option<Real>,
    },
    /// NAV_LOITER_TIME.
    LoiterTime {
        /// North, east, m (`None`: where the vehicle is).
        ne_m: Option<[Real; 2]>,
        /// Altitude (`None`: the current one).
        alt: Option<Altitude>,
        /// Time to loiter once there, s, >= 0.
        time_s: Real,
    },
    /// NAV_DELAY: hold here.
    Delay {
        /// Delay, s, >= 0.
        time_s: Real,
    },
    /// NAV_RETURN_TO_LAUNCH.
    ReturnToLaunch,
    /// DO_CHANGE_SPEED.
    ChangeSpeed(SpeedChange),
    /// A payload command ([`cmd::PAYLOAD`]): no effect in the SITL, done at once.
    Payload {
        /// MAV_CMD id.
        command: u16,
    },
    /// DO_JUMP.
    Jump {
        /// Target item index.
        target: u16,
        /// Jumps to make (`None`: forever).
        repeat: Option<u16>,
    },
}

/// Why an item or a mission was refused (MAV_MISSION_RESULT via [`ItemError::mav_mission_result`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ItemError {
    /// Generic error (MAV_MISSION_ERROR 1).
    Error,
    /// The frame is not supported for this command (MAV_MISSION_UNSUPPORTED_FRAME 2).
    UnsupportedFrame,
    /// The command is not supported (MAV_MISSION_UNSUPPORTED 3).
    Unsupported,
    /// More than [`MISSION_CAPACITY`] items (MAV_MISSION_NO_SPACE 4).
    NoSpace,
    /// param1..param7 invalid (MAV_MISSION_INVALID_PARAM1..7, 6..12); the value is 1..=7.
    InvalidParam(u8),
    /// Item out of sequence (MAV_MISSION_INVALID_SEQUENCE 13).
    InvalidSequence,
    /// The transfer was cancelled or timed out (MAV_MISSION_OPERATION_CANCELLED 15).
    Cancelled,
}

impl ItemError {
    /// MAV_MISSION_RESULT value.
    pub fn mav_mission_result(self) -> u8 {
        match self {
            ItemError::Error => 1,
            ItemError::UnsupportedFrame => 2,
            ItemError::Unsupported => 3,
            ItemError::NoSpace => 4,
            ItemError::InvalidParam(n) => 5 + n.clamp(1, 7),
            ItemError::InvalidSequence => 13,
            ItemError::Cancelled => 15,
        }
    }

    /// Short text for STATUSTEXT (at most 40 characters; the link prefixes the item number).
    pub fn reason(self) -> &'static str {
        match self {
            ItemError::Error => "error",
            ItemError::UnsupportedFrame => "unsupported frame",
            ItemError::Unsupported => "unsupported command",
            ItemError::NoSpace => "too many items",
            ItemError::InvalidParam(1) => "invalid param1",
            ItemError::InvalidParam(2) => "invalid param2",
            ItemError::InvalidParam(3) => "invalid param3",
            ItemError::InvalidParam(4) => "invalid param4",
            ItemError::InvalidParam(5) => "invalid latitude / x",
            ItemError::InvalidParam(6) => "invalid longitude / y",
            ItemError::InvalidParam(_) => "invalid altitude / z",
            ItemError::InvalidSequence => "item out of sequence",
            ItemError::Cancelled => "transfer cancelled",
        }
    }
}

fn opt_yaw(deg: Real) -> Option<Real> {
    deg.is_finite().then(|| so3::wrap_pi(deg * so3::PI / 180.0))
}

fn nonneg_time(t: Real, param: u8) -> Result<Real, ItemError> {
    if t.is_nan() {
        Ok(0.0)
    } else if t.is_finite() && t >= 0.0 {
        Ok(t)
    } else {
        Err(ItemError::InvalidParam(param))
    }
}

impl MissionItem {
    /// Validate an item. Checks: a frame with coordinates for the navigation commands that need
    /// a position (UNSUPPORTED_FRAME otherwise), finite coordinates (NaN/inf x: PARAM5_X, y:
    /// PARAM6_Y, z: PARAM7) and a horizontal position for waypoints (lat = lon = 0: PARAM5_X),
    /// sane parameters (negative or infinite times, radii, speeds: PARAM1..4), integer jump
    /// targets and repeat counts; unknown commands: UNSUPPORTED. Jump targets are checked against
    /// the whole mission by [`MissionPlan::validate`].
    pub fn parse(i: &ItemInput) -> Result<MissionItem, ItemError> {
        let [p1, p2, _p3, p4] = i.params;
        let positional = matches!(
            i.command,
            cmd::NAV_WAYPOINT | cmd::NAV_TAKEOFF | cmd::NAV_LAND | cmd::NAV_LOITER_TIME
        );
        let known = positional
            || matches!(
                i.command,
                cmd::NAV_DELAY | cmd::NAV_RETURN_TO_LAUNCH | cmd::DO_CHANGE_SPEED | cmd::DO_JUMP
            )
            || cmd::PAYLOAD.contains(&i.command);
        if !known {
            return Err(ItemError::Unsupported);
        }
        if positional && i.frame == ItemFrame::Mission {
            return Err(ItemError::UnsupportedFrame);
        }
        let ne = |required: bool| -> Result<Option<[Real; 2]>, ItemError> {
            match i.ne_m {
                Some([n, e]) => {
                    if !n.is_finite() {
                        Err(ItemError::InvalidParam(5))
                    } else if !e.is_finite() {
                        Err(ItemError::InvalidParam(6))
                    } else {
                        Ok(Some([n, e]))
                    }
                }
                None if required => Err(ItemError::InvalidParam(5)),
                None => Ok(None),
            }
        };
        let alt = |z: Real| -> Result<Altitude, ItemError> {
            if !z.is_finite() {
                return Err(ItemError::InvalidParam(7));
            }
            Ok(match i.frame {
                ItemFrame::AboveHome => Altitude::AboveHome(z),
                _ => Altitude::Ned(z),
            })
        };
        Ok(match i.command {
            cmd::NAV_WAYPOINT => {
                let accept = if p2.is_nan() || p2 == 0.0 {
                    None
                } else if p2.is_finite() && p2 > 0.0 {
                    Some(p2)
                } else {
                    return Err(ItemError::InvalidParam(2));
                };
                MissionItem::Waypoint {
                    ne_m: ne(true)?.unwrap_or([0.0, 0.0]),
                    alt: alt(i.z)?,
                    hold_s: nonneg_time(p1, 1)?,
                    accept_radius_m: accept,
                    yaw_rad: opt_yaw(p4),
                }
            }
            cmd::NAV_TAKEOFF => MissionItem::Takeoff {
                ne_m: ne(false)?,
                alt: alt(i.z)?,
                yaw_rad: opt_yaw(p4),
            },
            cmd::NAV_LAND => MissionItem::Land {
                ne_m: ne(false)?,
                yaw_rad: opt_yaw(p4),
            },
            cmd::NAV_LOITER_TIME => MissionItem::LoiterTime {
                ne_m: ne(false)?,
                alt: if i.z.is_nan() { None } else { Some(alt(i.z)?) },
                time_s: nonneg_time(p1, 1)?,
            },
            cmd::NAV_DELAY => {
                if !(p1.is_finite() && p1 >= 0.0) {
                    // p1 = -1 means "use time of day in p2..p4", which a SITL has no use for.
                    return Err(ItemError::InvalidParam(1));
                }
                MissionItem::Delay { time_s: p1 }
            }
            cmd::NAV_RETURN_TO_LAUNCH => MissionItem::ReturnToLaunch,
            cmd::DO_CHANGE_SPEED => {
                let kind = if p1.is_nan() { 1.0 } else { p1 };
                if !(kind.is_finite() && (0.0..=3.0).contains(&kind)) {
                    return Err(ItemError::InvalidParam(1));
                }
                let change = if p2 == -1.0 {
                    SpeedChange::Unchanged
                } else if p2 == -2.0 {
                    SpeedChange::Default
                } else if p2.is_finite() && p2 > 0.0 {
                    if kind >= 2.0 {
                        SpeedChange::Unchanged
                    } else {
                        SpeedChange::Set(p2)
                    }
                } else {
                    return Err(ItemError::InvalidParam(2));
                };
                MissionItem::ChangeSpeed(change)
            }
            cmd::DO_JUMP => {
                let integer = |x: Real| x.is_finite() && ComplexField::floor(x) == x;
                if !(integer(p1) && p1 >= 0.0 && p1 < MISSION_CAPACITY as Real) {
                    return Err(ItemError::InvalidParam(1));
                }
                if !(integer(p2) && p2 >= -1.0 && p2 <= u16::MAX as Real) {
                    return Err(ItemError::InvalidParam(2));
                }
                MissionItem::Jump {
                    target: p1 as u16,
                    repeat: if p2 < 0.0 { None } else { Some(p2 as u16) },
                }
            }
            c if cmd::PAYLOAD.contains(&c) => MissionItem::Payload { command: c },
            _ => return Err(ItemError::Unsupported),
        })
    }

    /// A navigation item (something the vehicle flies), as opposed to a DO command or a jump.
    pub fn is_nav(&self) -> bool {
        !matches!(
            self,
            MissionItem::ChangeSpeed(_) | MissionItem::Jump { .. } | MissionItem::Payload { .. }
        )
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Entry {
    item: MissionItem,
    autocontinue: bool,
}

const EMPTY: Entry = Entry {
    item: MissionItem::ReturnToLaunch,
    autocontinue: true,
};

/// A mission: up to [`MISSION_CAPACITY`] validated items, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct MissionPlan {
    items: [Entry; MISSION_CAPACITY],
    len: usize,
}

impl Default for MissionPlan {
    fn default() -> Self {
        Self::new()
    }
}

impl MissionPlan {
    /// Empty.
    pub const fn new() -> Self {
        Self {
            items: [EMPTY; MISSION_CAPACITY],
            len: 0,
        }
    }

    /// Number of items.
    pub fn len(&self) -> usize {
        self.len
    }

    /// No items.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Remove every item.
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Append an item; [`ItemError::NoSpace`] when full.
    pub fn push(&mut self, item: MissionItem, autocontinue: bool) -> Result<(), ItemError> {
        if self.len >= MISSION_CAPACITY {
            return Err(ItemError::NoSpace);
        }
        self.items[self.len] = Entry { item, autocontinue };
        self.len += 1;
        Ok(())
    }

    /// Item `seq`.
    pub fn get(&self, seq: usize) -> Option<&MissionItem> {
        (seq < self.len).then(|| &self.items[seq].item)
    }

    /// Autocontinue flag of item `seq`.
    pub fn autocontinue(&self, seq: usize) -> bool {
        seq < self.len && self.items[seq].autocontinue
    }

    /// Whole-mission checks: every DO_JUMP targets an existing item other than itself
    /// (MAV_MISSION_INVALID_PARAM1 otherwise). Returns the first bad item's index.
    pub fn validate(&self) -> Result<(), (u16, ItemError)> {
        for (k, e) in self.items[..self.len].iter().enumerate() {
            if let MissionItem::Jump { target, .. } = e.item {
                let t = usize::from(target);
                if t >= self.len || t == k {
                    return Err((k as u16, ItemError::InvalidParam(1)));
                }
            }
        }
        Ok(())
    }
}

// ------------------------------------------------------------------------------------------------
// Executor
// ------------------------------------------------------------------------------------------------

/// MAVLink MISSION_STATE.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MissionState {
    /// No mission on the vehicle (1).
    NoMission,
    /// Loaded, never flown since the upload (2).
    NotStarted,
    /// Being flown in Mission mode (3).
    Active,
    /// Started, then Mission mode was left before the end (4).
    Paused,
    /// The last item is done, or the mission handed over to Return (5).
    Complete,
}

impl MissionState {
    /// MISSION_STATE value: 1 no mission, 2 not started, 3 active, 4 paused, 5 complete.
    pub fn mav_mission_state(self) -> u8 {
        match self {
            MissionState::NoMission => 1,
            MissionState::NotStarted => 2,
            MissionState::Active => 3,
            MissionState::Paused => 4,
            MissionState::Complete => 5,
        }
    }
}

/// Progress notices for the link (MISSION_CURRENT, MISSION_ITEM_REACHED, STATUSTEXT).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MissionEvent {
    /// The current item changed to this index.
    Current(u16),
    /// This item is done.
    Reached(u16),
    /// The mission is complete (last item done, or handed over to Return).
    Finished,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    /// Flying to the current item's target (or waiting for its condition).
    Approach,
    /// Target reached at this time; waiting for the hold / loiter time.
    Holding(Real),
    /// Done, autocontinue off: stay until told otherwise.
    Stopped,
}

/// The mission executor: the plan, the current item, and what it is doing about it.
#[derive(Clone, Debug, PartialEq)]
pub struct Mission {
    plan: MissionPlan,
    jumps_done: [u16; MISSION_CAPACITY],
    current: usize,
    state: MissionState,
    phase: Phase,
    item_start_s: Real,
    /// Where the vehicle was when the current item started (for "here" positions), NED, m.
    here_ned_m: Vec3,
    speed_m_s: Option<Real>,
    in_mission: bool,
    restart_item: bool,
    opaque_id: u32,
    events: [Option<MissionEvent>; MISSION_EVENT_QUEUE_LEN],
    ev_head: usize,
    ev_len: usize,
}

impl Default for Mission {
    fn default() -> Self {
        Self::new()
    }
}

/// Most item transitions handled per update (DO items and jumps run at once; a loop of jumps
/// without a navigation item in between is cut here and continues at the next update).
const MAX_TRANSITIONS_PER_UPDATE: usize = 2 * MISSION_CAPACITY;

impl Mission {
    /// No mission.
    pub const fn new() -> Self {
        Self {
            plan: MissionPlan::new(),
            jumps_done: [0; MISSION_CAPACITY],
            current: 0,
            state: MissionState::NoMission,
            phase: Phase::Approach,
            item_start_s: 0.0,
            here_ned_m: Vec3::new(0.0, 0.0, 0.0),
            speed_m_s: None,
            in_mission: false,
            restart_item: false,
            opaque_id: 0,
            events: [None; MISSION_EVENT_QUEUE_LEN],
            ev_head: 0,
            ev_len: 0,
        }
    }

    // --- getters ---------------------------------------------------------------------------------

    /// The plan.
    pub fn plan(&self) -> &MissionPlan {
        &self.plan
    }
    /// A mission is loaded (Mission mode may be entered).
    pub fn is_valid(&self) -> bool {
        !self.plan.is_empty()
    }
    /// Number of items.
    pub fn len(&self) -> usize {
        self.plan.len()
    }
    /// No items.
    pub fn is_empty(&self) -> bool {
        self.plan.is_empty()
    }
    /// Index of the current item (0 without a mission).
    pub fn current_seq(&self) -> u16 {
        self.current as u16
    }
    /// MISSION_STATE.
    pub fn state(&self) -> MissionState {
        self.state
    }
    /// Identifier of the loaded mission given by the uploader (MAVLink opaque_id / mission_id).
    pub fn opaque_id(&self) -> u32 {
        self.opaque_id
    }
    /// Horizontal speed set by DO_CHANGE_SPEED, m/s (`None`: MPC_XY_CRUISE).
    pub fn speed_m_s(&self) -> Option<Real> {
        self.speed_m_s
    }
    /// Next progress event, oldest first.
    pub fn pop_event(&mut self) -> Option<MissionEvent> {
        if self.ev_len == 0 {
            return None;
        }
        let e = self.events[self.ev_head].take();
        self.ev_head = (self.ev_head + 1) % MISSION_EVENT_QUEUE_LEN;
        self.ev_len -= 1;
        e
    }

    fn push_event(&mut self, e: MissionEvent) {
        if self.ev_len == MISSION_EVENT_QUEUE_LEN {
            self.events[self.ev_head] = None;
            self.ev_head = (self.ev_head + 1) % MISSION_EVENT_QUEUE_LEN;
            self.ev_len -= 1;
        }
        self.events[(self.ev_head + self.ev_len) % MISSION_EVENT_QUEUE_LEN] = Some(e);
        self.ev_len += 1;
    }

    // --- changes from the link -------------------------------------------------------------------

    /// Replace the mission (an upload succeeded; the plan must have passed
    /// [`MissionPlan::validate`]). Starts at item 0; if Mission mode is flying, the new mission
    /// is flown from item 0 at the next update.
    pub fn replace(&mut self, plan: &MissionPlan, opaque_id: u32) {
        self.plan.clone_from(plan);
        self.opaque_id = opaque_id;
        self.reset_progress();
        self.push_event(MissionEvent::Current(0));
    }

    /// Remove the mission (MISSION_CLEAR_ALL, an upload of 0 items). Mission mode, if flying,
    /// falls back to Hold at the next update.
    pub fn clear(&mut self) {
        self.plan.clear();
        self.opaque_id = 0;
        self.reset_progress();
        self.state = MissionState::NoMission;
    }

    fn reset_progress(&mut self) {
        self.jumps_done = [0; MISSION_CAPACITY];
        self.current = 0;
        self.phase = Phase::Approach;
        self.speed_m_s = None;
        self.state = if self.plan.is_empty() {
            MissionState::NoMission
        } else {
            MissionState::NotStarted
        };
        self.restart_item = true;
    }

    /// Make item `seq` current (MISSION_SET_CURRENT, DO_SET_MISSION_CURRENT, MISSION_START p1).
    /// `reset_jumps` also resets the DO_JUMP counters. Out of range: InvalidSequence, nothing
    /// changes. A completed mission becomes paused (or not started for item 0).
    pub fn set_current(&mut self, seq: u16, reset_jumps: bool) -> Result<(), ItemError> {
        let seq = usize::from(seq);
        if seq >= self.plan.len() {
            return Err(ItemError::InvalidSequence);
        }
        if reset_jumps {
            self.jumps_done = [0; MISSION_CAPACITY];
        }
        self.current = seq;
        self.phase = Phase::Approach;
        self.restart_item = true;
        if self.state == MissionState::Complete {
            self.state = if seq == 0 {
                MissionState::NotStarted
            } else {
                MissionState::Paused
            };
        }
        self.push_event(MissionEvent::Current(seq as u16));
        Ok(())
    }

    // --- periodic --------------------------------------------------------------------------------

    /// Run the executor for this control step: call before [`Commander::update`] with the same
    /// `now_s` and context. Flies only in Mission mode while armed; otherwise it keeps its place.
    pub fn update(&mut self, now_s: Real, commander: &mut Commander, ctx: &Context) {
        let flying = commander.mode() == FlightMode::Mission && commander.armed();
        if self.plan.is_empty() {
            self.state = MissionState::NoMission;
            self.in_mission = false;
            if flying {
                // The mission was cleared in flight: hold (PX4 loiters).
                let _ = commander.set_mission_target(None);
                let _ = commander.request(now_s, Request::SetMode(FlightMode::Hold), ctx);
            }
            return;
        }
        if !flying {
            if self.in_mission {
                self.in_mission = false;
                if self.state == MissionState::Active {
                    self.state = MissionState::Paused;
                }
            }
            return;
        }
        if !self.in_mission {
            // Entering Mission mode: resume the current item, or restart a completed mission.
            self.in_mission = true;
            if self.state == MissionState::Complete {
                self.jumps_done = [0; MISSION_CAPACITY];
                self.current = 0;
                self.speed_m_s = None;
                self.push_event(MissionEvent::Current(0));
            }
            self.restart_item = true;
        }
        if self.state == MissionState::Complete && !self.restart_item {
            // Finished in Mission mode: hold at the last target.
            return;
        }
        self.state = MissionState::Active;
        if self.restart_item {
            self.restart_item = false;
            self.start_item(now_s, commander, ctx);
        }
        for _ in 0..MAX_TRANSITIONS_PER_UPDATE {
            if self.state != MissionState::Active || !self.step_item(now_s, commander, ctx) {
                break;
            }
        }
    }

    /// Begin the current item: remember where the vehicle is, send its target.
    fn start_item(&mut self, now_s: Real, commander: &mut Commander, ctx: &Context) {
        self.phase = Phase::Approach;
        self.item_start_s = now_s;
        self.here_ned_m = ctx.state.pos_ned_m;
        if let Some(t) = self.target(commander, ctx) {
            // Targets are built from validated, finite items; a refusal cannot happen.
            let _ = commander.set_mission_target(Some(t));
        } else if matches!(self.plan.get(self.current), Some(MissionItem::Delay { .. })) {
            // Hold at the last target.
            let _ = commander.set_mission_target(None);
        }
    }

    fn home_z(commander: &Commander, ctx: &Context) -> Real {
        commander
            .home_ned_m()
            .map(|h| h.z)
            .unwrap_or(ctx.state.pos_ned_m.z)
    }

    fn resolve(&self, alt: Altitude, commander: &Commander, ctx: &Context) -> Real {
        match alt {
            Altitude::Ned(z) => z,
            Altitude::AboveHome(a) => Self::home_z(commander, ctx) - a,
        }
    }

    fn ne_or_here(&self, ne: Option<[Real; 2]>) -> [Real; 2] {
        ne.unwrap_or([self.here_ned_m.x, self.here_ned_m.y])
    }

    /// The commander target of the current item (`None` for items without one).
    fn target(&self, commander: &Commander, ctx: &Context) -> Option<NavTarget> {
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
                let z = self.resolve(alt, commander, ctx).min(self.here_ned_m.z);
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
            _ => None,
        }
    }

    /// Handle the current item; returns true when it moved on to another item (so that DO items
    /// chain within one update).
    fn step_item(&mut self, now_s: Real, commander: &mut Commander, ctx: &Context) -> bool {
        let Some(item) = self.plan.get(self.current).copied() else {
            return false;
        };
        let p = ctx.params;
        let pos = ctx.state.pos_ned_m;
        match item {
            MissionItem::Payload { .. } => {
                self.done(now_s, commander, ctx, true);
                true
            }
            MissionItem::ChangeSpeed(c) => {
                match c {
                    SpeedChange::Set(v) => self.speed_m_s = Some(v),
                    SpeedChange::Default => self.speed_m_s = None,
                    SpeedChange::Unchanged => {}
                }
                self.done(now_s, commander, ctx, true);
                true
            }
            MissionItem::Jump { target, repeat } => {
                let k = self.current;
                let go = repeat.is_none_or(|r| self.jumps_done[k] < r);
                if go {
                    self.jumps_done[k] = self.jumps_done[k].saturating_add(1);
                    self.current = usize::from(target);
                    self.push_event(MissionEvent::Current(target));
                    self.start_item(now_s, commander, ctx);
                } else {
                    self.done(now_s, commander, ctx, false);
                }
                true
            }
            MissionItem::ReturnToLaunch => {
                // As PX4: the RTL item hands over to Return mode; no "reached" for it.
                let r = commander.request(now_s, Request::ReturnToLaunch, ctx);
                if r.is_err() {
                    let _ = commander.request(now_s, Request::Land, ctx);
                }
                self.state = MissionState::Complete;
                self.push_event(MissionEvent::Finished);
                false
            }
            _ => {
                if self.phase == Phase::Stopped {
                    return false;
                }
                let reached = match item {
                    MissionItem::Waypoint {
                        accept_radius_m, ..
                    } => self.position_reached(accept_radius_m, commander, ctx),
                    MissionItem::LoiterTime { .. } => self.position_reached(None, commander, ctx),
                    MissionItem::Takeoff { .. } => {
                        let z = self.target(commander, ctx).map_or(pos.z, |t| t.pos_ned_m.z);
                        !commander.landed() && ComplexField::abs(pos.z - z) <= p.nav_mc_alt_rad_m()
                    }
                    MissionItem::Land { .. } => commander.landed(),
                    MissionItem::Delay { .. } => true,
                    _ => true,
                };
                if !reached {
                    return false;
                }
                let wait = match item {
                    MissionItem::Waypoint { hold_s, .. } => hold_s,
                    MissionItem::LoiterTime { time_s, .. } | MissionItem::Delay { time_s } => {
                        time_s
                    }
                    _ => 0.0,
                };
                let since = match self.phase {
                    Phase::Holding(t) => t,
                    _ => {
                        let t = if matches!(item, MissionItem::Delay { .. }) {
                            self.item_start_s
                        } else {
                            now_s
                        };
                        self.phase = Phase::Holding(t);
                        t
                    }
                };
                if now_s - since + 1e-6 < wait {
                    return false;
                }
                self.done(now_s, commander, ctx, true)
            }
        }
    }

    fn position_reached(&self, radius: Option<Real>, commander: &Commander, ctx: &Context) -> bool {
        let Some(t) = self.target(commander, ctx) else {
            return true;
        };
        let p = ctx.params;
        let d = ctx.state.pos_ned_m - t.pos_ned_m;
        let r = radius.unwrap_or(p.nav_acc_rad_m());
        ComplexField::sqrt(d.x * d.x + d.y * d.y) <= r
            && ComplexField::abs(d.z) <= p.nav_mc_alt_rad_m()
    }

    /// The current item is done: report it, then move on (or stop). Returns true when the
    /// current item changed.
    fn done(
        &mut self,
        now_s: Real,
        commander: &mut Commander,
        ctx: &Context,
        report: bool,
    ) -> bool {
        let k = self.current;
        if report {
            self.push_event(MissionEvent::Reached(k as u16));
        }
        if !self.plan.autocontinue(k) && self.plan.get(k).is_some_and(|i| i.is_nav()) {
            self.phase = Phase::Stopped;
            return false;
        }
        if k + 1 < self.plan.len() {
            self.current = k + 1;
            self.push_event(MissionEvent::Current(self.current as u16));
            self.start_item(now_s, commander, ctx);
            true
        } else {
            // Last item done: hold at its target (PX4 multicopters loiter in Mission mode).
            self.phase = Phase::Stopped;
            self.state = MissionState::Complete;
            self.push_event(MissionEvent::Finished);
            false
        }
    }
}
