//! The mission executor ([`Mission`]): flies a [`MissionPlan`] item by item through the
//! commander (AUTO.MISSION), reports its progress ([`MissionEvent`]) and MISSION_STATE.

use super::camera::Camera;
use super::items::{ItemError, MissionItem, SpeedChange};
use super::plan::MissionPlan;
use super::{MISSION_CAPACITY, MISSION_EVENT_QUEUE_LEN};
use crate::commander::{Commander, Context, FlightMode, Request};
use crate::{Real, Vec3};
use nalgebra::ComplexField;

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

/// Progress notices for the link (MISSION_CURRENT, MISSION_ITEM_REACHED, STATUSTEXT).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MissionEvent {
    /// The current item changed to this index.
    Current(u16),
    /// This item is done.
    Reached(u16),
    /// The mission is complete (last item done, or handed over to Return).
    Finished,
    /// A picture would be taken now (camera triggering): its sequence number, from 0 at boot.
    CameraTrigger(u32),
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
    pub(super) plan: MissionPlan,
    pub(super) jumps_done: [u16; MISSION_CAPACITY],
    pub(super) current: usize,
    pub(super) state: MissionState,
    phase: Phase,
    item_start_s: Real,
    /// Where the vehicle was when the current item started (for "here" positions), NED, m.
    pub(super) here_ned_m: Vec3,
    pub(super) speed_m_s: Option<Real>,
    pub(super) in_mission: bool,
    pub(super) restart_item: bool,
    opaque_id: u32,
    pub(super) camera: Camera,
    /// Commander mode was Return at the last update (RTL_TYPE 1 takes over on entry).
    pub(super) was_rtl: bool,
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
            camera: Camera::NEW,
            was_rtl: false,
            events: [None; MISSION_EVENT_QUEUE_LEN],
            ev_head: 0,
            ev_len: 0,
        }
    }

    /// As [`Self::new`], in place (`Vehicle::configure`: no 5.6 kB `Mission` passes through the
    /// stack). The values are `new`'s, one field at a time (`const` blocks, so no whole `Mission`
    /// constant lands in flash); the destructuring makes a new field a compile error here.
    pub fn reset(&mut self) {
        let Mission {
            plan,
            jumps_done,
            current,
            state,
            phase,
            item_start_s,
            here_ned_m,
            speed_m_s,
            in_mission,
            restart_item,
            opaque_id,
            camera,
            was_rtl,
            events,
            ev_head,
            ev_len,
        } = self;
        plan.reset();
        *jumps_done = const { Mission::new().jumps_done };
        *current = const { Mission::new().current };
        *state = const { Mission::new().state };
        *phase = const { Mission::new().phase };
        *item_start_s = const { Mission::new().item_start_s };
        *here_ned_m = const { Mission::new().here_ned_m };
        *speed_m_s = const { Mission::new().speed_m_s };
        *in_mission = const { Mission::new().in_mission };
        *restart_item = const { Mission::new().restart_item };
        *opaque_id = const { Mission::new().opaque_id };
        *camera = const { Mission::new().camera };
        *was_rtl = const { Mission::new().was_rtl };
        *events = const { Mission::new().events };
        *ev_head = const { Mission::new().ev_head };
        *ev_len = const { Mission::new().ev_len };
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
        let e = self.events.get_mut(self.ev_head).and_then(Option::take);
        self.ev_head = (self.ev_head + 1) % MISSION_EVENT_QUEUE_LEN;
        self.ev_len -= 1;
        e
    }

    pub(super) fn push_event(&mut self, e: MissionEvent) {
        if self.ev_len == MISSION_EVENT_QUEUE_LEN {
            if let Some(slot) = self.events.get_mut(self.ev_head) {
                *slot = None;
            }
            self.ev_head = (self.ev_head + 1) % MISSION_EVENT_QUEUE_LEN;
            self.ev_len -= 1;
        }
        if let Some(slot) = self
            .events
            .get_mut((self.ev_head + self.ev_len) % MISSION_EVENT_QUEUE_LEN)
        {
            *slot = Some(e);
        }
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
        self.camera.stop();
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
        if commander.armed() {
            let pos = ctx.state.pos_ned_m;
            let (first, n) = self.camera.update(now_s, [pos.x, pos.y]);
            for k in 0..n {
                self.push_event(MissionEvent::CameraTrigger(first.wrapping_add(k)));
            }
        }
        self.rtl_mission_landing(now_s, commander, ctx);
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
        } else if matches!(
            self.plan.get(self.current),
            Some(MissionItem::Delay { .. } | MissionItem::ConditionDelay { .. })
        ) {
            // Hold at the last target.
            let _ = commander.set_mission_target(None);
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
            MissionItem::Payload { .. } | MissionItem::LandStart => {
                self.done(now_s, commander, ctx, true);
                true
            }
            MissionItem::SetHome { pos: target } => {
                let pos_ned_m =
                    target.map(|(ne, a)| Vec3::new(ne[0], ne[1], self.resolve(a, commander, ctx)));
                // Refused only without a position estimate (p1 = 1): PX4 goes on as well.
                let _ = commander.request(now_s, Request::SetHome { pos_ned_m }, ctx);
                self.done(now_s, commander, ctx, true);
                true
            }
            MissionItem::Roi { pos: target } => {
                let roi_ned_m =
                    target.map(|(ne, a)| Vec3::new(ne[0], ne[1], self.resolve(a, commander, ctx)));
                let _ = commander.request(now_s, Request::SetRoi { roi_ned_m }, ctx);
                self.done(now_s, commander, ctx, true);
                true
            }
            MissionItem::Camera(c) => {
                self.camera.command(c, now_s, [pos.x, pos.y]);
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
                let done_k = self.jumps_done.get(k).copied().unwrap_or(u16::MAX);
                let go = repeat.is_none_or(|r| done_k < r);
                if go {
                    if let Some(d) = self.jumps_done.get_mut(k) {
                        *d = d.saturating_add(1);
                    }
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
                    MissionItem::LoiterTime { .. }
                    | MissionItem::LoiterUnlimited { .. }
                    | MissionItem::LoiterToAlt { .. } => {
                        self.position_reached(None, commander, ctx)
                    }
                    MissionItem::Takeoff { .. } => {
                        let z = self.target(commander, ctx).map_or(pos.z, |t| t.pos_ned_m.z);
                        !commander.landed() && ComplexField::abs(pos.z - z) <= p.nav_mc_alt_rad_m()
                    }
                    MissionItem::Land { .. } => commander.landed(),
                    _ => true,
                };
                if !reached {
                    return false;
                }
                let wait = match item {
                    MissionItem::Waypoint { hold_s, .. } => hold_s,
                    MissionItem::LoiterTime { time_s, .. }
                    | MissionItem::Delay { time_s }
                    | MissionItem::ConditionDelay { time_s } => time_s,
                    // Held until the mission is moved on (MISSION_SET_CURRENT, a mode change).
                    MissionItem::LoiterUnlimited { .. } => Real::INFINITY,
                    _ => 0.0,
                };
                let since = match self.phase {
                    Phase::Holding(t) => t,
                    _ => {
                        let t = if matches!(
                            item,
                            MissionItem::Delay { .. } | MissionItem::ConditionDelay { .. }
                        ) {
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
