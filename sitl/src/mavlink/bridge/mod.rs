//! The bridge: what inbound MAVLink messages mean for the vehicle, and the replies they get.
//!
//! It is the only place that maps MAVLink to firmware requests (wire units, frames, NaN
//! semantics). The bridge does no I/O: [`Bridge::handle`] takes one [`Inbound`] and queues
//! [`Outbound`]s in [`Bridge::out`]; the real-time loop moves them to the transport.
//!
//! - dispatch (this module): which message goes where; HEARTBEAT, TIMESYNC, PING,
//!   REQUEST_DATA_STREAM (ignored, as PX4: rates change only with SET_MESSAGE_INTERVAL; SERIAL_CONTROL
//!   gets no answer, as PX4 without a shell); telemetry and STATUSTEXT queuing;
//! - per-link, per-peer state: one telemetry [`Scheduler`] per link (endpoint), changed only by
//!   that link's peers and sent only to that link's peers; commands remembered per peer
//!   ([`PeerId`]: endpoint, UDP address, sysid, compid), and who armed the vehicle (the only
//!   peer besides a signed link that may force-disarm in flight, see [`commands`]);
//! - [`commands`]: COMMAND_LONG / COMMAND_INT and SET_MODE, their COMMAND_ACK; navigation
//!   commands in [`commands_nav`], system commands and ACK codes in [`commands_sys`]
//!   (docs/commands.md);
//! - [`setpoints`]: SET_POSITION_TARGET_*, SET_ATTITUDE_TARGET, MANUAL_CONTROL;
//! - [`params`]: the parameter protocol, over the firmware's table and the SITL's own
//!   ([`sim_params`]: SIM_*, SYS_FAILURE_EN); the list starts with `_HASH_CHECK`;
//! - [`failure`]: MAV_CMD_INJECT_FAILURE and DO_FLIGHTTERMINATION; the injected signal failures
//!   drop inbound messages here, before dispatch.
//! - [`link`]: RC_CHANNELS_OVERRIDE as RC input, RC_CHANNELS, FLIGHT_INFORMATION;
//! - [`storage`]: MAV_CMD_PREFLIGHT_STORAGE (load, save, reset the stored parameters);
//! - FILE_TRANSFER_PROTOCOL -> the FTP server ([`crate::mavlink::ftp`]), LOG_* -> the log
//!   handler ([`crate::mavlink::logs`]), both rooted at the data dir ([`Bridge::set_data_dir`]).
//!
//! The submodules add `impl Bridge` blocks and use this module's state; this module uses none of
//! their items (no cycle). May use the rest of the MAVLink wing below it (wire, context, telemetry, mission, px4, geo),
//! [`crate::physics`] through the context, and `firmware`.

// SET_MODE, PING and REQUEST_DATA_STREAM are deprecated in MAVLink but QGroundControl, MAVSDK and
// MAVProxy still send them.
#![allow(deprecated)]

pub mod calibration;
pub mod commands;
pub mod commands_nav;
pub mod commands_sys;
pub mod failure;
pub mod follow;
pub mod link;
pub mod orbit;
pub mod params;
pub mod setpoints;
pub mod sim_params;
pub mod storage;

use crate::mavlink::context::LinkCtx;
use crate::mavlink::context::Snapshot;
use crate::mavlink::ftp::FtpServer;
use crate::mavlink::geo::GeoOrigin;
use crate::mavlink::logs::LogHandler;
use crate::mavlink::mission::MissionLink;
use crate::mavlink::px4;
use crate::mavlink::telemetry::{self, Scheduler};
use crate::mavlink::wire::{self, Dest, InMsg, Inbound, Outbound};
use ::mavlink::dialects::common::{
    MavAutopilot, MavMessage, MavResult, MavSeverity, MavType, PING_DATA, TIMESYNC_DATA,
};
use firmware::commander::Severity;
use std::collections::HashMap;
use std::net::SocketAddr;
use std::path::Path;

/// Links (endpoints) a bridge schedules telemetry for by default: GCS (0) and API (1), as
/// `realtime::run` binds them.
pub const DEFAULT_LINKS: usize = 2;

/// One peer as the bridge tells peers apart: the endpoint and UDP address it sends from, and the
/// MAVLink system and component ids in its frames. Two clients that share sysid/compid but not
/// the address are different peers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PeerId {
    /// Endpoint index (0 GCS, 1 API).
    pub endpoint: usize,
    /// UDP address.
    pub addr: SocketAddr,
    /// MAVLink system id.
    pub sysid: u8,
    /// MAVLink component id.
    pub compid: u8,
}

impl PeerId {
    /// The sender of `inb`.
    pub fn of(inb: &Inbound) -> Self {
        Self {
            endpoint: inb.endpoint,
            addr: inb.peer,
            sysid: inb.sender_system(),
            compid: inb.header.component_id,
        }
    }
}

/// When a command was executed (s since boot) and what it was answered (see [`commands`]).
#[derive(Clone, Copy, Debug)]
struct CommandExecution {
    at_s: f64,
    result: MavResult,
}

/// Bridge state of one vehicle.
pub struct Bridge {
    /// Our system id.
    pub system_id: u8,
    /// Geodetic origin of the local frame (local NED (0, 0, 0)).
    pub origin: GeoOrigin,
    /// Telemetry rates, one schedule per link (index = endpoint).
    pub schedulers: Vec<Scheduler>,
    /// The peer whose ARM_DISARM armed the vehicle (cleared once disarmed).
    pub armed_by: Option<PeerId>,
    /// Last GCS heartbeat time, s since boot.
    pub gcs_heartbeat_s: Option<f64>,
    /// Setpoints ignored because a used field was not finite or the frame unsupported.
    pub setpoints_ignored: u64,
    /// Commands executed recently (for retransmissions), see [`commands`].
    executed: HashMap<(PeerId, u16), CommandExecution>,
    /// The mission protocol.
    pub mission: MissionLink,
    /// PARAM_REQUEST_LIST streams in progress (see [`params`]).
    pub param_streams: params::ParamStreams,
    /// The SITL's own parameters (wind, payload, external wrench, SYS_FAILURE_EN).
    pub sim_params: sim_params::SimParams,
    /// Failures injected with MAV_CMD_INJECT_FAILURE (see [`failure`]).
    pub failures: failure::InjectedFailures,
    /// MAVLink FTP (disabled until [`Bridge::set_data_dir`]).
    pub ftp: FtpServer,
    /// Log download (no logs until [`Bridge::set_data_dir`]).
    pub logs: LogHandler,
    /// Id of the last chunked STATUSTEXT (1..=65535, see [`Bridge::event`]).
    pub statustext_id: u16,
    /// Last RC input (RC_CHANNELS_OVERRIDE), see [`link`].
    pub rc: link::RcInput,
    /// Arming and takeoff times (FLIGHT_INFORMATION), see [`link`].
    pub flight: link::FlightClock,
    /// The data directory's parameter file, for MAV_CMD_PREFLIGHT_STORAGE (`None`: no storage,
    /// the command is refused), see [`storage`].
    pub param_store: Option<crate::storage::params::ParamStore>,
    /// A reboot or shutdown accepted this tick, for the real-time vehicle (see [`commands_sys`]).
    pub power_request: Option<commands_sys::PowerRequest>,
    /// The vehicle's data directory (`docs/storage.md`: `params`, `log/`, `tlog/`), for the
    /// protocols that serve files (log download, FTP); `None` without one (tests, fuzzing).
    pub data_dir: Option<crate::storage::DataDir>,
    /// A PREFLIGHT_STORAGE save or reset asked for the parameters to be written now; the loop
    /// hands them to its saver thread and clears this.
    pub save_requested: bool,
    /// Messages to send.
    pub out: Vec<Outbound>,
    /// DO_ORBIT answered IN_PROGRESS, waiting for its final ACK ([`orbit`]).
    orbit_ack: Option<orbit::PendingAck>,
    /// PREFLIGHT_CALIBRATION in progress ([`calibration`]).
    calibration: Option<calibration::CalRun>,
}

/// The schedulers of `links` endpoints of vehicle `system_id` at PX4's defaults: link 0 (GCS) "Normal",
/// the others "Onboard", phased by system id ([`telemetry::stream_phase`]).
fn default_schedulers(system_id: u8, links: usize) -> Vec<Scheduler> {
    let phase = telemetry::stream_phase(system_id);
    (0..links)
        .map(|l| Scheduler::with_phase(telemetry::LinkMode::of_endpoint(l), phase))
        .collect()
}

impl Bridge {
    /// A bridge for `system_id` with local origin `origin`, scheduling [`DEFAULT_LINKS`] links.
    pub fn new(system_id: u8, origin: GeoOrigin) -> Self {
        Self::with_links(system_id, origin, DEFAULT_LINKS)
    }

    /// A bridge that schedules telemetry for `links` endpoints (0..links): link 0 (GCS) with PX4's
    /// "Normal" stream set, the others "Onboard" ([`telemetry::sets`]).
    pub fn with_links(system_id: u8, origin: GeoOrigin, links: usize) -> Self {
        Self {
            system_id,
            origin,
            schedulers: default_schedulers(system_id, links),
            armed_by: None,
            gcs_heartbeat_s: None,
            setpoints_ignored: 0,
            executed: HashMap::new(),
            mission: MissionLink::new(),
            param_streams: params::ParamStreams::default(),
            sim_params: sim_params::SimParams::default(),
            failures: failure::InjectedFailures::default(),
            ftp: FtpServer::disabled(),
            logs: LogHandler::default(),
            param_store: None,
            power_request: None,
            data_dir: None,
            save_requested: false,
            statustext_id: 0,
            rc: link::RcInput::default(),
            flight: link::FlightClock::default(),
            out: Vec::new(),
            orbit_ack: None,
            calibration: None,
        }
    }

    /// Serve the vehicle's data dir `dir` (created if missing): FTP rooted there, logs from its
    /// `log/`.
    pub fn set_data_dir(&mut self, dir: &Path) {
        self.ftp = FtpServer::rooted(dir);
        let root = self.ftp.root().unwrap_or(dir);
        self.logs = LogHandler::new(Some(root.join("log")));
    }

    fn send(&mut self, dest: Dest, msg: MavMessage) {
        self.out.push(Outbound::msg(dest, msg));
    }

    fn statustext(&mut self, severity: MavSeverity, text: &str) {
        self.out.push(wire::statustext(severity, text));
    }

    fn warn(&mut self, text: &str) {
        self.statustext(MavSeverity::MAV_SEVERITY_WARNING, text);
    }

    /// Handle one inbound message in `ctx`; replies are queued in [`Bridge::out`].
    pub fn handle(&mut self, inb: &Inbound, ctx: &mut LinkCtx<'_>) {
        if !self.failures.admits(inb) {
            self.failures.dropped += 1;
            return;
        }
        let msg = match &inb.msg {
            InMsg::Msg(m) => m,
            InMsg::UnknownCommand {
                command,
                target_component,
                ..
            } => {
                if self.command_for_us(inb, *command, *target_component) {
                    self.ack(inb, *command, MavResult::MAV_RESULT_UNSUPPORTED);
                }
                return;
            }
            InMsg::UndecodedMissionItem { item, .. } => {
                self.mission.undecoded_item(inb, item, &mut self.out);
                return;
            }
        };
        let now_s = ctx.now_s;
        match msg {
            // Ground stations and APIs (not other autopilots) keep the data link alive.
            MavMessage::HEARTBEAT(h)
                if h.autopilot == MavAutopilot::MAV_AUTOPILOT_INVALID
                    || h.mavtype == MavType::MAV_TYPE_GCS =>
            {
                self.gcs_heartbeat_s = Some(now_s);
            }
            MavMessage::COMMAND_LONG(c) => self.command_long(inb, c, ctx),
            MavMessage::COMMAND_INT(c) => self.command_int(inb, c, ctx),
            MavMessage::SET_MODE(m) => self.set_mode(m, ctx),
            // As PX4 (tune_control): played, no reply. SITL has no buzzer.
            MavMessage::PLAY_TUNE(_) | MavMessage::PLAY_TUNE_V2(_) => {}
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(s) => self.position_target_local(s, ctx),
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(s) => self.position_target_global(s, ctx),
            MavMessage::SET_ATTITUDE_TARGET(s) => self.attitude_target(s, ctx),
            MavMessage::MANUAL_CONTROL(m) if Self::joystick_allowed(ctx) => {
                self.manual_control(m, ctx)
            }
            MavMessage::FOLLOW_TARGET(f) => self.follow_target(f, ctx),
            MavMessage::PARAM_REQUEST_LIST(_) => self.param_request_list(inb, ctx),
            MavMessage::PARAM_REQUEST_READ(r) => self.param_request_read(inb, r, ctx),
            MavMessage::PARAM_SET(p) => self.param_set(inb, p, ctx),
            MavMessage::FILE_TRANSFER_PROTOCOL(f) => self.ftp.handle(inb, f, &mut self.out),
            MavMessage::LOG_REQUEST_LIST(_)
            | MavMessage::LOG_REQUEST_DATA(_)
            | MavMessage::LOG_REQUEST_END(_)
            | MavMessage::LOG_ERASE(_) => self.logs.handle(inb, msg),
            MavMessage::TIMESYNC(t) if t.tc1 == 0 => {
                let reply = TIMESYNC_DATA {
                    tc1: (now_s * 1e9) as i64,
                    ts1: t.ts1,
                    target_system: inb.sender_system(),
                    target_component: inb.header.component_id,
                };
                self.send(inb.reply_dest(), MavMessage::TIMESYNC(reply));
            }
            MavMessage::PING(p) if p.target_system == 0 => {
                let reply = PING_DATA {
                    time_usec: p.time_usec,
                    seq: p.seq,
                    target_system: inb.sender_system(),
                    target_component: inb.header.component_id,
                };
                self.send(inb.reply_dest(), MavMessage::PING(reply));
            }
            // PX4 ignores REQUEST_DATA_STREAM: one client's request must not change the rates
            // another client chose (MAVProxy sends it at connect).
            MavMessage::REQUEST_DATA_STREAM(_) => {}
            MavMessage::RC_CHANNELS_OVERRIDE(m) => self.rc_override(m, ctx),
            MavMessage::MISSION_REQUEST_LIST(_)
            | MavMessage::MISSION_COUNT(_)
            | MavMessage::MISSION_ITEM(_)
            | MavMessage::MISSION_ITEM_INT(_)
            | MavMessage::MISSION_REQUEST(_)
            | MavMessage::MISSION_REQUEST_INT(_)
            | MavMessage::MISSION_ACK(_)
            | MavMessage::MISSION_CLEAR_ALL(_)
            | MavMessage::MISSION_SET_CURRENT(_) => {
                self.mission.handle(inb, msg, ctx, &mut self.out);
            }
            _ => {}
        }
    }

    /// The telemetry schedule of link `endpoint` (`None`: no such link).
    pub fn scheduler(&self, endpoint: usize) -> Option<&Scheduler> {
        self.schedulers.get(endpoint)
    }

    /// Queue the telemetry due at `snap.now_s` (each link's to that link's peers only), the
    /// parameter-list values due, and the FTP and log-download packets due (in the room the
    /// parameter streams left).
    pub fn telemetry(&mut self, snap: &Snapshot) {
        let c = snap.vehicle.commander();
        self.flight.update(c.armed(), c.landed());
        let queued = self.out.len();
        self.param_stream_tick(snap.vehicle.params(), snap.now_s);
        let used = self.out.len().saturating_sub(queued);
        let mut room = self.param_streams.room.saturating_sub(used);
        self.ftp.tick(&mut room, &mut self.out);
        self.logs.tick(&mut room, &mut self.out);
        self.orbit_tick(snap);
        let mut due = Vec::new();
        let mut msgs = Vec::new();
        for link in 0..self.schedulers.len() {
            due.clear();
            if let Some(schedule) = self.schedulers.get_mut(link) {
                schedule.due(snap.now_s, &mut due);
            }
            for id in &due {
                self.link_messages(*id, snap, &mut msgs);
                for m in msgs.drain(..) {
                    self.send(Dest::Endpoint(link), m);
                }
            }
        }
    }

    /// Mission progress (MISSION_CURRENT, MISSION_ITEM_REACHED) and mission-transfer timeouts;
    /// once per tick after the vehicle stepped, at `now_s` (s since boot).
    pub fn mission_tick(&mut self, now_s: f64, v: &mut crate::physics::core::CoreVehicle) {
        self.mission.tick(now_s, v, &mut self.out);
        self.calibration_tick(now_s, v);
    }

    /// Queue a STATUSTEXT for a commander event, at PX4's severity; a text longer than 50 bytes
    /// goes out in chunks sharing a non-zero id ([`wire::statustext_chunks`]).
    pub fn event(&mut self, severity: Severity, text: &str) {
        self.statustext_id = self.statustext_id.wrapping_add(1).max(1);
        let chunks = wire::statustext_chunks(px4::mav_severity(severity), text, self.statustext_id);
        self.out.extend(chunks);
    }
}

#[cfg(test)]
mod tests;
