//! Wire types: what the transport hands the bridge ([`Inbound`], [`InMsg`]) and what the bridge and
//! the protocols hand the transport ([`Outbound`], [`OutMsg`], [`Dest`]), plus the one STATUSTEXT
//! builder ([`statustext`]).
//!
//! Owns no behaviour beyond building values. May use the `mavlink` crate only; the transport, the
//! bridge, the mission protocol and telemetry all use it, so none of them import each other for
//! their types.

use ::mavlink::dialects::common::{MavMessage, MavSeverity, STATUSTEXT_DATA};
use ::mavlink::{MavHeader, Message};
use std::net::SocketAddr;

/// Component id of everything the vehicle sends (MAV_COMP_ID_AUTOPILOT1).
pub const AUTOPILOT_COMPONENT_ID: u8 = 1;

/// Longest STATUSTEXT text, bytes (the field is `char[50]`; longer texts are truncated).
pub const STATUSTEXT_MAX_LEN: usize = 50;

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

/// A decoded frame: a message of the common dialect, or a command whose id the dialect does not
/// know (it still deserves a COMMAND_ACK UNSUPPORTED, so it is not dropped as malformed).
#[derive(Clone, Debug, PartialEq)]
// Nearly every frame is a `Msg`; boxing it would allocate per frame for nothing.
#[allow(clippy::large_enum_variant)]
pub enum InMsg {
    /// A message of the common dialect.
    Msg(MavMessage),
    /// COMMAND_LONG / COMMAND_INT with an unknown command id.
    UnknownCommand {
        /// The command id.
        command: u16,
        /// Its target system.
        target_system: u8,
        /// Its target component.
        target_component: u8,
    },
    /// MISSION_ITEM / MISSION_ITEM_INT with a command or frame id the dialect does not know (it
    /// deserves a MISSION_ACK UNSUPPORTED rather than silence).
    UndecodedMissionItem {
        /// The item, as far as it could be read.
        item: UndecodedItem,
        /// Its target system.
        target_system: u8,
    },
}

impl InMsg {
    /// The system the message is addressed to (`None`: broadcast by nature, e.g. HEARTBEAT).
    pub fn target_system(&self) -> Option<u8> {
        match self {
            InMsg::Msg(m) => m.target_system_id(),
            InMsg::UnknownCommand { target_system, .. } => Some(*target_system),
            InMsg::UndecodedMissionItem { target_system, .. } => Some(*target_system),
        }
    }
}

/// A decoded message from a peer.
#[derive(Clone, Debug)]
pub struct Inbound {
    /// Index of the endpoint (into the config list) it arrived on.
    pub endpoint: usize,
    /// Who sent it.
    pub peer: SocketAddr,
    /// Sender's header (system id, component id, sequence).
    pub header: MavHeader,
    /// The message.
    pub msg: InMsg,
}

impl Inbound {
    /// The sender's system id as a `u8` (0 if out of range).
    pub fn sender_system(&self) -> u8 {
        u8::try_from(self.header.system_id).unwrap_or(0)
    }

    /// Destination that reaches only the sender (its peer on its endpoint).
    pub fn reply_dest(&self) -> Dest {
        Dest::Peer(self.endpoint, self.peer)
    }
}

/// Where an outbound message goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dest {
    /// Every endpoint, every peer (telemetry).
    All,
    /// One endpoint, all its peers.
    Endpoint(usize),
    /// One peer on one endpoint (replies such as PARAM_VALUE lists to one client).
    Peer(usize, SocketAddr),
}

/// What the vehicle sends.
#[derive(Clone, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum OutMsg {
    /// A message of the common dialect.
    Msg(MavMessage),
    /// COMMAND_ACK built from raw ids, so that unknown commands can be answered too.
    Ack {
        /// Command id being acknowledged.
        command: u16,
        /// MAV_RESULT.
        result: u8,
        /// System that sent the command.
        target_system: u8,
        /// Component that sent the command.
        target_component: u8,
    },
}

/// A message the vehicle sends, with its source component id.
#[derive(Clone, Debug)]
pub struct Outbound {
    /// Destination.
    pub dest: Dest,
    /// Component id of the sender (1 = autopilot).
    pub component_id: u8,
    /// The message.
    pub msg: OutMsg,
}

impl Outbound {
    /// A common-dialect message from the autopilot component to `dest`.
    pub fn msg(dest: Dest, msg: MavMessage) -> Self {
        Self {
            dest,
            component_id: AUTOPILOT_COMPONENT_ID,
            msg: OutMsg::Msg(msg),
        }
    }
}

/// The STATUSTEXT every part of the link sends: to all peers, from the autopilot, `text`
/// truncated to [`STATUSTEXT_MAX_LEN`] bytes (on a character boundary), single chunk (id 0).
pub fn statustext(severity: MavSeverity, text: &str) -> Outbound {
    let mut end = text.len().min(STATUSTEXT_MAX_LEN);
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    Outbound::msg(
        Dest::All,
        MavMessage::STATUSTEXT(STATUSTEXT_DATA {
            severity,
            text: text.get(..end).unwrap_or("").into(),
            id: 0,
            chunk_seq: 0,
        }),
    )
}

/// Chunks a long STATUSTEXT is cut into at most (PX4's log buffer holds 127 characters: 3 chunks).
pub const STATUSTEXT_MAX_CHUNKS: usize = 3;

/// STATUSTEXT as PX4 sends a long text: one message (id 0) if it fits in
/// [`STATUSTEXT_MAX_LEN`] bytes, else up to [`STATUSTEXT_MAX_CHUNKS`] chunks of at most 50 bytes (cut
/// on character boundaries) sharing `id` (non-zero) with `chunk_seq` 0, 1, ...; the rest is
/// dropped. A chunk shorter than 50 bytes ends the text (its NUL), as receivers reassemble it.
pub fn statustext_chunks(severity: MavSeverity, text: &str, id: u16) -> Vec<Outbound> {
    if text.len() <= STATUSTEXT_MAX_LEN || id == 0 {
        return vec![statustext(severity, text)];
    }
    let mut out = Vec::new();
    let mut rest = text;
    while !rest.is_empty() && out.len() < STATUSTEXT_MAX_CHUNKS {
        let mut end = rest.len().min(STATUSTEXT_MAX_LEN);
        while !rest.is_char_boundary(end) {
            end -= 1;
        }
        let (chunk, tail) = rest.split_at(end);
        out.push(Outbound::msg(
            Dest::All,
            MavMessage::STATUSTEXT(STATUSTEXT_DATA {
                severity,
                text: chunk.into(),
                id,
                chunk_seq: out.len() as u8,
            }),
        ));
        rest = tail;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_statustext_is_chunked_with_one_id() {
        let text = format!("{}{}", "a".repeat(50), "bc");
        let o = statustext_chunks(MavSeverity::MAV_SEVERITY_INFO, &text, 7);
        let parts: Vec<(String, u16, u8)> = o
            .iter()
            .map(|o| match &o.msg {
                OutMsg::Msg(MavMessage::STATUSTEXT(t)) => {
                    let b: [u8; 50] = t.text.into();
                    let end = b.iter().position(|c| *c == 0).unwrap_or(50);
                    (
                        String::from_utf8_lossy(&b[..end]).into_owned(),
                        t.id,
                        t.chunk_seq,
                    )
                }
                other => panic!("{other:?}"),
            })
            .collect();
        assert_eq!(
            parts,
            vec![("a".repeat(50), 7, 0), ("bc".to_string(), 7, 1)]
        );
        // Short: one message, id 0; very long: at most 3 chunks.
        assert_eq!(
            statustext_chunks(MavSeverity::MAV_SEVERITY_INFO, "hi", 7).len(),
            1
        );
        assert_eq!(
            statustext_chunks(MavSeverity::MAV_SEVERITY_INFO, &"é".repeat(200), 7).len(),
            STATUSTEXT_MAX_CHUNKS
        );
    }

    #[test]
    fn statustext_is_broadcast_and_truncated_to_50_bytes() {
        let long = "x".repeat(80);
        let o = statustext(MavSeverity::MAV_SEVERITY_WARNING, &long);
        assert_eq!(o.dest, Dest::All);
        assert_eq!(o.component_id, 1);
        match o.msg {
            OutMsg::Msg(MavMessage::STATUSTEXT(t)) => {
                assert_eq!(t.severity, MavSeverity::MAV_SEVERITY_WARNING);
                let bytes: [u8; 50] = t.text.into();
                assert!(bytes.iter().all(|b| *b == b'x'));
                assert_eq!((t.id, t.chunk_seq), (0, 0));
            }
            other => panic!("{other:?}"),
        }
    }
}
