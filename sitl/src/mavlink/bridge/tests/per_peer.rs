//! Per-link telemetry and per-peer commands: a peer's SET_MESSAGE_INTERVAL (REQUEST_DATA_STREAM is ignored)
//! changes only its own link, HEARTBEAT cannot be stopped, and only the arming peer may
//! force-disarm in flight.

// REQUEST_DATA_STREAM is deprecated in MAVLink; MAVProxy still sends it.
#![allow(deprecated)]

use super::telemetry::streams;
use super::{texts, Rig, ACCEPTED, DENIED, FAILED, GCS};
use crate::mavlink::bridge::commands::{FORCE_DISARM_DENIED_TEXT, FORCE_MAGIC};
use crate::mavlink::bridge::PeerId;
use crate::mavlink::wire::{InMsg, OutMsg, Outbound};
use ::mavlink::dialects::common::{MavCmd, MavDataStream, MavMessage, REQUEST_DATA_STREAM_DATA};
use firmware::Vec3;
use num_traits::FromPrimitive;

/// A MAVSDK-like client on the API link with the GCS's sysid/compid.
const API: PeerId = PeerId {
    endpoint: 1,
    addr: std::net::SocketAddr::V4(std::net::SocketAddrV4::new(
        std::net::Ipv4Addr::LOCALHOST,
        14540,
    )),
    sysid: 255,
    compid: 190,
};

/// A stranger on the GCS link reusing the GCS's sysid/compid from another port.
const STRANGER: PeerId = PeerId {
    endpoint: 0,
    addr: std::net::SocketAddr::V4(std::net::SocketAddrV4::new(
        std::net::Ipv4Addr::LOCALHOST,
        40000,
    )),
    sysid: 255,
    compid: 190,
};

fn command_as(r: &mut Rig, peer: &PeerId, command: MavCmd, p: [f32; 7]) -> Vec<Outbound> {
    command_retry_as(r, peer, command, p, 0)
}

/// COMMAND_LONG from `peer` with retransmission counter `confirmation`.
fn command_retry_as(
    r: &mut Rig,
    peer: &PeerId,
    command: MavCmd,
    p: [f32; 7],
    confirmation: u8,
) -> Vec<Outbound> {
    r.command_as(peer, command, p, confirmation)
}

/// (command, result) of the COMMAND_ACKs in `out`, checking they go to `peer` only.
fn acks_to(out: &[Outbound], peer: &PeerId) -> Vec<(u16, u8)> {
    out.iter()
        .filter_map(|o| match o.msg {
            OutMsg::Ack {
                command, result, ..
            } => {
                assert_eq!(
                    o.dest,
                    crate::mavlink::wire::Dest::Peer(peer.endpoint, peer.addr)
                );
                Some((command, result))
            }
            _ => None,
        })
        .collect()
}

const INTERVAL: MavCmd = MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL;

#[test]
fn an_interval_change_on_one_link_leaves_the_other_link_alone() {
    let mut r = Rig::new();
    // The API client stops ATTITUDE on its link, and asks for LOCAL_POSITION_NED at 2 Hz.
    let out = command_as(
        &mut r,
        &API,
        INTERVAL,
        [30.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    assert_eq!(acks_to(&out, &API), vec![(511, ACCEPTED)]);
    let out = command_as(&mut r, &API, INTERVAL, [32.0, 5e5, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(acks_to(&out, &API), vec![(511, ACCEPTED)]);
    let [gcs, api] = streams(&mut r, 4.0);
    assert_eq!(
        gcs.get(&30),
        Some(&60),
        "GCS keeps ATTITUDE at 15 Hz (PX4 Normal)"
    );
    assert_eq!(api.get(&30), None, "API has no ATTITUDE");
    assert_eq!(
        gcs.get(&32),
        Some(&4),
        "GCS keeps LOCAL_POSITION_NED at 1 Hz"
    );
    // Due at t0 + 0.5 k s, k = 0..=8 (t0 = the request's time, the window ends at t0 + 4 s).
    assert_eq!(api.get(&32), Some(&9));
    assert_eq!((gcs.get(&0), api.get(&0)), (Some(&4), Some(&4)));
    // REQUEST_DATA_STREAM "all, stop" changes nothing on either link (PX4 ignores it).
    r.send(InMsg::Msg(MavMessage::REQUEST_DATA_STREAM(
        REQUEST_DATA_STREAM_DATA {
            req_message_rate: 0,
            target_system: 1,
            target_component: 1,
            req_stream_id: MavDataStream::MAV_DATA_STREAM_ALL,
            start_stop: 0,
        },
    )));
    let [gcs, api] = streams(&mut r, 2.0);
    assert_eq!(gcs.get(&33), Some(&10));
    assert_eq!(api.get(&33), Some(&100));
    assert_eq!((gcs.get(&0), api.get(&0)), (Some(&2), Some(&2)));
    assert_eq!(
        r.bridge.scheduler(0).unwrap().interval_s(30),
        Some(1.0 / 15.0)
    );
    assert_eq!(r.bridge.scheduler(1).unwrap().interval_s(33), Some(0.02));
}

#[test]
fn no_peer_can_stop_heartbeat() {
    let mut r = Rig::new();
    for peer in [GCS, API, STRANGER] {
        for iv in [-1.0, 0.0, 1e7] {
            let out = command_as(&mut r, &peer, INTERVAL, [0.0, iv, 0.0, 0.0, 0.0, 0.0, 0.0]);
            assert_eq!(acks_to(&out, &peer), vec![(511, FAILED)]);
        }
        // No REQUEST_DATA_STREAM id reaches HEARTBEAT either.
        for id in [0u8, 1, 2, 3, 4, 6, 10, 11, 12].map(MavDataStream::from_u8) {
            r.send_as(
                &peer,
                InMsg::Msg(MavMessage::REQUEST_DATA_STREAM(REQUEST_DATA_STREAM_DATA {
                    req_message_rate: 0,
                    target_system: 1,
                    target_component: 1,
                    req_stream_id: id.unwrap(),
                    start_stop: 0,
                })),
            );
        }
    }
    // A link number the bridge does not know fails, not a panic.
    let ghost = PeerId { endpoint: 7, ..API };
    let out = command_as(
        &mut r,
        &ghost,
        INTERVAL,
        [30.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    assert_eq!(acks_to(&out, &ghost), vec![(511, FAILED)]);
    let [gcs, api] = streams(&mut r, 5.0);
    assert_eq!((gcs.get(&0), api.get(&0)), (Some(&5), Some(&5)));
}

/// Arm from `armer`, then put the vehicle 5 m up, climbing: not landed.
fn flying(armer: &PeerId) -> Rig {
    let mut r = Rig::new();
    r.step();
    let arm = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let out = command_as(&mut r, armer, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, arm);
    assert_eq!(acks_to(&out, armer), vec![(400, ACCEPTED)]);
    assert_eq!(r.bridge.armed_by, Some(*armer));
    r.state.pos_ned_m = Vec3::new(0.0, 0.0, -5.0);
    r.state.vel_ned_m_s = Vec3::new(0.0, 0.0, -1.0);
    r.sensors.alt_above_ground_m = Some(5.0);
    for _ in 0..10 {
        r.now_s += 0.01;
        r.step();
    }
    assert!(r.vehicle.commander().armed() && !r.vehicle.commander().landed());
    r
}

const FORCE_DISARM: [f32; 7] = [0.0, FORCE_MAGIC, 0.0, 0.0, 0.0, 0.0, 0.0];

#[test]
fn force_disarm_in_flight_from_a_stranger_is_denied_and_the_vehicle_stays_armed() {
    for other in [STRANGER, API] {
        let mut r = flying(&GCS);
        // First as a "retransmission" (confirmation 1, the GCS's ids, the command id of the
        // GCS's ACCEPTED ARM): the GCS's stored result is the GCS's only, so this is executed
        // and judged as the stranger's own command, not acknowledged ACCEPTED.
        for confirmation in [1, 0] {
            let out = command_retry_as(
                &mut r,
                &other,
                MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                FORCE_DISARM,
                confirmation,
            );
            assert_eq!(acks_to(&out, &other), vec![(400, DENIED)], "{other:?}");
            assert!(texts(&out)
                .iter()
                .any(|(_, t)| t == FORCE_DISARM_DENIED_TEXT));
            assert!(r.vehicle.commander().armed());
            assert_eq!(r.bridge.armed_by, Some(GCS));
        }
    }
}

#[test]
fn force_disarm_in_flight_from_the_arming_peer_is_accepted() {
    let mut r = flying(&API);
    let out = command_as(
        &mut r,
        &API,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        FORCE_DISARM,
    );
    assert_eq!(acks_to(&out, &API), vec![(400, ACCEPTED)]);
    assert!(!r.vehicle.commander().armed());
    assert_eq!(r.bridge.armed_by, None);
}

#[test]
fn force_disarm_in_flight_on_a_signed_link_is_accepted_from_any_key_holder() {
    let mut r = flying(&GCS);
    r.link_is_signed = true;
    let out = command_as(
        &mut r,
        &STRANGER,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        FORCE_DISARM,
    );
    assert_eq!(acks_to(&out, &STRANGER), vec![(400, ACCEPTED)]);
    assert!(!r.vehicle.commander().armed());
}

#[test]
fn on_the_ground_anyone_may_disarm_and_the_next_armer_is_remembered() {
    let mut r = Rig::new();
    r.step();
    let arm = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    command_as(&mut r, &GCS, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, arm);
    r.step();
    assert!(r.vehicle.commander().landed());
    let out = command_as(
        &mut r,
        &STRANGER,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        FORCE_DISARM,
    );
    assert_eq!(acks_to(&out, &STRANGER), vec![(400, ACCEPTED)]);
    assert!(!r.vehicle.commander().armed());
    assert_eq!(r.bridge.armed_by, None);
    command_as(&mut r, &API, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, arm);
    assert_eq!(r.bridge.armed_by, Some(API));
}
