//! The MAVLink mission protocol (<https://mavlink.io/en/services/mission.html>) for one vehicle.
//!
//! - **Upload** (mission_type 0): MISSION_COUNT -> the vehicle requests every item with
//!   MISSION_REQUEST_INT (never the deprecated MISSION_REQUEST) -> MISSION_ITEM_INT (a
//!   MISSION_ITEM answer is accepted too) -> MISSION_ACK. Each item is converted to the local
//!   frame and validated by `firmware::mission` as it arrives; the first bad item ends the
//!   upload with its MAV_MISSION_* code and a STATUSTEXT. The new mission replaces the old one
//!   only after the last item and the whole-mission checks (DO_JUMP targets) passed: a refused,
//!   cancelled (MISSION_ACK OPERATION_CANCELLED from the client) or timed-out upload leaves the
//!   previous mission as it was. COUNT 0 clears. The opaque_id of the ACK (and MISSION_CURRENT's
//!   mission_id) is a CRC-32 of the items, as PX4.
//! - **Retries**: a request not answered within [`RETRY_S`] (simulated time, as PX4 SITL's
//!   lockstep clock) is sent again, at most [`MAX_RETRIES`] times; then the upload is given up
//!   (MISSION_ACK OPERATION_CANCELLED + STATUSTEXT). A repeated COUNT from the uploader restarts
//!   the upload; an item that arrives again after the final ACK gets the ACK again (the client
//!   lost it).
//! - **Per peer**: a transfer's partner is (endpoint, UDP address, sysid, compid); a stranger
//!   reusing the uploader's sysid/compid from another address is another client. Another
//!   client's COUNT during an upload is answered MAV_MISSION_DENIED and does not disturb it; its
//!   items and ACKs are ignored by the upload. A repeated COUNT from the partner restarts its
//!   upload but spends the same retry budget as an unanswered request (only an item refills it),
//!   so a partner that repeats COUNT and never sends an item loses the upload after at most
//!   [`MAX_RETRIES`] + 1 COUNTs or retries; such a stalled partner (same endpoint and address)
//!   then has its next COUNTs DENIED for [`STALL_PENALTY_S`], which leaves the lock to a waiting
//!   client. Downloads are served from the stored mission during anyone's upload.
//! - **Download**: MISSION_REQUEST_LIST -> MISSION_COUNT -> MISSION_REQUEST_INT (or
//!   MISSION_REQUEST: then MISSION_ITEM in degrees) -> items exactly as uploaded -> the client's
//!   MISSION_ACK. Items are served statelessly by seq; a seq beyond the list is answered
//!   MAV_MISSION_INVALID_SEQUENCE.
//! - **Fence (1) and rally (2)**: uploads, clears and validation in [`fence`] (rally items in
//!   [`rally`]); downloads as the mission's, from [`MissionLink::list`]. Other mission types:
//!   UNSUPPORTED.
//! - MISSION_CLEAR_ALL (type 0 or 255), MISSION_SET_CURRENT, MAV_CMD_DO_SET_MISSION_CURRENT (224:
//!   p1 seq, p2 1 resets jump counters) and MAV_CMD_MISSION_START (300: p1 first item, NaN or < 0
//!   keeps the current one; p2 ignored) -> AUTO.MISSION.
//! - **Progress**: MISSION_CURRENT (seq, total, mission_state, mission_mode, mission_id) is
//!   streamed (telemetry id 42, 1 s) and sent at once when the current item changes;
//!   MISSION_ITEM_REACHED when an item is done.
//!
//! Coordinates: see [`convert`]. Submodules: [`convert`] (items), [`upload`], [`download`],
//! [`commands`] (MISSION_START, DO_SET_MISSION_CURRENT), [`fence`] and [`rally`]; this module holds the transfer state,
//! dispatch, progress and timeouts; `upload`, `download` and `commands` add `impl MissionLink`
//! blocks and this module uses none of their items (no cycle). May use wire, context, px4, geo
//! and `firmware`.

// MISSION_ITEM, MISSION_REQUEST and MISSION_SET_CURRENT are deprecated in MAVLink, but older
// ground stations (and pymavlink's waypoint loader) still send them; PX4 answers them.
#![allow(deprecated)]

pub mod commands;
pub mod convert;
pub mod download;
pub mod fence;
pub mod rally;
pub mod upload;

use crate::mavlink::context::LinkCtx;
use crate::mavlink::px4;
use crate::mavlink::wire::{self, Dest, Inbound, Outbound};
use crate::physics::core::CoreVehicle;
use ::mavlink::dialects::common::{
    MavMessage, MavMissionResult, MavMissionType, MavSeverity, CAMERA_TRIGGER_DATA,
    MISSION_ACK_DATA, MISSION_CURRENT_DATA, MISSION_ITEM_REACHED_DATA, MISSION_REQUEST_DATA,
    MISSION_REQUEST_INT_DATA,
};
use convert::{item_crc, RawItem};
use firmware::commander::FlightMode;
use firmware::mission::{ItemError, MissionEvent, MissionPlan};
use num_traits::FromPrimitive;
use std::net::SocketAddr;

/// An unanswered item request is repeated after this long, s (simulated time).
pub const RETRY_S: f64 = 0.5;
/// Repeats of one request before the upload is given up.
pub const MAX_RETRIES: u32 = 5;
/// A partner whose upload expired without a single item may not start another for this long, s.
pub const STALL_PENALTY_S: f64 = 5.0;
/// A download whose client is silent this long is forgotten, s.
pub const DOWNLOAD_TIMEOUT_S: f64 = 5.0;

/// Most float clients remembered (the oldest is forgotten).
pub const FLOAT_CLIENTS: usize = 8;

/// MAV_MISSION_TYPE numbers.
const TYPE_MISSION: u8 = MavMissionType::MAV_MISSION_TYPE_MISSION as u8;
const TYPE_FENCE: u8 = MavMissionType::MAV_MISSION_TYPE_FENCE as u8;
const TYPE_RALLY: u8 = MavMissionType::MAV_MISSION_TYPE_RALLY as u8;
const TYPE_ALL: u8 = MavMissionType::MAV_MISSION_TYPE_ALL as u8;

/// MISSION_CURRENT mission_mode: 1 in Mission mode, 2 suspended (another mode).
const MISSION_MODE_ACTIVE: u8 = 1;
const MISSION_MODE_SUSPENDED: u8 = 2;

/// Who a transfer is with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Partner {
    endpoint: usize,
    peer: SocketAddr,
    sysid: u8,
    compid: u8,
}

impl Partner {
    fn of(inb: &Inbound) -> Self {
        Self {
            endpoint: inb.endpoint,
            peer: inb.peer,
            sysid: inb.sender_system(),
            compid: inb.header.component_id,
        }
    }
    /// Same client: same endpoint, UDP address, sysid and compid.
    fn same_client(&self, other: &Partner) -> bool {
        self == other
    }
    /// Same sender address (any sysid/compid).
    fn same_address(&self, other: &Partner) -> bool {
        self.endpoint == other.endpoint && self.peer == other.peer
    }
    fn dest(&self) -> Dest {
        Dest::Peer(self.endpoint, self.peer)
    }
}

/// An upload in progress: items received so far and the plan they build.
struct Upload {
    partner: Partner,
    count: u16,
    next: u16,
    items: Vec<RawItem>,
    plan: Box<MissionPlan>,
    last_sent_s: f64,
    retries: u32,
    /// No item has arrived since the first COUNT.
    stalled: bool,
    /// Items are requested with MISSION_REQUEST_INT (false: MISSION_REQUEST, a float client).
    int: bool,
}

/// A finished upload, remembered to answer a repeated last item with the same ACK.
#[derive(Clone, Copy, Debug)]
struct LastUpload {
    partner: Partner,
    count: u16,
    opaque_id: u32,
}

/// Mission protocol state of one vehicle (the mission itself lives in `firmware::vehicle`).
#[derive(Default)]
pub struct MissionLink {
    stored: Vec<RawItem>,
    upload: Option<Upload>,
    last_upload: Option<LastUpload>,
    download: Option<(Partner, f64)>,
    /// Sender of an upload that expired without an item, and when (s since boot).
    stalled: Option<(Partner, f64)>,
    /// Clients whose last uploaded item was a MISSION_ITEM (float), newest last, at most
    /// [`FLOAT_CLIENTS`]: their next uploads are requested with MISSION_REQUEST.
    float_clients: Vec<Partner>,
    /// Fence and rally transfers and their stored items ([`fence`]).
    pub geo: fence::GeoLink,
    /// Uploads accepted.
    pub uploads_accepted: u64,
    /// Uploads refused, cancelled or timed out.
    pub uploads_failed: u64,
}

fn mav_type(t: u8) -> MavMissionType {
    MavMissionType::from_u8(t).unwrap_or(MavMissionType::MAV_MISSION_TYPE_MISSION)
}

/// MISSION_CURRENT for the vehicle's mission (PX4: total UINT16_MAX without a mission).
pub fn mission_current(v: &CoreVehicle) -> MavMessage {
    let m = v.mission();
    MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
        seq: m.current_seq(),
        total: if m.is_empty() {
            u16::MAX
        } else {
            m.len() as u16
        },
        mission_state: px4::mav_mission_state(m.state()),
        mission_mode: if v.commander().mode() == FlightMode::Mission {
            MISSION_MODE_ACTIVE
        } else {
            MISSION_MODE_SUSPENDED
        },
        mission_id: m.opaque_id(),
        fence_id: v.geofence().opaque_id(),
        rally_points_id: v.rally().opaque_id(),
    })
}

fn send(out: &mut Vec<Outbound>, dest: Dest, msg: MavMessage) {
    out.push(Outbound::msg(dest, msg));
}

fn text(out: &mut Vec<Outbound>, severity: MavSeverity, text: &str) {
    out.push(wire::statustext(severity, text));
}

fn warn(out: &mut Vec<Outbound>, t: &str) {
    text(out, MavSeverity::MAV_SEVERITY_WARNING, t);
}

/// MISSION_ACK `result` to `to`.
fn ack(
    out: &mut Vec<Outbound>,
    to: &Partner,
    mission_type: u8,
    result: MavMissionResult,
    opaque_id: u32,
) {
    send(
        out,
        to.dest(),
        MavMessage::MISSION_ACK(MISSION_ACK_DATA {
            target_system: to.sysid,
            target_component: to.compid,
            mavtype: result,
            mission_type: mav_type(mission_type),
            opaque_id,
        }),
    );
}

/// MISSION_ACK with the MAV_MISSION_RESULT of `e`.
fn ack_error(out: &mut Vec<Outbound>, to: &Partner, mission_type: u8, e: ItemError) {
    ack(out, to, mission_type, px4::mav_mission_result(e), 0);
}

/// MISSION_ACK ACCEPTED.
fn ack_accepted(out: &mut Vec<Outbound>, to: &Partner, mission_type: u8, opaque_id: u32) {
    let accepted = MavMissionResult::MAV_MISSION_ACCEPTED;
    ack(out, to, mission_type, accepted, opaque_id);
}

/// Ask `to` for item `seq` of a mission upload: MISSION_REQUEST_INT (`int`) or MISSION_REQUEST.
/// MISSION_REQUEST_INT (`int`) or MISSION_REQUEST for item `seq` of list `mission_type` (MAVLink
/// MAV_MISSION_TYPE: 0 mission, 1 fence, 2 rally; an unknown value asks for the mission) to
/// `to`: the one item request of every upload.
fn request(out: &mut Vec<Outbound>, to: &Partner, mission_type: u8, seq: u16, int: bool) {
    let mission_type =
        MavMissionType::from_u8(mission_type).unwrap_or(MavMissionType::MAV_MISSION_TYPE_MISSION);
    let (target_system, target_component) = (to.sysid, to.compid);
    let msg = if int {
        MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq,
            target_system,
            target_component,
            mission_type,
        })
    } else {
        MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
            seq,
            target_system,
            target_component,
            mission_type,
        })
    };
    send(out, to.dest(), msg);
}

impl MissionLink {
    /// No mission.
    pub fn new() -> Self {
        Self::default()
    }

    /// The stored items, as uploaded.
    pub fn stored(&self) -> &[RawItem] {
        &self.stored
    }

    /// An upload is in progress.
    pub fn uploading(&self) -> bool {
        self.upload.is_some()
    }

    fn opaque_id(&self) -> u32 {
        let crc = self.stored.iter().fold(0, item_crc);
        if crc == 0 && !self.stored.is_empty() {
            1
        } else {
            crc
        }
    }

    /// Handle a mission-protocol message (the bridge passes MISSION_* messages here). Returns
    /// false for messages that are not part of the protocol.
    pub fn handle(
        &mut self,
        inb: &Inbound,
        msg: &MavMessage,
        ctx: &mut LinkCtx,
        out: &mut Vec<Outbound>,
    ) -> bool {
        let from = Partner::of(inb);
        let now_s = ctx.now_s;
        if self.geo_handle(&from, msg, ctx, out) {
            return true;
        }
        match msg {
            MavMessage::MISSION_REQUEST_LIST(r) => {
                self.request_list(now_s, &from, r.mission_type as u8, out)
            }
            MavMessage::MISSION_REQUEST_INT(r) => {
                self.serve(now_s, &from, r.seq, r.mission_type as u8, true, out)
            }
            MavMessage::MISSION_REQUEST(r) => {
                self.serve(now_s, &from, r.seq, r.mission_type as u8, false, out)
            }
            MavMessage::MISSION_ACK(a) => self.client_ack(&from, a, out),
            MavMessage::MISSION_COUNT(c) => {
                self.count(&from, c.count, c.mission_type as u8, ctx, out)
            }
            MavMessage::MISSION_ITEM_INT(i) => {
                self.note_float(&from, false);
                let (raw, xy) = RawItem::from_item_int(i);
                self.item(&from, (i.seq, i.mission_type as u8), (raw, xy), ctx, out);
            }
            MavMessage::MISSION_ITEM(i) => {
                self.note_float(&from, true);
                let (raw, xy) = RawItem::from_item(i);
                self.item(&from, (i.seq, i.mission_type as u8), (raw, xy), ctx, out);
            }
            MavMessage::MISSION_CLEAR_ALL(c) => {
                self.clear_all(&from, c.mission_type as u8, ctx.vehicle, out)
            }
            MavMessage::MISSION_SET_CURRENT(s) => {
                if ctx.vehicle.mission_mut().set_current(s.seq, false).is_err() {
                    warn(out, "Mission set current: item not in list");
                }
                send(out, Dest::All, mission_current(ctx.vehicle));
            }
            _ => return false,
        }
        true
    }

    fn clear_all(
        &mut self,
        from: &Partner,
        mission_type: u8,
        v: &mut CoreVehicle,
        out: &mut Vec<Outbound>,
    ) {
        if mission_type == TYPE_MISSION || mission_type == TYPE_ALL {
            if self.upload.is_some() {
                warn(out, "Mission clear refused: upload active");
                ack_error(out, from, mission_type, ItemError::Error);
                return;
            }
            self.stored.clear();
            self.last_upload = None;
            self.download = None;
            v.mission_mut().clear();
        }
        if mission_type == TYPE_ALL
            && !(self.geo_clear(TYPE_FENCE, v) & self.geo_clear(TYPE_RALLY, v))
        {
            warn(out, "Clear refused: fence/rally upload active");
            ack_error(out, from, mission_type, ItemError::Error);
            return;
        }
        if matches!(
            mission_type,
            TYPE_MISSION | TYPE_FENCE | TYPE_RALLY | TYPE_ALL
        ) {
            ack_accepted(out, from, mission_type, 0);
        } else {
            ack_error(out, from, mission_type, ItemError::Unsupported);
        }
    }

    /// Once per tick after the vehicle stepped, at `now_s` (s since boot): progress messages and
    /// transfer timeouts.
    pub fn tick(&mut self, now_s: f64, v: &mut CoreVehicle, out: &mut Vec<Outbound>) {
        let mut send_current = false;
        while let Some(e) = v.mission_mut().pop_event() {
            match e {
                MissionEvent::Current(_) => send_current = true,
                MissionEvent::Reached(seq) => {
                    send(
                        out,
                        Dest::All,
                        MavMessage::MISSION_ITEM_REACHED(MISSION_ITEM_REACHED_DATA { seq }),
                    );
                }
                MissionEvent::Finished => {
                    send_current = true;
                    text(out, MavSeverity::MAV_SEVERITY_INFO, "Mission finished");
                }
                MissionEvent::CameraTrigger(seq) => send(
                    out,
                    Dest::All,
                    MavMessage::CAMERA_TRIGGER(CAMERA_TRIGGER_DATA {
                        time_usec: (now_s.max(0.0) * 1e6) as u64,
                        seq,
                    }),
                ),
            }
        }
        if send_current {
            send(out, Dest::All, mission_current(v));
        }
        self.upload_timeouts(now_s, out);
        self.geo_tick(now_s, out);
        if self
            .download
            .is_some_and(|(_, t)| now_s - t > DOWNLOAD_TIMEOUT_S)
        {
            self.download = None;
        }
    }
}
