//! Missions: storage without heap, validation at upload time, and the executor that flies them
//! through the commander (AUTO.MISSION).
//!
//! The link (`sitl::mavlink::mission`) speaks the MAVLink mission protocol; it converts each item's
//! wire coordinates (lat/lon 1e-7 deg, altitude frame) into an [`ItemInput`] in the local NED
//! frame, [`MissionItem::parse`] validates it, and the link collects the items in a
//! [`MissionPlan`] that replaces the executor's plan only once the whole upload succeeded (so a
//! failed or cancelled upload leaves the old mission flying). Nothing here knows MAVLink framing;
//! command ids are MAV_CMD numbers (as PX4's `NAV_CMD`); the link encodes [`ItemError`] as
//! `MAV_MISSION_RESULT` (`sitl::mavlink::px4`).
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
//! | 17 NAV_LOITER_UNLIM | fly to the position (lat/lon 0: here; z NaN: current altitude), p4 yaw, hold | never: until MISSION_SET_CURRENT or a mode change |
//! | 31 NAV_LOITER_TO_ALT | fly to the position (lat/lon 0: here) at the altitude (multicopter: a waypoint) | position and altitude reached |
//! | 112 CONDITION_DELAY | the mission waits p1 s, holding the last target | p1 s |
//! | 189 DO_LAND_START | marks the landing sequence (RTL_TYPE 1, [`Mission::land_start_index`]) | at once |
//! | 179 DO_SET_HOME | home at p5..p7 (p1 = 1: where the vehicle is) | at once |
//! | 195 DO_SET_ROI_LOCATION, 201 DO_SET_ROI p1 3 | the auto modes face the location (`commander::roi`) | at once |
//! | 197 DO_SET_ROI_NONE, 201 DO_SET_ROI p1 0 | clear the ROI | at once |
//! | camera ([`CameraCommand`]: 206, 2000, 2001) | distance / interval triggering: [`MissionEvent::CameraTrigger`] | at once |
//! | payload ([`cmd::PAYLOAD`]: gimbal, video, camera modes) | nothing (no payload in the SITL), as PX4 SITL without a camera | at once |
//!
//! Refused with MAV_MISSION_UNSUPPORTED as PX4 does: 18 NAV_LOITER_TURNS, 115 CONDITION_YAW (PX4's
//! mission parser has neither), 3000 DO_VTOL_TRANSITION (a multicopter). The table with every
//! decision: `docs/mission-items.md`.
//!
//! A mission started on the ground climbs vertically to the first target's altitude first (the
//! commander's mission climb), so a mission without NAV_TAKEOFF works, as on PX4. Legs join
//! smoothly: the commander's reference shaper carries position and velocity across target
//! changes, within MPC_XY_CRUISE (or the DO_CHANGE_SPEED speed), MPC_Z_VEL_MAX_* and MPC_ACC_*.
//! An item with autocontinue 0 is held once reached until MISSION_SET_CURRENT or a mode change.
//!
//! # Progress
//! [`Mission::pop_event`] gives [`MissionEvent::Current`] whenever the current item changes and
//! [`MissionEvent::Reached`] when a navigation item, DO_CHANGE_SPEED or a DO / payload command is done
//! (PX4 sends MISSION_ITEM_REACHED for those; not for DO_JUMP, and not for NAV_RETURN_TO_LAUNCH, whose
//! flight belongs to Return mode — MAVSDK's `is_mission_finished` counts on exactly that).
//! [`Mission::state`] is MAVLink's MISSION_STATE: no mission, not started, active, paused (left
//! Mission mode part-way), complete (last item done, or handed over to Return). Entering Mission
//! mode again after completion restarts at item 0.

mod camera;
mod executor;
mod items;
mod landing;
mod plan;
mod targets;

pub use camera::{CameraCommand, CAMERA_MAX_TRIGGERS_PER_UPDATE};
pub use executor::{Mission, MissionEvent, MissionState};
pub use items::{Altitude, ItemError, ItemFrame, ItemInput, MissionItem, SpeedChange};
pub use plan::MissionPlan;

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
    /// MAV_CMD_NAV_LOITER_UNLIM.
    pub const NAV_LOITER_UNLIM: u16 = 17;
    /// MAV_CMD_NAV_LOITER_TURNS (refused: PX4 does not parse it).
    pub const NAV_LOITER_TURNS: u16 = 18;
    /// MAV_CMD_NAV_LOITER_TO_ALT.
    pub const NAV_LOITER_TO_ALT: u16 = 31;
    /// MAV_CMD_CONDITION_DELAY.
    pub const CONDITION_DELAY: u16 = 112;
    /// MAV_CMD_CONDITION_YAW (refused in missions: PX4 does not parse it).
    pub const CONDITION_YAW: u16 = 115;
    /// MAV_CMD_DO_SET_HOME.
    pub const DO_SET_HOME: u16 = 179;
    /// MAV_CMD_DO_LAND_START.
    pub const DO_LAND_START: u16 = 189;
    /// MAV_CMD_DO_SET_ROI_LOCATION.
    pub const DO_SET_ROI_LOCATION: u16 = 195;
    /// MAV_CMD_DO_SET_ROI_NONE.
    pub const DO_SET_ROI_NONE: u16 = 197;
    /// MAV_CMD_DO_SET_ROI (deprecated; p1 MAV_ROI mode).
    pub const DO_SET_ROI: u16 = 201;
    /// MAV_CMD_DO_SET_CAM_TRIGG_DIST.
    pub const DO_SET_CAM_TRIGG_DIST: u16 = 206;
    /// MAV_CMD_IMAGE_START_CAPTURE.
    pub const IMAGE_START_CAPTURE: u16 = 2000;
    /// MAV_CMD_IMAGE_STOP_CAPTURE.
    pub const IMAGE_STOP_CAPTURE: u16 = 2001;
    /// MAV_CMD_DO_VTOL_TRANSITION (refused on a multicopter).
    pub const DO_VTOL_TRANSITION: u16 = 3000;
    /// MAV_ROI_NONE (DO_SET_ROI p1).
    pub const ROI_NONE: crate::Real = 0.0;
    /// MAV_ROI_LOCATION (DO_SET_ROI p1).
    pub const ROI_LOCATION: crate::Real = 3.0;

    /// The item carries a position in x/y/z (lat/lon/alt in the global frames) that the link
    /// converts to the local frame: the navigation items, DO_SET_ROI_LOCATION, DO_SET_ROI with
    /// p1 = MAV_ROI_LOCATION, and DO_SET_HOME with p1 != 1 (p1 = 1: the current position).
    pub fn has_coordinates(command: u16, p1: crate::Real) -> bool {
        match command {
            NAV_WAYPOINT | NAV_TAKEOFF | NAV_LAND | NAV_LOITER_TIME | NAV_LOITER_UNLIM
            | NAV_LOITER_TO_ALT | DO_SET_ROI_LOCATION => true,
            DO_SET_ROI => p1 == ROI_LOCATION,
            DO_SET_HOME => p1 != 1.0,
            _ => false,
        }
    }

    /// Payload commands (camera, gimbal) a SITL without payload accepts and completes at once,
    /// as PX4 SITL without a camera or gimbal does, so that QGroundControl surveys and MAVSDK
    /// camera/gimbal actions upload and fly: DO_DIGICAM_CONTROL 203, DO_MOUNT_CONFIGURE 204,
    /// DO_MOUNT_CONTROL 205, DO_SET_CAM_TRIGG_INTERVAL 214, SET_CAMERA_MODE 530,
    /// DO_GIMBAL_MANAGER_PITCHYAW 1000, DO_GIMBAL_MANAGER_CONFIGURE 1001, VIDEO_START_CAPTURE
    /// 2500, VIDEO_STOP_CAPTURE 2501. The camera triggers (206, 2000, 2001) are
    /// [`super::CameraCommand`]s.
    pub const PAYLOAD: [u16; 9] = [203, 204, 205, 214, 530, 1000, 1001, 2500, 2501];
}
