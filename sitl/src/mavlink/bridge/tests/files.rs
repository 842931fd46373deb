//! FILE_TRANSFER_PROTOCOL and LOG_* through the bridge: dispatch, replies to the sender only,
//! streaming from the telemetry pass within the room, and the FTP capability bit.

use super::*;
use crate::mavlink::ftp::codec::{op, Payload, PAYLOAD_LEN};
use ::mavlink::dialects::common::{
    FILE_TRANSFER_PROTOCOL_DATA, LOG_REQUEST_DATA_DATA, LOG_REQUEST_LIST_DATA,
};

fn ftp_request(opcode: u8, seq: u16, data: &[u8]) -> InMsg {
    let mut p = Payload::decode(&[0; PAYLOAD_LEN]);
    p.seq = seq;
    p.opcode = opcode;
    p.set_data(data);
    InMsg::Msg(MavMessage::FILE_TRANSFER_PROTOCOL(
        FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: 1,
            target_component: 1,
            payload: p.encode(),
        },
    ))
}

fn telemetry_pass(r: &mut Rig) -> Vec<Outbound> {
    let snap = r.extra.snapshot(r.now_s, &r.state, &r.vehicle);
    r.bridge.telemetry(&snap);
    r.bridge.out.drain(..).collect()
}

#[test]
fn ftp_and_logs_are_served_from_the_data_dir_to_the_sender_only() {
    let d = tempfile::tempdir().unwrap();
    let mut r = Rig::new();
    r.bridge.set_data_dir(d.path());
    std::fs::create_dir_all(d.path().join("log")).unwrap();
    std::fs::write(d.path().join("log/x.ulg"), vec![9u8; 1000]).unwrap();
    let out = r.send(ftp_request(op::LIST_DIRECTORY, 10, b"/log"));
    assert_eq!(out.len(), 1);
    assert_eq!(out[0].dest, Dest::Peer(GCS.endpoint, GCS.addr));
    let OutMsg::Msg(MavMessage::FILE_TRANSFER_PROTOCOL(f)) = &out[0].msg else {
        panic!()
    };
    assert_eq!((f.target_system, f.target_component), (255, 190));
    assert_eq!(Payload::decode(&f.payload).bytes(), b"Fx.ulg\t1000\0");

    // A burst streams from the telemetry pass, at most the room the link has.
    r.send(ftp_request(op::OPEN_FILE_RO, 12, b"/log/x.ulg"));
    assert!(r.send(ftp_request(op::BURST_READ_FILE, 14, b"")).is_empty());
    r.bridge.param_streams.room = 2;
    let ftp_count = |o: &[Outbound]| {
        o.iter()
            .filter(|o| matches!(o.msg, OutMsg::Msg(MavMessage::FILE_TRANSFER_PROTOCOL(_))))
            .count()
    };
    assert_eq!(ftp_count(&telemetry_pass(&mut r)), 2);
    r.bridge.param_streams.room = usize::MAX;
    assert_eq!(
        ftp_count(&telemetry_pass(&mut r)),
        3,
        "1000 B = 5 packets of 239"
    );

    r.send(InMsg::Msg(MavMessage::LOG_REQUEST_LIST(
        LOG_REQUEST_LIST_DATA {
            start: 0,
            end: 0xffff,
            target_system: 1,
            target_component: 1,
        },
    )));
    r.send(InMsg::Msg(MavMessage::LOG_REQUEST_DATA(
        LOG_REQUEST_DATA_DATA {
            ofs: 0,
            count: 1000,
            id: 0,
            target_system: 1,
            target_component: 1,
        },
    )));
    let sent: Vec<_> = telemetry_pass(&mut r)
        .into_iter()
        .filter_map(|o| match o.msg {
            OutMsg::Msg(MavMessage::LOG_DATA(d)) => Some(d.count),
            _ => None,
        })
        .collect();
    assert_eq!(sent.iter().map(|c| usize::from(*c)).sum::<usize>(), 1000);
}

#[test]
fn autopilot_version_claims_ftp_only_with_a_root() {
    let caps = |ftp: bool| {
        let mut r = Rig::new();
        r.extra.ftp = ftp;
        let snap = r.extra.snapshot(r.now_s, &r.state, &r.vehicle);
        match crate::mavlink::telemetry::build(
            <::mavlink::dialects::common::AUTOPILOT_VERSION_DATA as ::mavlink::MessageData>::ID,
            &snap,
        ) {
            Some(MavMessage::AUTOPILOT_VERSION(v)) => v.capabilities.bits(),
            other => panic!("{other:?}"),
        }
    };
    assert_eq!(caps(true) & 32, 32);
    assert_eq!(caps(false) & 32, 0);
    assert_eq!(caps(true) & !32, caps(false));
}
