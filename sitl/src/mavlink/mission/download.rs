//! Mission download: MISSION_REQUEST_LIST -> MISSION_COUNT -> MISSION_REQUEST_INT (or
//! MISSION_REQUEST: then MISSION_ITEM in degrees) -> items exactly as uploaded -> the client's
//! MISSION_ACK. Items are served statelessly by seq; a seq beyond the list is answered
//! MAV_MISSION_INVALID_SEQUENCE. Fence and rally lists are served the same way. Another client's upload in
//! progress does not block a download: it reads the stored mission.
//!
//! May use the mission module's state and helpers and the `mavlink` crate's messages.

// MISSION_ITEM is deprecated in MAVLink but older ground stations still request it.
#![allow(deprecated)]

use super::convert::mav_frame;
use super::{ack_error, mav_type, send, text, MissionLink, Partner, TYPE_MISSION};
use crate::mavlink::wire::Outbound;
use ::mavlink::dialects::common::{
    MavCmd, MavMessage, MavSeverity, MISSION_COUNT_DATA, MISSION_ITEM_DATA, MISSION_ITEM_INT_DATA,
};
use firmware::mission::ItemError;
use num_traits::FromPrimitive;

impl MissionLink {
    /// MISSION_REQUEST_LIST: the count (and opaque id) of the list of `mission_type`.
    pub(super) fn request_list(
        &mut self,
        now_s: f64,
        from: &Partner,
        mission_type: u8,
        out: &mut Vec<Outbound>,
    ) {
        let (count, opaque_id) = match mission_type {
            TYPE_MISSION => {
                // The uploader itself asking for the list is confused; anyone else reads the
                // stored mission (an upload only replaces it once complete).
                if self
                    .upload
                    .as_ref()
                    .is_some_and(|u| u.partner.same_client(from))
                {
                    text(
                        out,
                        MavSeverity::MAV_SEVERITY_INFO,
                        "Mission download ignored: upload active",
                    );
                    return;
                }
                self.download = (!self.stored.is_empty()).then_some((*from, now_s));
                (self.stored.len() as u16, self.opaque_id())
            }
            t => (self.list(t).len() as u16, self.list_id(t)),
        };
        send(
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

    /// MISSION_REQUEST_INT (`int`) or MISSION_REQUEST: item `seq` as stored.
    pub(super) fn serve(
        &mut self,
        now_s: f64,
        from: &Partner,
        seq: u16,
        mission_type: u8,
        int: bool,
        out: &mut Vec<Outbound>,
    ) {
        let item = self.list(mission_type).get(usize::from(seq));
        let Some(it) = item.copied() else {
            ack_error(out, from, mission_type, ItemError::InvalidSequence);
            return;
        };
        if let Some((p, t)) = self.download.as_mut() {
            if p.same_client(from) {
                *t = now_s;
            }
        }
        let command = MavCmd::from_u16(it.command).unwrap_or(MavCmd::MAV_CMD_NAV_WAYPOINT);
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
                frame: mav_frame(it.frame),
                current: u8::from(seq == 0),
                autocontinue: it.autocontinue,
                mission_type: mav_type(mission_type),
            })
        } else {
            let (frame, scale) = it.float_frame_and_scale();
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
                frame: mav_frame(frame),
                current: u8::from(seq == 0),
                autocontinue: it.autocontinue,
                mission_type: mav_type(mission_type),
            })
        };
        send(out, from.dest(), msg);
    }
}
