//! MAVLink framing of the transport: every valid MAVLink 1/2 frame of a datagram decoded (with
//! the frames a signing key refuses dropped), and outbound messages encoded as MAVLink 2, including
//! the raw COMMAND_ACK for command ids the dialect does not know. Hostile bytes are counted, never a
//! panic; the raw bytes of each accepted frame can be tapped for the tlog
//! ([`decode_datagram_tapped`]). May use [`crate::mavlink::wire`], [`crate::mavlink::signing`] and
//! the `mavlink` crate.

use crate::mavlink::signing::LinkSigning;
use crate::mavlink::wire::{InMsg, OutMsg, UndecodedItem};
// MISSION_ITEM is deprecated, but still sent by older ground stations.
#[allow(deprecated)]
use ::mavlink::dialects::common::MISSION_ITEM_DATA;
use ::mavlink::dialects::common::{
    MavMessage, COMMAND_ACK_DATA, COMMAND_INT_DATA, COMMAND_LONG_DATA, MISSION_ITEM_INT_DATA,
};
use ::mavlink::{MavHeader, Message, MessageData};

/// MAVLink ids and CRC extras of the messages handled by raw bytes.
const COMMAND_INT_ID: u32 = COMMAND_INT_DATA::ID;
const COMMAND_LONG_ID: u32 = COMMAND_LONG_DATA::ID;
const COMMAND_ACK_ID: u32 = COMMAND_ACK_DATA::ID;
const COMMAND_ACK_CRC_EXTRA: u8 = COMMAND_ACK_DATA::EXTRA_CRC;
#[allow(deprecated)]
const MISSION_ITEM_ID: u32 = MISSION_ITEM_DATA::ID;
const MISSION_ITEM_INT_ID: u32 = MISSION_ITEM_INT_DATA::ID;

/// The first `N` bytes of `payload`, zero-filled beyond its end (MAVLink 2 truncates trailing
/// zeros).
fn zero_padded<const N: usize>(payload: &[u8]) -> [u8; N] {
    let mut p = [0u8; N];
    for (dst, src) in p.iter_mut().zip(payload) {
        *dst = *src;
    }
    p
}

/// Decode every valid MAVLink 1/2 frame in `datagram`. Returns the frames and how many frame-level
/// errors were seen; a non-empty datagram that yields no frame counts as one error.
pub fn decode_datagram(datagram: &[u8]) -> (Vec<(MavHeader, InMsg)>, u64) {
    decode_datagram_signed(datagram, None)
}

/// [`decode_datagram`], with the frames that `signing` refuses dropped (and counted there, not
/// as errors).
pub fn decode_datagram_signed(
    datagram: &[u8],
    signing: Option<&LinkSigning>,
) -> (Vec<(MavHeader, InMsg)>, u64) {
    decode_datagram_tapped(datagram, signing, &mut |_| {})
}

/// [`decode_datagram_signed`], handing the raw bytes of every frame that passes the CRC and the
/// signing check to `tap` (the tlog), in order.
pub fn decode_datagram_tapped(
    datagram: &[u8],
    signing: Option<&LinkSigning>,
    tap: &mut dyn FnMut(&[u8]),
) -> (Vec<(MavHeader, InMsg)>, u64) {
    let mut refused = 0;
    let mut reader = ::mavlink::MavlinkReader::new(datagram);
    let mut frames = Vec::new();
    let mut errors = 0;
    loop {
        let raw = match reader.read_any_raw_message::<MavMessage>() {
            Ok(r) => r,
            Err(::mavlink::error::MessageReadError::Io(_)) => break,
            Err(::mavlink::error::MessageReadError::Parse(_)) => {
                errors += 1;
                continue;
            }
        };
        if signing.is_some_and(|s| !s.accept(&raw)) {
            refused += 1;
            continue;
        }
        match &raw {
            ::mavlink::MAVLinkMessageRaw::V1(m) => tap(m.raw_bytes()),
            ::mavlink::MAVLinkMessageRaw::V2(m) => tap(m.raw_bytes()),
        }
        let header = MavHeader {
            system_id: raw.system_id(),
            component_id: raw.component_id(),
            sequence: raw.sequence(),
        };
        let id = raw.message_id();
        match MavMessage::parse(raw.version(), id, raw.payload()) {
            Ok(m) => frames.push((header, InMsg::Msg(m))),
            Err(_) if id == COMMAND_LONG_ID || id == COMMAND_INT_ID => {
                // Both messages carry command (u16) at byte 28, then target system and component;
                // MAVLink 2 may have truncated trailing zero bytes.
                let p: [u8; 35] = zero_padded(raw.payload());
                frames.push((
                    header,
                    InMsg::UnknownCommand {
                        command: u16::from_le_bytes([p[28], p[29]]),
                        target_system: p[30],
                        target_component: p[31],
                    },
                ));
            }
            Err(_) if id == MISSION_ITEM_ID || id == MISSION_ITEM_INT_ID => {
                // Both: params and x, y, z (28 bytes), seq u16 at 28, command u16 at 30, target
                // system 32, target component 33, frame 34, current 35, autocontinue 36,
                // mission_type 37 (extension; MAVLink 2 may truncate trailing zeros).
                let p: [u8; 38] = zero_padded(raw.payload());
                frames.push((
                    header,
                    InMsg::UndecodedMissionItem {
                        item: UndecodedItem {
                            seq: u16::from_le_bytes([p[28], p[29]]),
                            command: u16::from_le_bytes([p[30], p[31]]),
                            frame: p[34],
                            mission_type: p[37],
                        },
                        target_system: p[32],
                    },
                ));
            }
            Err(_) => errors += 1,
        }
    }
    if frames.is_empty() && errors == 0 && refused == 0 && !datagram.is_empty() {
        errors = 1;
    }
    (frames, errors)
}

/// Encode one message as a MAVLink 2 frame.
pub fn encode(header: MavHeader, msg: &OutMsg) -> Vec<u8> {
    match msg {
        OutMsg::Msg(m) => {
            let mut buf = Vec::with_capacity(280);
            // Writing into a Vec cannot fail.
            let _ = ::mavlink::write_v2_msg(&mut buf, header, m);
            buf
        }
        OutMsg::Ack {
            command,
            result,
            target_system,
            target_component,
        } => {
            // COMMAND_ACK payload: command u16, result u8, then the extensions progress u8,
            // result_param2 i32, target_system u8, target_component u8.
            let c = command.to_le_bytes();
            let mut payload = vec![
                c[0],
                c[1],
                *result,
                0,
                0,
                0,
                0,
                0,
                *target_system,
                *target_component,
            ];
            while payload.len() > 1 && payload.last() == Some(&0) {
                payload.pop();
            }
            let sys = u8::try_from(header.system_id).unwrap_or(u8::MAX);
            let id = COMMAND_ACK_ID.to_le_bytes();
            let mut frame = vec![
                0xFD,
                payload.len() as u8,
                0,
                0,
                header.sequence,
                sys,
                header.component_id,
            ];
            frame.extend(id.iter().take(3));
            frame.extend_from_slice(&payload);
            let crc =
                ::mavlink::calculate_crc(frame.get(1..).unwrap_or(&[]), COMMAND_ACK_CRC_EXTRA);
            frame.extend_from_slice(&crc.to_le_bytes());
            frame
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ::mavlink::dialects::common::HEARTBEAT_DATA;

    #[test]
    fn decode_counts_garbage_and_keeps_valid_frames() {
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA::default());
        let h = MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 7,
        };
        let mut d = encode(h, &OutMsg::Msg(hb.clone()));
        let (f, e) = decode_datagram(&d);
        assert_eq!((f.len(), e), (1, 0));
        assert_eq!(f[0].0.system_id, 255);
        let (f, e) = decode_datagram(b"\x01\x02garbage\xfd\x09");
        assert_eq!((f.len(), e), (0, 1));
        // A corrupted CRC drops the frame.
        let last = d.len() - 1;
        d[last] ^= 0xff;
        let (f, e) = decode_datagram(&d);
        assert_eq!((f.len(), e), (0, 1));
        // MAVLink 1 frames are accepted.
        let mut v1 = Vec::new();
        ::mavlink::write_v1_msg(&mut v1, h, &hb).unwrap();
        assert_eq!(decode_datagram(&v1).0.len(), 1);
    }

    #[test]
    fn raw_ack_decodes_and_unknown_commands_survive() {
        use ::mavlink::dialects::common::{MavCmd, COMMAND_LONG_DATA};
        let h = MavHeader {
            system_id: 1,
            component_id: 1,
            sequence: 3,
        };
        let ack = OutMsg::Ack {
            command: 400,
            result: 2,
            target_system: 255,
            target_component: 190,
        };
        let (f, e) = decode_datagram(&encode(h, &ack));
        assert_eq!(e, 0);
        match &f[0].1 {
            InMsg::Msg(MavMessage::COMMAND_ACK(a)) => {
                assert_eq!(a.command, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM);
                assert_eq!(a.result as u8, 2);
                assert_eq!((a.target_system, a.target_component), (255, 190));
            }
            other => panic!("{other:?}"),
        }
        // A COMMAND_LONG whose command id is patched to an unknown value.
        let cmd = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            target_system: 1,
            target_component: 1,
            ..Default::default()
        });
        let mut raw = ::mavlink::MAVLinkV2MessageRaw::new();
        raw.serialize_message(
            MavHeader {
                system_id: 255,
                component_id: 0,
                sequence: 0,
            },
            &cmd,
        );
        let mut bytes = raw.raw_bytes().to_vec();
        // payload starts at 10; command at payload byte 28.
        bytes[10 + 28] = 0xFF;
        bytes[10 + 29] = 0x7C; // 31999
        let n = bytes.len();
        let crc = ::mavlink::calculate_crc(&bytes[1..n - 2], 152);
        bytes[n - 2..].copy_from_slice(&crc.to_le_bytes());
        let (f, e) = decode_datagram(&bytes);
        assert_eq!(e, 0);
        assert_eq!(
            f[0].1,
            InMsg::UnknownCommand {
                command: 31999,
                target_system: 1,
                target_component: 1
            }
        );
    }
}
