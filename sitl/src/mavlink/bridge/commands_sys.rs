//! System commands and their ACK codes as PX4's `mavlink_receiver` and Commander give them:
//! command targeting (another component: FAILED), REQUEST_MESSAGE, GET_HOME_POSITION,
//! SET_MESSAGE_INTERVAL, PREFLIGHT_REBOOT_SHUTDOWN, and the PLAY_TUNE messages. Decisions:
//! docs/commands.md.
//!
//! Reboot and shutdown are only requested here ([`Bridge::power_request`]); the real-time
//! vehicle performs them after the tick's messages, once the ACK is queued.
//!
//! May use the bridge, the context, telemetry, wire and `firmware`.

use super::Bridge;
use crate::mavlink::context::LinkCtx;
use crate::mavlink::telemetry;
use crate::mavlink::wire::{Inbound, AUTOPILOT_COMPONENT_ID};
use ::mavlink::dialects::common::{MavCmd, MavResult, HEARTBEAT_DATA, HOME_POSITION_DATA};
use ::mavlink::MessageData;

use MavResult::{
    MAV_RESULT_ACCEPTED as ACCEPTED, MAV_RESULT_DENIED as DENIED, MAV_RESULT_FAILED as FAILED,
};

/// STATUSTEXT of a reboot or shutdown refused while armed.
pub const REBOOT_ARMED_TEXT: &str = "Reboot denied: vehicle armed";

/// What PREFLIGHT_REBOOT_SHUTDOWN asked the vehicle to do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PowerRequest {
    /// p1 1 (or 3, bootloader): restart the vehicle's state, keeping stored parameters and the
    /// mission.
    Reboot,
    /// p1 2: power off; as PX4 SITL the process ends once every vehicle in it is off.
    Shutdown,
}

impl Bridge {
    /// PX4 `evaluate_target_ok`: REQUEST_AUTOPILOT_CAPABILITIES and REQUEST_PROTOCOL_VERSION
    /// ignore the component; any other command must name ours (1) or all (0). A command to
    /// another component is answered FAILED (there is no component behind the autopilot to
    /// forward it to) and goes no further.
    pub(super) fn command_for_us(
        &mut self,
        inb: &Inbound,
        command: u16,
        target_component: u8,
    ) -> bool {
        let any_component = command == MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES as u16
            || command == MavCmd::MAV_CMD_REQUEST_PROTOCOL_VERSION as u16;
        if any_component || target_component == 0 || target_component == AUTOPILOT_COMPONENT_ID {
            return true;
        }
        self.ack(inb, command, FAILED);
        false
    }

    /// REQUEST_MESSAGE p1 = message id: ACCEPTED (the message follows the ACK) for a message
    /// Octolink builds; DENIED for an unknown id, a bad p1, or HOME_POSITION without a home
    /// (PX4 `handle_request_message_command`: the message could not be sent).
    pub(super) fn request_message(&mut self, p: &[f32; 7], ctx: &LinkCtx) -> MavResult {
        if !p[0].is_finite() || p[0] < 0.0 || p[0] > u32::MAX as f32 {
            return DENIED;
        }
        let id = p[0] as u32;
        if id == HOME_POSITION_DATA::ID {
            return home_available(ctx);
        }
        if telemetry::streamable(id) || telemetry::ON_REQUEST.contains(&id) {
            ACCEPTED
        } else {
            DENIED
        }
    }

    /// SET_MESSAGE_INTERVAL p1 id, p2 interval us (-1 off, 0 default): the sender's link only.
    /// Every failure (NaN, unknown or unstreamable id, HEARTBEAT, bad interval) is FAILED, as
    /// PX4 answers a failed `set_message_interval`.
    pub(super) fn set_message_interval(
        &mut self,
        inb: &Inbound,
        p: &[f32; 7],
        ctx: &LinkCtx,
    ) -> MavResult {
        if !p[0].is_finite() || !p[1].is_finite() || p[0] < 0.0 || p[1] < -1.0 {
            return FAILED;
        }
        if p[0] as u32 == HEARTBEAT_DATA::ID {
            return FAILED;
        }
        let Some(s) = self.schedulers.get_mut(inb.endpoint) else {
            return FAILED;
        };
        if s.set_interval(p[0] as u32, f64::from(p[1]), ctx.now_s) {
            ACCEPTED
        } else {
            FAILED
        }
    }

    /// PREFLIGHT_REBOOT_SHUTDOWN p1: 0 nothing (ACCEPTED); 1 reboot, 2 shutdown, 3 reboot to
    /// the bootloader (a reboot here): DENIED with a STATUSTEXT while armed (PX4
    /// `shutdownIfAllowed`), else ACCEPTED and done after this tick; NaN or any other value:
    /// DENIED. p2.. (companion, camera, gimbal) are ignored, as PX4.
    pub(super) fn reboot_shutdown(&mut self, p: &[f32; 7], ctx: &LinkCtx) -> MavResult {
        let req = match p[0] {
            0.0 => return ACCEPTED,
            1.0 | 3.0 => PowerRequest::Reboot,
            2.0 => PowerRequest::Shutdown,
            _ => return DENIED,
        };
        if ctx.vehicle.commander().armed() {
            self.warn(REBOOT_ARMED_TEXT);
            return DENIED;
        }
        self.power_request = Some(req);
        ACCEPTED
    }

    /// The vehicle's side of a reboot: forget who armed, the remembered commands, the ground
    /// station's heartbeat, injected failures and each link's message intervals (back to PX4's
    /// defaults). Kept: the mission link, parameter streams, storage, FTP and log state, the
    /// queued replies (the reboot's ACK).
    pub fn power_cycle(&mut self) {
        self.armed_by = None;
        self.executed.clear();
        self.gcs_heartbeat_s = None;
        self.failures = super::failure::InjectedFailures::default();
        // Every link back to its own default set (the GCS link "Normal", not "Onboard").
        self.schedulers = super::default_schedulers(self.system_id, self.schedulers.len());
        self.power_request = None;
    }
}

/// GET_HOME_POSITION (and REQUEST_MESSAGE HOME_POSITION): ACCEPTED with a home, else DENIED.
pub fn home_available(ctx: &LinkCtx) -> MavResult {
    if ctx.vehicle.commander().home_ned_m().is_some() {
        ACCEPTED
    } else {
        DENIED
    }
}
