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
//!   lost it). A second client's COUNT during an upload is answered MAV_MISSION_ERROR (busy).
//! - **Download**: MISSION_REQUEST_LIST -> MISSION_COUNT -> MISSION_REQUEST_INT (or
//!   MISSION_REQUEST: then MISSION_ITEM in degrees) -> items exactly as uploaded -> the client's
//!   MISSION_ACK. Items are served statelessly by seq; a seq beyond the list is answered
//!   MAV_MISSION_INVALID_SEQUENCE.
//! - **Fence (1) and rally (2)** are not implemented: lists are empty (COUNT 0), COUNT 0 and
//!   CLEAR_ALL are ACCEPTED, an upload with items is refused at once with
//!   MAV_MISSION_UNSUPPORTED, so QGroundControl's connect sequence (mission, fence, rally
//!   downloads) completes and a fence upload fails clearly. Other mission types: UNSUPPORTED.
//! - MISSION_CLEAR_ALL (type 0 or 255), MISSION_SET_CURRENT, MAV_CMD_DO_SET_MISSION_CURRENT (224:
//!   p1 seq, p2 1 resets jump counters) and MAV_CMD_MISSION_START (300: p1 first item, NaN or < 0
//!   keeps the current one; p2 ignored) -> AUTO.MISSION.
//! - **Progress**: MISSION_CURRENT (seq, total, mission_state, mission_mode, mission_id) is
//!   streamed (telemetry id 42, 1 s) and sent at once when the current item changes;
//!   MISSION_ITEM_REACHED when an item is done.
//!
//! Coordinates: global frames carry lat/lon (1e-7 deg in *_INT messages, whatever the frame
//! number; deg in MISSION_ITEM), converted to the local NED frame about the vehicle's origin
//! (`geo`); AMSL altitudes (frames 0, 5) become local z; relative altitudes (3, 6) stay "above
//! home" for the executor to resolve. LOCAL_NED (1) items carry metres (x 1e-4 m in *_INT).
//! lat = lon = 0 means "no horizontal position" (takeoff/land/loiter "here"; a waypoint is
//! refused with INVALID_PARAM5_X). Other frames are UNSUPPORTED_FRAME for commands that need a
//! position.

// MISSION_ITEM, MISSION_REQUEST and MISSION_SET_CURRENT are deprecated in MAVLink, but older
// ground stations (and pymavlink's waypoint loader) still send them; PX4 answers them.
#![allow(deprecated)]

use crate::mavlink::geo::GeoOrigin;
use crate::mavlink::transport::{Dest, Inbound, OutMsg, Outbound};
use firmware::commander::{FlightMode, Refusal, Request};
use firmware::mission::{
    ItemError, ItemFrame, ItemInput, MissionEvent, MissionItem, MissionPlan, MISSION_CAPACITY,
};
use firmware::state::VehicleState;
use firmware::vehicle::{Sensors, Vehicle};
use mavlink::dialects::common::*;
use num_traits::FromPrimitive;
use std::net::SocketAddr;

/// An unanswered item request is repeated after this long, s (simulated time).
pub const RETRY_S: f64 = 0.5;
/// Repeats of one request before the upload is given up.
pub const MAX_RETRIES: u32 = 5;
/// A download whose client is silent this long is forgotten, s.
pub const DOWNLOAD_TIMEOUT_S: f64 = 5.0;

const TYPE_MISSION: u8 = 0;
const TYPE_FENCE: u8 = 1;
const TYPE_RALLY: u8 = 2;
const TYPE_ALL: u8 = 255;

/// One stored item, in MISSION_ITEM_INT form, exactly as uploaded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RawItem {
    /// MAV_FRAME.
    pub frame: u8,
    /// MAV_CMD.
    pub command: u16,
    /// The uploader's current flag.
    pub current: u8,
    /// Autocontinue flag.
    pub autocontinue: u8,
    /// param1..param4.
    pub params: [f32; 4],
    /// x (lat 1e-7 deg, local x 1e-4 m, or param5).
    pub x: i32,
    /// y (lon 1e-7 deg, local y 1e-4 m, or param6).
    pub y: i32,
    /// z (param7).
    pub z: f32,
}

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
            sysid: u8::try_from(inb.header.system_id).unwrap_or(0),
            compid: inb.header.component_id,
        }
    }
    fn same_client(&self, other: &Partner) -> bool {
        self.sysid == other.sysid && self.compid == other.compid
    }
    fn dest(&self) -> Dest {
        Dest::Peer(self.endpoint, self.peer)
    }
}

struct Upload {
    partner: Partner,
    count: u16,
    next: u16,
    items: Vec<RawItem>,
    plan: Box<MissionPlan>,
    last_sent_s: f64,
    retries: u32,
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
    /// Uploads accepted.
    pub uploads_accepted: u64,
    /// Uploads refused, cancelled or timed out.
    pub uploads_failed: u64,
}

/// A MISSION_ITEM / MISSION_ITEM_INT whose command or frame the dialect does not know (so the
/// message could not be decoded); it still deserves an answer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UndecodedItem {
    /// Item seq.
    pub seq: u16,
    /// MAV_CMD id as received.
    pub command: u16,
    /// MAV_FRAME as received.
    pub frame: u8,
    /// mission_type.
    pub mission_type: u8,
}

fn mission_type_of(t: MavMissionType) -> u8 {
    t as u8
}

fn mav_type(t: u8) -> MavMissionType {
    MavMissionType::from_u8(t).unwrap_or(MavMissionType::MAV_MISSION_TYPE_MISSION)
}

fn result_enum(code: u8) -> MavMissionResult {
    MavMissionResult::from_u8(code).unwrap_or(MavMissionResult::MAV_MISSION_ERROR)
}

/// CRC-32 (IEEE 802.3, reflected, as PX4's crc32part) of `data`, continuing from `crc`.
fn crc32(mut crc: u32, data: &[u8]) -> u32 {
    crc = !crc;
    for b in data {
        crc ^= u32::from(*b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

fn item_crc(prev: u32, it: &RawItem) -> u32 {
    let mut b = Vec::with_capacity(32);
    b.push(it.frame);
    b.extend_from_slice(&it.command.to_le_bytes());
    b.push(it.autocontinue);
    for p in it.params {
        b.extend_from_slice(&p.to_le_bytes());
    }
    b.extend_from_slice(&it.x.to_le_bytes());
    b.extend_from_slice(&it.y.to_le_bytes());
    b.extend_from_slice(&it.z.to_le_bytes());
    crc32(prev, &b)
}

/// Horizontal part of an item as received.
#[derive(Clone, Copy, Debug)]
enum Xy {
    /// MISSION_ITEM_INT.
    Int(i32, i32),
    /// MISSION_ITEM.
    Float(f32, f32),
}

/// Convert a received item into the executor's input: frame semantics, lat/lon to local NED.
fn to_input(
    frame: u8,
    command: u16,
    params: [f32; 4],
    xy: Xy,
    z: f32,
    autocontinue: bool,
    origin: &GeoOrigin,
) -> Result<ItemInput, ItemError> {
    use firmware::mission::cmd;
    let positional = matches!(
        command,
        cmd::NAV_WAYPOINT | cmd::NAV_TAKEOFF | cmd::NAV_LAND | cmd::NAV_LOITER_TIME
    );
    let p = params.map(f64::from);
    let raw_xy = match xy {
        Xy::Int(x, y) => [f64::from(x), f64::from(y)],
        Xy::Float(x, y) => [f64::from(x), f64::from(y)],
    };
    let mission_frame = ItemInput {
        command,
        frame: ItemFrame::Mission,
        params: p,
        ne_m: Some(raw_xy),
        z: f64::from(z),
        autocontinue,
    };
    if !positional {
        // No coordinates needed: the frame does not matter (QGC and MAVSDK send 2).
        return Ok(mission_frame);
    }
    match frame {
        1 => {
            let ne = match xy {
                Xy::Int(x, y) => [f64::from(x) * 1e-4, f64::from(y) * 1e-4],
                Xy::Float(x, y) => [f64::from(x), f64::from(y)],
            };
            Ok(ItemInput {
                frame: ItemFrame::Local,
                ne_m: Some(ne),
                ..mission_frame
            })
        }
        0 | 3 | 5 | 6 => {
            let (lat, lon) = match xy {
                Xy::Int(x, y) => (f64::from(x) * 1e-7, f64::from(y) * 1e-7),
                Xy::Float(x, y) => (f64::from(x), f64::from(y)),
            };
            if !lat.is_finite() || lat.abs() > 90.0 {
                return Err(ItemError::InvalidParam(5));
            }
            if !lon.is_finite() || lon.abs() > 180.0 {
                return Err(ItemError::InvalidParam(6));
            }
            let amsl = frame == 0 || frame == 5;
            let alt = f64::from(z);
            let (n, e, d) = origin.to_local(lat, lon, if alt.is_finite() { alt } else { 0.0 });
            let ne = (lat != 0.0 || lon != 0.0).then_some([n, e]);
            let z = if !alt.is_finite() {
                alt
            } else if amsl {
                d
            } else {
                alt
            };
            let frame = if amsl {
                ItemFrame::Local
            } else {
                ItemFrame::AboveHome
            };
            Ok(ItemInput {
                frame,
                ne_m: ne,
                z,
                ..mission_frame
            })
        }
        2 => Err(ItemError::UnsupportedFrame),
        _ => Err(ItemError::UnsupportedFrame),
    }
}

/// MISSION_CURRENT for the vehicle's mission (PX4: total UINT16_MAX without a mission).
pub fn mission_current(v: &Vehicle) -> MavMessage {
    let m = v.mission();
    let state = m.state().mav_mission_state();
    MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
        seq: m.current_seq(),
        total: if m.is_empty() {
            u16::MAX
        } else {
            m.len() as u16
        },
        mission_state: MissionState::from_u8(state).unwrap_or(MissionState::MISSION_STATE_UNKNOWN),
        mission_mode: if v.commander().mode() == FlightMode::Mission {
            1
        } else {
            2
        },
        mission_id: m.opaque_id(),
        fence_id: 0,
        rally_points_id: 0,
    })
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

    fn send(out: &mut Vec<Outbound>, dest: Dest, msg: MavMessage) {
        out.push(Outbound {
            dest,
            component_id: 1,
            msg: OutMsg::Msg(msg),
        });
    }

    fn text(out: &mut Vec<Outbound>, severity: MavSeverity, text: &str) {
        let mut t = text.to_string();
        t.truncate(50);
        Self::send(
            out,
            Dest::All,
            MavMessage::STATUSTEXT(STATUSTEXT_DATA {
                severity,
                text: t.as_str().into(),
                id: 0,
                chunk_seq: 0,
            }),
        );
    }

    fn ack(out: &mut Vec<Outbound>, to: &Partner, mission_type: u8, code: u8, opaque_id: u32) {
        Self::send(
            out,
            to.dest(),
            MavMessage::MISSION_ACK(MISSION_ACK_DATA {
                target_system: to.sysid,
                target_component: to.compid,
                mavtype: result_enum(code),
                mission_type: mav_type(mission_type),
                opaque_id,
            }),
        );
    }

    fn request(out: &mut Vec<Outbound>, to: &Partner, seq: u16) {
        Self::send(
            out,
            to.dest(),
            MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq,
                target_system: to.sysid,
                target_component: to.compid,
                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            }),
        );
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
        now_s: f64,
        inb: &Inbound,
        msg: &MavMessage,
        v: &mut Vehicle,
        origin: &GeoOrigin,
        out: &mut Vec<Outbound>,
    ) -> bool {
        let from = Partner::of(inb);
        match msg {
            MavMessage::MISSION_REQUEST_LIST(r) => {
                self.request_list(now_s, &from, mission_type_of(r.mission_type), out)
            }
            MavMessage::MISSION_REQUEST_INT(r) => self.serve(
                now_s,
                &from,
                r.seq,
                mission_type_of(r.mission_type),
                true,
                out,
            ),
            MavMessage::MISSION_REQUEST(r) => self.serve(
                now_s,
                &from,
                r.seq,
                mission_type_of(r.mission_type),
                false,
                out,
            ),
            MavMessage::MISSION_ACK(a) => self.client_ack(&from, a, out),
            MavMessage::MISSION_COUNT(c) => self.count(
                now_s,
                &from,
                c.count,
                mission_type_of(c.mission_type),
                v,
                out,
            ),
            MavMessage::MISSION_ITEM_INT(i) => {
                let raw = RawItem {
                    frame: i.frame as u8,
                    command: i.command as u16,
                    current: i.current,
                    autocontinue: i.autocontinue,
                    params: [i.param1, i.param2, i.param3, i.param4],
                    x: i.x,
                    y: i.y,
                    z: i.z,
                };
                self.item(
                    now_s,
                    &from,
                    i.seq,
                    mission_type_of(i.mission_type),
                    raw,
                    Xy::Int(i.x, i.y),
                    v,
                    origin,
                    out,
                );
            }
            MavMessage::MISSION_ITEM(i) => {
                // Stored in INT form: degrees -> 1e-7 deg for global frames, m -> 1e-4 m local.
                let frame = i.frame as u8;
                let scale = match frame {
                    0 | 3 | 5 | 6 => 1e7,
                    1 => 1e4,
                    _ => 1.0,
                };
                let to_int = |v: f32| {
                    let s = (f64::from(v) * scale).round();
                    if s.is_finite() {
                        s.clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
                    } else {
                        0
                    }
                };
                let raw = RawItem {
                    frame,
                    command: i.command as u16,
                    current: i.current,
                    autocontinue: i.autocontinue,
                    params: [i.param1, i.param2, i.param3, i.param4],
                    x: to_int(i.x),
                    y: to_int(i.y),
                    z: i.z,
                };
                self.item(
                    now_s,
                    &from,
                    i.seq,
                    mission_type_of(i.mission_type),
                    raw,
                    Xy::Float(i.x, i.y),
                    v,
                    origin,
                    out,
                );
            }
            MavMessage::MISSION_CLEAR_ALL(c) => {
                self.clear_all(&from, mission_type_of(c.mission_type), v, out)
            }
            MavMessage::MISSION_SET_CURRENT(s) => {
                if v.mission_mut().set_current(s.seq, false).is_err() {
                    Self::text(
                        out,
                        MavSeverity::MAV_SEVERITY_WARNING,
                        "Mission set current: item not in list",
                    );
                }
                Self::send(out, Dest::All, mission_current(v));
            }
            _ => return false,
        }
        true
    }

    /// A MISSION_ITEM(_INT) that could not be decoded (unknown command or frame id).
    pub fn undecoded_item(&mut self, inb: &Inbound, it: &UndecodedItem, out: &mut Vec<Outbound>) {
        let from = Partner::of(inb);
        let Some(up) = self.upload.as_ref() else {
            return;
        };
        if !up.partner.same_client(&from) || it.mission_type != TYPE_MISSION || it.seq != up.next {
            return;
        }
        let known_frame = MavFrame::from_u8(it.frame).is_some();
        let e = if known_frame {
            ItemError::Unsupported
        } else {
            ItemError::UnsupportedFrame
        };
        self.fail_upload(it.seq, e, out);
    }

    fn request_list(
        &mut self,
        now_s: f64,
        from: &Partner,
        mission_type: u8,
        out: &mut Vec<Outbound>,
    ) {
        let (count, opaque_id) = match mission_type {
            TYPE_MISSION => {
                if self.upload.is_some() {
                    Self::text(
                        out,
                        MavSeverity::MAV_SEVERITY_INFO,
                        "Mission download ignored: upload active",
                    );
                    return;
                }
                self.download = (!self.stored.is_empty()).then_some((*from, now_s));
                (self.stored.len() as u16, self.opaque_id())
            }
            _ => (0, 0),
        };
        Self::send(
            out,
            from.dest(),
            MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
                count,
                target_system: from.sysid,
                target_component: from.compid,
                mission_type: mav_type(mission_type),
                opaque_id,
            }),
        );
    }

    fn serve(
        &mut self,
        now_s: f64,
        from: &Partner,
        seq: u16,
        mission_type: u8,
        int: bool,
        out: &mut Vec<Outbound>,
    ) {
        let item = (mission_type == TYPE_MISSION)
            .then(|| self.stored.get(usize::from(seq)))
            .flatten();
        let Some(it) = item.copied() else {
            Self::ack(
                out,
                from,
                mission_type,
                ItemError::InvalidSequence.mav_mission_result(),
                0,
            );
            return;
        };
        if let Some((p, t)) = self.download.as_mut() {
            if p.same_client(from) {
                *t = now_s;
            }
        }
        let command = MavCmd::from_u16(it.command).unwrap_or(MavCmd::MAV_CMD_NAV_WAYPOINT);
        let common = |frame: u8| MavFrame::from_u8(frame).unwrap_or(MavFrame::MAV_FRAME_MISSION);
        let msg = if int {
            MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
                param1: it.params[0],
                param2: it.params[1],
                param3: it.params[2],
                param4: it.params[3],
                x: it.x,
                y: it.y,
                z: it.z,
                seq,
                command,
                target_system: from.sysid,
                target_component: from.compid,
                frame: common(it.frame),
                current: u8::from(seq == 0),
                autocontinue: it.autocontinue,
                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            })
        } else {
            // Float form: degrees, metres; the *_INT frame numbers become their float twins.
            let (frame, scale) = match it.frame {
                5 => (0, 1e-7),
                6 => (3, 1e-7),
                0 | 3 => (it.frame, 1e-7),
                1 => (1, 1e-4),
                f => (f, 1.0),
            };
            MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
                param1: it.params[0],
                param2: it.params[1],
                param3: it.params[2],
                param4: it.params[3],
                x: (f64::from(it.x) * scale) as f32,
                y: (f64::from(it.y) * scale) as f32,
                z: it.z,
                seq,
                command,
                target_system: from.sysid,
                target_component: from.compid,
                frame: common(frame),
                current: u8::from(seq == 0),
                autocontinue: it.autocontinue,
                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            })
        };
        Self::send(out, from.dest(), msg);
    }

    fn client_ack(&mut self, from: &Partner, a: &MISSION_ACK_DATA, out: &mut Vec<Outbound>) {
        if let Some((p, _)) = self.download {
            if p.same_client(from) {
                // Download finished (or the client gave up): either way, done.
                self.download = None;
                return;
            }
        }
        let cancel = self.upload.as_ref().is_some_and(|u| {
            u.partner.same_client(from) && mission_type_of(a.mission_type) == TYPE_MISSION
        });
        if cancel {
            self.upload = None;
            self.uploads_failed += 1;
            Self::text(
                out,
                MavSeverity::MAV_SEVERITY_WARNING,
                "Mission upload cancelled: mission unchanged",
            );
        }
    }

    fn count(
        &mut self,
        now_s: f64,
        from: &Partner,
        count: u16,
        mission_type: u8,
        v: &mut Vehicle,
        out: &mut Vec<Outbound>,
    ) {
        match mission_type {
            TYPE_MISSION => {}
            TYPE_FENCE | TYPE_RALLY => {
                let code = if count == 0 {
                    0
                } else {
                    Self::text(
                        out,
                        MavSeverity::MAV_SEVERITY_WARNING,
                        if mission_type == TYPE_FENCE {
                            "Geofence upload not supported (use GF_MAX_*)"
                        } else {
                            "Rally point upload not supported"
                        },
                    );
                    ItemError::Unsupported.mav_mission_result()
                };
                Self::ack(out, from, mission_type, code, 0);
                return;
            }
            _ => {
                Self::ack(
                    out,
                    from,
                    mission_type,
                    ItemError::Unsupported.mav_mission_result(),
                    0,
                );
                return;
            }
        }
        if let Some(up) = &self.upload {
            if !up.partner.same_client(from) {
                Self::text(
                    out,
                    MavSeverity::MAV_SEVERITY_WARNING,
                    "Mission upload refused: another upload active",
                );
                Self::ack(
                    out,
                    from,
                    mission_type,
                    ItemError::Error.mav_mission_result(),
                    0,
                );
                return;
            }
            // The same client starts again (its first COUNT or our first request got lost).
            self.upload = None;
        }
        self.download = None;
        if usize::from(count) > MISSION_CAPACITY {
            self.uploads_failed += 1;
            Self::text(
                out,
                MavSeverity::MAV_SEVERITY_WARNING,
                "Mission refused: too many items (max 128)",
            );
            Self::ack(
                out,
                from,
                mission_type,
                ItemError::NoSpace.mav_mission_result(),
                0,
            );
            return;
        }
        if count == 0 {
            self.stored.clear();
            v.mission_mut().clear();
            self.last_upload = None;
            self.uploads_accepted += 1;
            Self::ack(out, from, mission_type, 0, 0);
            return;
        }
        self.upload = Some(Upload {
            partner: *from,
            count,
            next: 0,
            items: Vec::with_capacity(usize::from(count)),
            plan: Box::default(),
            last_sent_s: now_s,
            retries: 0,
        });
        Self::request(out, from, 0);
    }

    fn fail_upload(&mut self, seq: u16, e: ItemError, out: &mut Vec<Outbound>) {
        if let Some(up) = self.upload.take() {
            self.uploads_failed += 1;
            Self::text(
                out,
                MavSeverity::MAV_SEVERITY_WARNING,
                &format!("Mission item {seq} refused: {}", e.reason()),
            );
            Self::ack(out, &up.partner, TYPE_MISSION, e.mav_mission_result(), 0);
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn item(
        &mut self,
        now_s: f64,
        from: &Partner,
        seq: u16,
        mission_type: u8,
        raw: RawItem,
        xy: Xy,
        v: &mut Vehicle,
        origin: &GeoOrigin,
        out: &mut Vec<Outbound>,
    ) {
        let Some(up) = self.upload.as_mut() else {
            // No upload: the last item again means our final ACK was lost.
            if let Some(last) = self.last_upload {
                if last.partner.same_client(from) && seq + 1 == last.count {
                    Self::ack(out, from, TYPE_MISSION, 0, last.opaque_id);
                    return;
                }
            }
            Self::ack(
                out,
                from,
                mission_type,
                ItemError::Error.mav_mission_result(),
                0,
            );
            return;
        };
        if !up.partner.same_client(from) {
            Self::ack(
                out,
                from,
                mission_type,
                ItemError::Error.mav_mission_result(),
                0,
            );
            return;
        }
        if mission_type != TYPE_MISSION {
            self.fail_upload(seq, ItemError::Error, out);
            return;
        }
        if seq != up.next {
            if seq < up.next {
                // A repeat: the client did not see our request for `next`.
                let next = up.next;
                up.last_sent_s = now_s;
                Self::request(out, &up.partner, next);
            }
            // Ahead of sequence: ignored; the retry timer asks for the right one again.
            return;
        }
        let parsed = to_input(
            raw.frame,
            raw.command,
            raw.params,
            xy,
            raw.z,
            raw.autocontinue != 0,
            origin,
        )
        .and_then(|input| MissionItem::parse(&input));
        let item = match parsed {
            // The count is known: a jump outside the mission is refused at its own item.
            Ok(MissionItem::Jump { target, .. }) if target >= up.count || target == seq => {
                self.fail_upload(seq, ItemError::InvalidParam(1), out);
                return;
            }
            Ok(i) => i,
            Err(e) => {
                self.fail_upload(seq, e, out);
                return;
            }
        };
        if let Err(e) = up.plan.push(item, raw.autocontinue != 0) {
            self.fail_upload(seq, e, out);
            return;
        }
        up.items.push(raw);
        up.next += 1;
        up.retries = 0;
        up.last_sent_s = now_s;
        if up.next < up.count {
            let next = up.next;
            Self::request(out, &up.partner, next);
            return;
        }
        // Complete: whole-mission checks, then swap.
        if let Err((k, e)) = up.plan.validate() {
            self.fail_upload(k, e, out);
            return;
        }
        let Some(up) = self.upload.take() else { return };
        self.stored = up.items;
        let opaque_id = self.opaque_id();
        v.mission_mut().replace(&up.plan, opaque_id);
        if let Some(k) = self
            .stored
            .iter()
            .position(|i| i.current != 0)
            .filter(|k| *k > 0)
        {
            let _ = v.mission_mut().set_current(k as u16, false);
        }
        self.last_upload = Some(LastUpload {
            partner: up.partner,
            count: up.count,
            opaque_id,
        });
        self.uploads_accepted += 1;
        Self::ack(out, &up.partner, TYPE_MISSION, 0, opaque_id);
    }

    fn clear_all(
        &mut self,
        from: &Partner,
        mission_type: u8,
        v: &mut Vehicle,
        out: &mut Vec<Outbound>,
    ) {
        if mission_type == TYPE_MISSION || mission_type == TYPE_ALL {
            if self.upload.is_some() {
                Self::text(
                    out,
                    MavSeverity::MAV_SEVERITY_WARNING,
                    "Mission clear refused: upload active",
                );
                Self::ack(
                    out,
                    from,
                    mission_type,
                    ItemError::Error.mav_mission_result(),
                    0,
                );
                return;
            }
            self.stored.clear();
            self.last_upload = None;
            self.download = None;
            v.mission_mut().clear();
        }
        let code = if matches!(
            mission_type,
            TYPE_MISSION | TYPE_FENCE | TYPE_RALLY | TYPE_ALL
        ) {
            0
        } else {
            ItemError::Unsupported.mav_mission_result()
        };
        Self::ack(out, from, mission_type, code, 0);
    }

    /// MAV_CMD_MISSION_START (300) and MAV_CMD_DO_SET_MISSION_CURRENT (224): the MAV_RESULT and,
    /// for a commander refusal, its reason (the bridge turns it into a STATUSTEXT).
    pub fn command(
        &mut self,
        now_s: f64,
        command: u16,
        p: &[f32; 7],
        v: &mut Vehicle,
        st: &VehicleState,
        sn: &Sensors,
    ) -> (u8, Option<Refusal>) {
        const ACCEPTED: u8 = 0;
        const TEMPORARILY_REJECTED: u8 = 1;
        const DENIED: u8 = 2;
        let len = v.mission().len();
        let seq_param = |x: f32| -> Result<Option<u16>, ()> {
            if x.is_nan() || x < 0.0 {
                Ok(None)
            } else if x.is_finite() && x.fract() == 0.0 && (x as usize) < len {
                Ok(Some(x as u16))
            } else {
                Err(())
            }
        };
        match command {
            300 => {
                // Without a mission the mode request below refuses (no valid mission).
                let first = match seq_param(p[0]) {
                    Ok(f) => f,
                    Err(()) if len == 0 => None,
                    Err(()) => return (DENIED, None),
                };
                match v.request(now_s, Request::SetMode(FlightMode::Mission), st, sn) {
                    Ok(()) => {}
                    Err(r) if r.is_no_op() => {}
                    Err(r) => return (TEMPORARILY_REJECTED, Some(r)),
                }
                if let Some(k) = first {
                    let _ = v.mission_mut().set_current(k, true);
                }
                (ACCEPTED, None)
            }
            224 => {
                if p[0].is_nan() {
                    return (DENIED, None);
                }
                let Ok(Some(k)) = seq_param(p[0]) else {
                    return (DENIED, None);
                };
                let reset = p[1] == 1.0;
                match v.mission_mut().set_current(k, reset) {
                    Ok(()) => (ACCEPTED, None),
                    Err(_) => (DENIED, None),
                }
            }
            _ => (3, None),
        }
    }

    /// Once per tick after the vehicle stepped: progress messages and transfer timeouts.
    pub fn tick(&mut self, now_s: f64, v: &mut Vehicle, out: &mut Vec<Outbound>) {
        let mut send_current = false;
        while let Some(e) = v.mission_mut().pop_event() {
            match e {
                MissionEvent::Current(_) => send_current = true,
                MissionEvent::Reached(seq) => {
                    Self::send(
                        out,
                        Dest::All,
                        MavMessage::MISSION_ITEM_REACHED(MISSION_ITEM_REACHED_DATA { seq }),
                    );
                }
                MissionEvent::Finished => {
                    send_current = true;
                    Self::text(out, MavSeverity::MAV_SEVERITY_INFO, "Mission finished");
                }
            }
        }
        if send_current {
            Self::send(out, Dest::All, mission_current(v));
        }
        let mut give_up = false;
        if let Some(up) = self.upload.as_mut() {
            if now_s - up.last_sent_s >= RETRY_S {
                if up.retries < MAX_RETRIES {
                    up.retries += 1;
                    up.last_sent_s = now_s;
                    let (p, n) = (up.partner, up.next);
                    Self::request(out, &p, n);
                } else {
                    give_up = true;
                }
            }
        }
        if give_up {
            if let Some(up) = self.upload.take() {
                self.uploads_failed += 1;
                Self::text(
                    out,
                    MavSeverity::MAV_SEVERITY_WARNING,
                    "Mission upload timed out: mission unchanged",
                );
                Self::ack(
                    out,
                    &up.partner,
                    TYPE_MISSION,
                    ItemError::Cancelled.mav_mission_result(),
                    0,
                );
            }
        }
        if self
            .download
            .is_some_and(|(_, t)| now_s - t > DOWNLOAD_TIMEOUT_S)
        {
            self.download = None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_matches_the_ieee_check_value() {
        assert_eq!(crc32(0, b"123456789"), 0xCBF4_3926);
        // Incremental = one shot.
        assert_eq!(crc32(crc32(0, b"1234"), b"56789"), 0xCBF4_3926);
    }

    #[test]
    fn conversion_of_frames() {
        let o = GeoOrigin::PX4_DEFAULT;
        let nan = f32::NAN;
        let lat = (o.lat_deg * 1e7).round() as i32 + 899; // ~10 m north
        let lon = (o.lon_deg * 1e7).round() as i32;
        // Relative altitude: z stays above home.
        let i = to_input(
            6,
            16,
            [0.0, 0.0, 0.0, nan],
            Xy::Int(lat, lon),
            10.0,
            true,
            &o,
        )
        .unwrap();
        assert_eq!(i.frame, ItemFrame::AboveHome);
        let [n, e] = i.ne_m.unwrap();
        assert!((n - 10.0).abs() < 0.05 && e.abs() < 0.05, "{n} {e}");
        assert_eq!(i.z, 10.0);
        // AMSL: local z.
        let i = to_input(5, 16, [0.0; 4], Xy::Int(lat, lon), 500.0, true, &o).unwrap();
        assert_eq!(i.frame, ItemFrame::Local);
        assert!((i.z + 12.0).abs() < 1e-6);
        // Local NED, INT: 1e-4 m.
        let i = to_input(1, 16, [0.0; 4], Xy::Int(50_000, -20_000), -3.0, true, &o).unwrap();
        assert_eq!(i.ne_m, Some([5.0, -2.0]));
        // lat = lon = 0: no horizontal position; refused for a waypoint by the executor's parse.
        let i = to_input(3, 16, [0.0; 4], Xy::Int(0, 0), 10.0, true, &o).unwrap();
        assert_eq!(i.ne_m, None);
        assert_eq!(MissionItem::parse(&i), Err(ItemError::InvalidParam(5)));
        // NaN coordinates.
        let e = to_input(3, 16, [0.0; 4], Xy::Float(nan, 8.5), 10.0, true, &o).unwrap_err();
        assert_eq!(e, ItemError::InvalidParam(5));
        let i = to_input(6, 16, [0.0; 4], Xy::Int(lat, lon), nan, true, &o).unwrap();
        assert_eq!(MissionItem::parse(&i), Err(ItemError::InvalidParam(7)));
        // Unsupported frames for positional commands; any frame for the others.
        assert_eq!(
            to_input(4, 16, [0.0; 4], Xy::Int(lat, lon), 1.0, true, &o).unwrap_err(),
            ItemError::UnsupportedFrame
        );
        assert_eq!(
            to_input(2, 16, [0.0; 4], Xy::Int(lat, lon), 1.0, true, &o).unwrap_err(),
            ItemError::UnsupportedFrame
        );
        assert!(to_input(6, 20, [nan; 4], Xy::Int(0, 0), 0.0, true, &o).is_ok());
    }
}
