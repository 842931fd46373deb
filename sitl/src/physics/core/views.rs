//! Read and write views of the parts of [`super::CoreVehicle`] that change as the core flies and
//! that the bridge reads by reference: the commander ([`CommanderRef`]) and the mission executor
//! ([`MissionRef`], [`MissionMut`]). Each method has the name of the core's method and returns the
//! f64 core's type (the f64 arm: the core's own value).

use super::convert_vehicle::plan_to_f32;
use super::ToF64;
use firmware::commander::{Commander, FlightMode, LandedState, OrbitStatus, SystemStatus};
use firmware::mission::{ItemError, Mission, MissionEvent, MissionPlan, MissionState};
use firmware::Vec3;

/// The commander of either core, read only, in f64.
#[derive(Clone, Copy)]
pub enum CommanderRef<'a> {
    /// The f64 core's.
    F64(&'a Commander),
    /// The f32 core's.
    F32(&'a firmware_f32::commander::Commander),
}

impl CommanderRef<'_> {
    /// Armed.
    pub fn armed(&self) -> bool {
        match self {
            CommanderRef::F64(c) => c.armed(),
            CommanderRef::F32(c) => c.armed(),
        }
    }

    /// Landed (land detector).
    pub fn landed(&self) -> bool {
        match self {
            CommanderRef::F64(c) => c.landed(),
            CommanderRef::F32(c) => c.landed(),
        }
    }

    /// MAV_LANDED_STATE class.
    pub fn landed_state(&self) -> LandedState {
        match self {
            CommanderRef::F64(c) => c.landed_state(),
            CommanderRef::F32(c) => c.landed_state().to_f64(),
        }
    }

    /// Age of the last offboard setpoint at `now_s` (s), `None` without one.
    pub fn offboard_setpoint_age_s(&self, now_s: f64) -> Option<f64> {
        match self {
            CommanderRef::F64(c) => c.offboard_setpoint_age_s(now_s),
            CommanderRef::F32(c) => c.offboard_setpoint_age_s(now_s as f32).to_f64(),
        }
    }

    /// The flight mode.
    pub fn mode(&self) -> FlightMode {
        match self {
            CommanderRef::F64(c) => c.mode(),
            CommanderRef::F32(c) => c.mode().to_f64(),
        }
    }

    /// MAV_STATE class.
    pub fn system_status(&self) -> SystemStatus {
        match self {
            CommanderRef::F64(c) => c.system_status(),
            CommanderRef::F32(c) => c.system_status().to_f64(),
        }
    }

    /// A failsafe is acting.
    pub fn failsafe_active(&self) -> bool {
        match self {
            CommanderRef::F64(c) => c.failsafe_active(),
            CommanderRef::F32(c) => c.failsafe_active(),
        }
    }

    /// Home, NED, m (`None` until set).
    pub fn home_ned_m(&self) -> Option<Vec3> {
        match self {
            CommanderRef::F64(c) => c.home_ned_m(),
            CommanderRef::F32(c) => c.home_ned_m().to_f64(),
        }
    }

    /// The running orbit, if any.
    pub fn orbit_status(&self) -> Option<OrbitStatus> {
        match self {
            CommanderRef::F64(c) => c.orbit_status(),
            CommanderRef::F32(c) => c.orbit_status().to_f64(),
        }
    }
}

/// The mission executor of either core, read only.
#[derive(Clone, Copy)]
pub enum MissionRef<'a> {
    /// The f64 core's.
    F64(&'a Mission),
    /// The f32 core's.
    F32(&'a firmware_f32::mission::Mission),
}

impl MissionRef<'_> {
    /// The plan is valid (every item accepted, jumps in range).
    pub fn is_valid(&self) -> bool {
        match self {
            MissionRef::F64(m) => m.is_valid(),
            MissionRef::F32(m) => m.is_valid(),
        }
    }

    /// Number of items.
    pub fn len(&self) -> usize {
        match self {
            MissionRef::F64(m) => m.len(),
            MissionRef::F32(m) => m.len(),
        }
    }

    /// No items.
    pub fn is_empty(&self) -> bool {
        match self {
            MissionRef::F64(m) => m.is_empty(),
            MissionRef::F32(m) => m.is_empty(),
        }
    }

    /// Index of the current item.
    pub fn current_seq(&self) -> u16 {
        match self {
            MissionRef::F64(m) => m.current_seq(),
            MissionRef::F32(m) => m.current_seq(),
        }
    }

    /// MISSION_CURRENT's mission_state.
    pub fn state(&self) -> MissionState {
        match self {
            MissionRef::F64(m) => m.state(),
            MissionRef::F32(m) => m.state().to_f64(),
        }
    }

    /// The plan's opaque id (MISSION_ACK / MISSION_CURRENT).
    pub fn opaque_id(&self) -> u32 {
        match self {
            MissionRef::F64(m) => m.opaque_id(),
            MissionRef::F32(m) => m.opaque_id(),
        }
    }
}

/// The mission executor of either core, for the mission protocol.
pub enum MissionMut<'a> {
    /// The f64 core's.
    F64(&'a mut Mission),
    /// The f32 core's.
    F32(&'a mut firmware_f32::mission::Mission),
}

impl MissionMut<'_> {
    /// `Mission::set_current`.
    pub fn set_current(&mut self, seq: u16, reset_jumps: bool) -> Result<(), ItemError> {
        match self {
            MissionMut::F64(m) => m.set_current(seq, reset_jumps),
            MissionMut::F32(m) => m.set_current(seq, reset_jumps).map_err(|e| e.to_f64()),
        }
    }

    /// `Mission::clear`.
    pub fn clear(&mut self) {
        match self {
            MissionMut::F64(m) => m.clear(),
            MissionMut::F32(m) => m.clear(),
        }
    }

    /// `Mission::replace`. The f64 core cannot refuse; the f32 plan has the same capacity, so
    /// its conversion cannot run out of room either (an error leaves the mission unchanged).
    pub fn replace(&mut self, plan: &MissionPlan, opaque_id: u32) -> Result<(), ItemError> {
        match self {
            MissionMut::F64(m) => m.replace(plan, opaque_id),
            MissionMut::F32(m) => m.replace(&plan_to_f32(plan)?, opaque_id),
        }
        Ok(())
    }

    /// `Mission::pop_event`.
    pub fn pop_event(&mut self) -> Option<MissionEvent> {
        match self {
            MissionMut::F64(m) => m.pop_event(),
            MissionMut::F32(m) => m.pop_event().map(|e| e.to_f64()),
        }
    }
}
