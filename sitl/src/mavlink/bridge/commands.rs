//! Commands: COMMAND_LONG / COMMAND_INT (and the SET_MODE message) -> firmware requests, and the
//! one COMMAND_ACK every copy of a command gets.
//!
//! A retransmission (confirmation > 0) of a command executed in the last [`DEDUPE_WINDOW_S`] is
//! acknowledged with the stored result and not executed again. NaN means "not set" where a
//! parameter is optional (MAVSDK sends NaN for unused ones); NaN in a required parameter, or a value
//! out of range, is DENIED and changes nothing. A refusal of the commander (pre-arm checks, wrong
//! state) is TEMPORARILY_REJECTED with a STATUSTEXT giving the reason; an unknown command is
//! UNSUPPORTED; a command to another component FAILED. Messages requested by a command
//! (REQUEST_MESSAGE, ...) follow their ACK. COMMAND_INT x, y are degrees * 1e7 (INT32_MAX:
//! unset), decoded once here ([`int_to_deg`]). The table of every command: docs/commands.md.
//!
//! Per peer: retransmissions are recognised per [`PeerId`] (a stranger reusing a client's
//! sysid/compid neither replays nor poisons its stored results). SET_MESSAGE_INTERVAL changes
//! the sender's link only; HEARTBEAT's interval is refused with FAILED, as PX4. A force disarm
//! (ARM_DISARM p1 0, p2 21196) while not landed is accepted only from the peer that armed the
//! vehicle ([`Bridge::armed_by`]) or a signed link ([`LinkCtx::link_is_signed`]); others get
//! DENIED and a STATUSTEXT. PX4 accepts it from anyone (docs/security-per-peer.md).
//!
//! May use the bridge, the context, telemetry, the mission protocol, px4 encodings and `firmware`.

// SET_MODE is deprecated in MAVLink but ground stations still send it.
#![allow(deprecated)]

use super::{commands_nav, commands_sys, Bridge, CommandExecution, PeerId};
use crate::mavlink::context::LinkCtx;
use crate::mavlink::px4;
use crate::mavlink::wire::{Inbound, OutMsg, Outbound};
use ::mavlink::dialects::common::{
    MavCmd, MavFrame, MavModeFlag, MavResult, MavSeverity, AUTOPILOT_VERSION_DATA,
    COMMAND_INT_DATA, COMMAND_LONG_DATA, FLIGHT_INFORMATION_DATA, HOME_POSITION_DATA,
    PROTOCOL_VERSION_DATA, SET_MODE_DATA,
};
use ::mavlink::MessageData;
use firmware::commander::{Refusal, Request};

/// PX4's magic value in ARM_DISARM p2 that forces arming/disarming.
pub const FORCE_MAGIC: f32 = 21196.0;
/// How long an executed command is remembered for retransmissions, s.
pub const DEDUPE_WINDOW_S: f64 = 3.0;
/// STATUSTEXT of a force disarm in flight from a peer that may not send it.
pub const FORCE_DISARM_DENIED_TEXT: &str = "Force disarm denied: not the arming client";
/// Highest takeoff altitude above home accepted by NAV_TAKEOFF, m.
const MAX_TAKEOFF_ABOVE_HOME_M: f64 = 1000.0;

/// One command as received, in COMMAND_LONG form.
#[derive(Clone, Copy, Debug)]
pub struct Command {
    /// The command.
    pub command: MavCmd,
    /// Retransmission counter (COMMAND_LONG; always 0 for COMMAND_INT).
    pub confirmation: u8,
    /// param1..param7. For COMMAND_INT p5, p6 are x, y scaled as PX4 does (1e-7: degrees for
    /// the global frames), NaN for INT32_MAX ("unset"); see [`Command::lat_lon_deg`].
    pub params: [f32; 7],
    /// p5, p6 in full precision, deg (f32 rounds a latitude to ~0.5 m): COMMAND_INT x, y * 1e-7
    /// (NaN for INT32_MAX), COMMAND_LONG p5, p6 widened.
    pub lat_lon_deg: (f64, f64),
    /// COMMAND_INT only: its frame (COMMAND_LONG has none: altitudes are AMSL, as PX4).
    pub frame: Option<MavFrame>,
}

/// COMMAND_INT x or y -> degrees (PX4 `mavlink_receiver`: value / 1e7; INT32_MAX = unset, NaN).
pub fn int_to_deg(v: i32) -> f64 {
    if v == i32::MAX {
        f64::NAN
    } else {
        f64::from(v) * 1e-7
    }
}

impl Bridge {
    /// Queue a COMMAND_ACK for `command` to the sender of `inb`.
    pub(super) fn ack(&mut self, inb: &Inbound, command: u16, result: MavResult) {
        self.out.push(Outbound {
            dest: inb.reply_dest(),
            component_id: crate::mavlink::wire::AUTOPILOT_COMPONENT_ID,
            msg: OutMsg::Ack {
                command,
                result: result as u8,
                target_system: inb.sender_system(),
                target_component: inb.header.component_id,
            },
        });
    }

    /// STATUSTEXT for a commander refusal, at CRITICAL: PX4's Commander reports refused arming,
    /// takeoff and mode changes with `mavlink_log_critical` ("Arming denied: ...").
    pub(super) fn refused(&mut self, r: Refusal) {
        self.statustext(MavSeverity::MAV_SEVERITY_CRITICAL, r.reason());
    }

    pub(super) fn command_long(&mut self, inb: &Inbound, c: &COMMAND_LONG_DATA, ctx: &mut LinkCtx) {
        if !self.command_for_us(inb, c.command as u16, c.target_component) {
            return;
        }
        let cmd = Command {
            command: c.command,
            confirmation: c.confirmation,
            params: [
                c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
            ],
            lat_lon_deg: (f64::from(c.param5), f64::from(c.param6)),
            frame: None,
        };
        self.command(inb, &cmd, ctx);
    }

    pub(super) fn command_int(&mut self, inb: &Inbound, c: &COMMAND_INT_DATA, ctx: &mut LinkCtx) {
        if !self.command_for_us(inb, c.command as u16, c.target_component) {
            return;
        }
        let (x_deg, y_deg) = (int_to_deg(c.x), int_to_deg(c.y));
        let cmd = Command {
            command: c.command,
            confirmation: 0,
            params: [
                c.param1,
                c.param2,
                c.param3,
                c.param4,
                x_deg as f32,
                y_deg as f32,
                c.z,
            ],
            lat_lon_deg: (x_deg, y_deg),
            frame: Some(c.frame),
        };
        self.command(inb, &cmd, ctx);
    }

    /// SET_MODE: base mode must have CUSTOM_MODE_ENABLED and a PX4 custom mode Octolink knows.
    pub(super) fn set_mode(&mut self, m: &SET_MODE_DATA, ctx: &mut LinkCtx) {
        let custom = m
            .base_mode
            .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED);
        match (custom, px4::mode_from_custom_mode(m.custom_mode)) {
            (true, Some(mode)) => {
                if let Err(r) =
                    ctx.vehicle
                        .request(ctx.now_s, Request::SetMode(mode), ctx.state, ctx.sensors)
                {
                    self.refused(r);
                }
            }
            _ => self.warn("SET_MODE refused: unknown mode"),
        }
    }

    /// Dedupe, execute, acknowledge, then send what the command requested.
    fn command(&mut self, inb: &Inbound, c: &Command, ctx: &mut LinkCtx) {
        let now_s = ctx.now_s;
        let id = c.command as u16;
        let key = (PeerId::of(inb), id);
        self.executed
            .retain(|_, e| now_s - e.at_s < DEDUPE_WINDOW_S);
        if c.confirmation > 0 {
            if let Some(e) = self.executed.get(&key) {
                let r = e.result;
                self.ack(inb, id, r);
                return;
            }
        }
        let was_armed = ctx.vehicle.commander().armed();
        let r = self.execute(inb, c, ctx);
        self.note_arming(inb, was_armed, ctx);
        self.executed.insert(
            key,
            CommandExecution {
                at_s: now_s,
                result: r,
            },
        );
        self.ack(inb, id, r);
        if r == MavResult::MAV_RESULT_ACCEPTED {
            let requested = match c.command {
                MavCmd::MAV_CMD_REQUEST_MESSAGE => Some(c.params[0] as u32),
                MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => Some(AUTOPILOT_VERSION_DATA::ID),
                MavCmd::MAV_CMD_GET_HOME_POSITION => Some(HOME_POSITION_DATA::ID),
                MavCmd::MAV_CMD_REQUEST_PROTOCOL_VERSION => Some(PROTOCOL_VERSION_DATA::ID),
                MavCmd::MAV_CMD_REQUEST_FLIGHT_INFORMATION => Some(FLIGHT_INFORMATION_DATA::ID),
                _ => None,
            };
            if let Some(id) = requested {
                if let Some(m) = self.link_message(id, &ctx.snapshot()) {
                    self.send(inb.reply_dest(), m);
                }
            }
        }
    }

    /// Remember who armed the vehicle (the sender of the command that took it from disarmed to
    /// armed); forget once it is disarmed.
    fn note_arming(&mut self, inb: &Inbound, was_armed: bool, ctx: &LinkCtx) {
        let armed = ctx.vehicle.commander().armed();
        if !armed {
            self.armed_by = None;
        } else if !was_armed {
            self.armed_by = Some(PeerId::of(inb));
        }
    }

    /// Whether the sender of `inb` may force-disarm now: always on the ground; in flight only
    /// the peer that armed the vehicle, or a signed link.
    fn may_force_disarm(&self, inb: &Inbound, ctx: &LinkCtx) -> bool {
        let c = ctx.vehicle.commander();
        !c.armed() || c.landed() || ctx.link_is_signed || self.armed_by == Some(PeerId::of(inb))
    }

    /// The MAV_RESULT of executing `c` (sent by `inb`'s peer) now.
    fn execute(&mut self, inb: &Inbound, c: &Command, ctx: &mut LinkCtx) -> MavResult {
        use MavResult::{
            MAV_RESULT_ACCEPTED as ACCEPTED, MAV_RESULT_DENIED as DENIED,
            MAV_RESULT_UNSUPPORTED as UNSUPPORTED,
        };
        let p = &c.params;
        let req = match c.command {
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => {
                let force = p[1] == FORCE_MAGIC;
                match p[0] {
                    // PX4: arm(reason, from_external || !forced): a force arm over MAVLink
                    // still runs the pre-arm checks.
                    1.0 => Request::Arm { force: false },
                    0.0 if force && !self.may_force_disarm(inb, ctx) => {
                        self.warn(FORCE_DISARM_DENIED_TEXT);
                        return DENIED;
                    }
                    0.0 => Request::Disarm { force },
                    _ => return DENIED,
                }
            }
            MavCmd::MAV_CMD_NAV_TAKEOFF => match self.takeoff(p[6], ctx) {
                Ok(req) => req,
                Err(r) => return r,
            },
            MavCmd::MAV_CMD_NAV_LAND => Request::Land,
            MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH => Request::ReturnToLaunch,
            MavCmd::MAV_CMD_DO_SET_MODE => match commands_nav::do_set_mode(p) {
                Ok(req) => req,
                Err(r) => return r,
            },
            MavCmd::MAV_CMD_DO_REPOSITION => return self.reposition(c, ctx),
            MavCmd::MAV_CMD_DO_CHANGE_SPEED => match commands_nav::change_speed(p) {
                Ok(Some(req)) => req,
                Ok(None) => return ACCEPTED,
                Err(r) => return r,
            },
            MavCmd::MAV_CMD_DO_SET_HOME => return self.set_home(c, ctx),
            MavCmd::MAV_CMD_DO_SET_ROI_LOCATION | MavCmd::MAV_CMD_DO_SET_ROI_NONE => {
                match self.roi(c, ctx) {
                    Ok(req) => req,
                    Err(r) => return r,
                }
            }
            MavCmd::MAV_CMD_REQUEST_MESSAGE => return self.request_message(p, ctx),
            MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => {
                return if p[0] == 1.0 { ACCEPTED } else { DENIED };
            }
            // QGroundControl asks at connect; PX4 answers PROTOCOL_VERSION (MAVLink 2).
            MavCmd::MAV_CMD_REQUEST_PROTOCOL_VERSION => return ACCEPTED,
            MavCmd::MAV_CMD_REQUEST_FLIGHT_INFORMATION => return ACCEPTED,
            MavCmd::MAV_CMD_GET_HOME_POSITION => return commands_sys::home_available(ctx),
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL => return self.set_message_interval(inb, p, ctx),
            MavCmd::MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN => return self.reboot_shutdown(p, ctx),
            MavCmd::MAV_CMD_DO_ORBIT => return self.orbit(inb, c, ctx),
            MavCmd::MAV_CMD_PREFLIGHT_CALIBRATION => {
                return self.preflight_calibration(inb, p, ctx)
            }
            MavCmd::MAV_CMD_INJECT_FAILURE => return self.inject_failure(c, ctx),
            MavCmd::MAV_CMD_DO_FLIGHTTERMINATION => return self.flight_termination(c, ctx),
            MavCmd::MAV_CMD_PREFLIGHT_STORAGE => return self.preflight_storage(p, ctx),
            MavCmd::MAV_CMD_MISSION_START | MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT => {
                let (r, refusal) = self.mission.command(c.command, p, ctx);
                if let Some(x) = refusal {
                    self.refused(x);
                }
                return r;
            }
            _ => return UNSUPPORTED,
        };
        self.request_result(req, ctx)
    }

    /// NAV_TAKEOFF with p7 = altitude AMSL, m (NaN: MIS_TAKEOFF_ALT).
    fn takeoff(&mut self, p7: f32, ctx: &LinkCtx) -> Result<Request, MavResult> {
        // As PX4: an altitude below home + MIS_TAKEOFF_ALT (e.g. the "p7 = 10" of
        // ArduPilot-style scripts, which is below the AMSL home) climbs to the minimum.
        let min_alt = ctx.vehicle.params().mis_takeoff_alt_m();
        let alt = if p7.is_nan() {
            None
        } else if p7.is_finite() {
            let a = f64::from(p7) - ctx.home_amsl_m();
            if a > MAX_TAKEOFF_ABOVE_HOME_M {
                return Err(MavResult::MAV_RESULT_DENIED);
            }
            if a < min_alt {
                self.warn("Using minimum takeoff altitude");
                None
            } else {
                Some(a)
            }
        } else {
            return Err(MavResult::MAV_RESULT_DENIED);
        };
        Ok(Request::Takeoff {
            altitude_above_home_m: alt,
        })
    }
}
