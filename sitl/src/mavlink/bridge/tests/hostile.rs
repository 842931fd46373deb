//! Hostile input through the decoder and the bridge: the inputs that once crashed the SITL, as
//! they arrive off the wire (MAVLink 1 and 2 frames decoded by the transport's decoder).

use super::{texts, Rig};
use crate::mavlink::transport::decode_datagram;
use crate::mavlink::wire::{Inbound, Outbound};
use ::mavlink::dialects::common::{MavMessage, MavParamType, MavSeverity, PARAM_SET_DATA};
use ::mavlink::MavHeader;

/// Decode `datagram` as the transport does and hand every frame to the bridge.
fn feed(r: &mut Rig, datagram: &[u8]) -> (usize, Vec<Outbound>) {
    let (frames, _) = decode_datagram(datagram);
    let n = frames.len();
    for (header, msg) in frames {
        let inb = Inbound {
            endpoint: 0,
            peer: ([127, 0, 0, 1], 14550).into(),
            header,
            msg,
        };
        r.handle(&inb);
    }
    (n, r.bridge.out.drain(..).collect())
}

/// The PARAM_SET that killed the SITL (exit 101): a 16-byte `param_id` of invalid UTF-8. Each bad
/// byte became a 3-byte U+FFFD, so "unknown parameter " + 48 bytes passed STATUSTEXT's 50 bytes
/// off a character boundary and `truncate(50)` panicked on the simulation thread.
fn crashing_param_set(target_system: u8) -> MavMessage {
    MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: 1.0,
        target_system,
        target_component: 1,
        param_id: [0xffu8; 16].into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    })
}

#[test]
fn param_set_with_an_invalid_utf8_id_is_refused_without_a_panic_in_v1_and_v2() {
    let header = MavHeader {
        system_id: 255,
        component_id: 190,
        sequence: 7,
    };
    let mut r = Rig::new();
    for target in [0u8, 1] {
        // Bad bytes first or last, so that byte 50 falls inside a U+FFFD at every offset.
        for (bad_bytes, last) in (9..=16usize).flat_map(|k| [(k, false), (k, true)]) {
            let mut id = [b'A'; 16];
            if last {
                id[16 - bad_bytes..].fill(0xff);
            } else {
                id[..bad_bytes].fill(0xff);
            }
            let mut msg = crashing_param_set(target);
            if let MavMessage::PARAM_SET(p) = &mut msg {
                p.param_id = id.into();
            }
            let mut v1 = Vec::new();
            ::mavlink::write_v1_msg(&mut v1, header, &msg).unwrap();
            let mut v2 = Vec::new();
            ::mavlink::write_v2_msg(&mut v2, header, &msg).unwrap();
            for (version, bytes) in [("v1", v1), ("v2", v2)] {
                let (n, out) = feed(&mut r, &bytes);
                assert_eq!(n, 1, "{version} {bad_bytes}: frame not decoded");
                // Refused as an unknown parameter: one warning, valid UTF-8, at most 50 bytes,
                // cut on a character boundary (whole U+FFFD only).
                let t = texts(&out);
                assert_eq!(t.len(), 1, "{version} {bad_bytes}: {t:?}");
                assert_eq!(t[0].0, MavSeverity::MAV_SEVERITY_INFO);
                assert!(t[0].1.starts_with("[pm] unknown param: "), "{t:?}");
                assert!(t[0].1.contains('\u{fffd}'), "{t:?}");
                assert!(t[0].1.len() <= 50);
                assert!(t[0].1["[pm] unknown param: ".len()..]
                    .chars()
                    .all(|c| c == '\u{fffd}' || c == 'A'));
                assert_eq!(out.len(), 1, "{version}: only the STATUSTEXT");
            }
        }
    }
    // The exact crash input (all 16 bytes 0xff) once more, from the message itself.
    let (_, out) = feed(&mut r, &{
        let mut b = Vec::new();
        ::mavlink::write_v2_msg(&mut b, header, &crashing_param_set(1)).unwrap();
        b
    });
    assert_eq!(texts(&out).len(), 1);
    // Nothing changed: the parameters are the defaults.
    assert_eq!(r.vehicle.params(), &firmware::params::Params::new());
}

/// Found by the `mission` fuzz target: after an upload, an item with seq 65535 overflowed
/// `seq + 1` in the "our final ACK was lost" check (a panic wherever overflow checks are on:
/// `cargo test` without `--release`, debug builds). It is now an ordinary out-of-upload item.
#[test]
fn mission_item_with_seq_65535_after_an_upload_is_an_error_not_an_overflow() {
    use crate::mavlink::wire::{InMsg, OutMsg};
    use ::mavlink::dialects::common::{
        MavCmd, MavFrame, MavMissionResult, MISSION_COUNT_DATA, MISSION_ITEM_INT_DATA,
    };
    let mut r = Rig::new();
    r.step();
    let item = |seq: u16| {
        InMsg::Msg(MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            seq,
            command: MavCmd::MAV_CMD_NAV_TAKEOFF,
            z: 5.0,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            target_system: 1,
            target_component: 1,
            autocontinue: 1,
            ..Default::default()
        }))
    };
    let acks = |out: Vec<Outbound>| -> Vec<MavMissionResult> {
        out.into_iter()
            .filter_map(|o| match o.msg {
                OutMsg::Msg(MavMessage::MISSION_ACK(a)) => Some(a.mavtype),
                _ => None,
            })
            .collect()
    };
    r.send(InMsg::Msg(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: 1,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    })));
    assert_eq!(
        acks(r.send(item(0))),
        vec![MavMissionResult::MAV_MISSION_ACCEPTED]
    );
    // The last item again: our ACK was lost, ACCEPTED again.
    assert_eq!(
        acks(r.send(item(0))),
        vec![MavMissionResult::MAV_MISSION_ACCEPTED]
    );
    assert_eq!(
        acks(r.send(item(u16::MAX))),
        vec![MavMissionResult::MAV_MISSION_ERROR]
    );
    assert_eq!(r.vehicle.mission().len(), 1);
}
