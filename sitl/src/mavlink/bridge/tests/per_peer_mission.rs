//! Mission transfers keyed by (endpoint, UDP address, sysid, compid): a second uploader is
//! DENIED without disturbing the first, downloads read the stored mission during an upload, and
//! a client that repeats MISSION_COUNT without items cannot hold the upload lock.

use super::mission::item;
use super::{Rig, GCS};
use crate::mavlink::bridge::PeerId;
use crate::mavlink::mission::{MAX_RETRIES, RETRY_S, STALL_PENALTY_S};
use crate::mavlink::wire::{Dest, InMsg, OutMsg, Outbound};
use ::mavlink::dialects::common::{
    MavCmd, MavMessage, MavMissionResult, MavMissionType, MISSION_ACK_DATA, MISSION_COUNT_DATA,
    MISSION_REQUEST_INT_DATA, MISSION_REQUEST_LIST_DATA,
};

/// Another client on the GCS link with the GCS's sysid/compid, from another port.
const OTHER: PeerId = PeerId {
    endpoint: 0,
    addr: std::net::SocketAddr::V4(std::net::SocketAddrV4::new(
        std::net::Ipv4Addr::LOCALHOST,
        40000,
    )),
    sysid: 255,
    compid: 190,
};

fn count(n: u16) -> InMsg {
    InMsg::Msg(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: n,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    }))
}

/// The messages in `out` addressed to `peer` alone.
fn to(out: &[Outbound], peer: &PeerId) -> Vec<MavMessage> {
    out.iter()
        .filter(|o| o.dest == Dest::Peer(peer.endpoint, peer.addr))
        .filter_map(|o| match &o.msg {
            OutMsg::Msg(m) => Some(m.clone()),
            OutMsg::Ack { .. } => None,
        })
        .collect()
}

fn ack_result(m: &[MavMessage]) -> Option<MavMissionResult> {
    m.iter().find_map(|m| match m {
        MavMessage::MISSION_ACK(a) => Some(a.mavtype),
        _ => None,
    })
}

fn requested(m: &[MavMessage]) -> Option<u16> {
    m.iter().find_map(|m| match m {
        MavMessage::MISSION_REQUEST_INT(q) => Some(q.seq),
        _ => None,
    })
}

fn latlon(r: &Rig) -> (i32, i32) {
    let o = r.bridge.origin;
    (
        (o.lat_deg * 1e7).round() as i32,
        (o.lon_deg * 1e7).round() as i32,
    )
}

/// Upload a takeoff and one waypoint from `peer`, checking every step; the ACK's opaque id.
fn upload(r: &mut Rig, peer: &PeerId, north_1e7: i32) -> u32 {
    let (lat, lon) = latlon(r);
    let out = r.send_as(peer, count(2));
    assert_eq!(requested(&to(&out, peer)), Some(0));
    let out = r.send_as(peer, item(0, MavCmd::MAV_CMD_NAV_TAKEOFF, 0, 0, 5.0));
    assert_eq!(requested(&to(&out, peer)), Some(1));
    let out = r.send_as(
        peer,
        item(1, MavCmd::MAV_CMD_NAV_WAYPOINT, lat + north_1e7, lon, 5.0),
    );
    match &to(&out, peer)[..] {
        [MavMessage::MISSION_ACK(a)] => {
            assert_eq!(a.mavtype, MavMissionResult::MAV_MISSION_ACCEPTED);
            a.opaque_id
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_second_uploader_is_denied_and_the_first_upload_completes() {
    let mut r = Rig::new();
    r.step();
    let (lat, lon) = latlon(&r);
    let out = r.send(count(2));
    assert_eq!(requested(&to(&out, &GCS)), Some(0));
    let out = r.send(item(0, MavCmd::MAV_CMD_NAV_TAKEOFF, 0, 0, 5.0));
    assert_eq!(requested(&to(&out, &GCS)), Some(1));
    // The other client (same sysid/compid, other port) tries to take over.
    let out = r.send_as(&OTHER, count(1));
    assert_eq!(
        ack_result(&to(&out, &OTHER)),
        Some(MavMissionResult::MAV_MISSION_DENIED)
    );
    assert!(to(&out, &GCS).is_empty(), "the uploader hears nothing");
    // Its item and its cancel do not touch the upload.
    let out = r.send_as(&OTHER, item(1, MavCmd::MAV_CMD_NAV_WAYPOINT, lat, lon, 9.0));
    assert!(to(&out, &GCS).is_empty());
    r.send_as(
        &OTHER,
        InMsg::Msg(MavMessage::MISSION_ACK(MISSION_ACK_DATA {
            target_system: 1,
            target_component: 1,
            mavtype: MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
            ..Default::default()
        })),
    );
    assert!(r.bridge.mission.uploading());
    let out = r.send(item(1, MavCmd::MAV_CMD_NAV_WAYPOINT, lat + 899, lon, 5.0));
    assert_eq!(
        ack_result(&to(&out, &GCS)),
        Some(MavMissionResult::MAV_MISSION_ACCEPTED)
    );
    assert_eq!(r.vehicle.mission().len(), 2);
    assert_eq!(r.bridge.mission.stored()[1].x, lat + 899);
    assert_eq!(r.bridge.mission.stored()[1].z, 5.0);
}

#[test]
fn a_download_during_someone_elses_upload_reads_the_stored_mission() {
    let mut r = Rig::new();
    r.step();
    let opaque_id = upload(&mut r, &GCS, 899);
    // The GCS starts a new upload; the other client downloads meanwhile.
    r.send(count(3));
    let out = r.send_as(
        &OTHER,
        InMsg::Msg(MavMessage::MISSION_REQUEST_LIST(
            MISSION_REQUEST_LIST_DATA {
                target_system: 1,
                target_component: 1,
                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            },
        )),
    );
    assert!(matches!(&to(&out, &OTHER)[..],
        [MavMessage::MISSION_COUNT(c)] if c.count == 2 && c.opaque_id == opaque_id));
    for seq in 0..2 {
        let out = r.send_as(
            &OTHER,
            InMsg::Msg(MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq,
                target_system: 1,
                target_component: 1,
                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            })),
        );
        assert!(matches!(&to(&out, &OTHER)[..],
            [MavMessage::MISSION_ITEM_INT(i)] if i.seq == seq));
    }
    // The GCS's upload is still there and goes on.
    assert!(r.bridge.mission.uploading());
    let out = r.send(item(0, MavCmd::MAV_CMD_NAV_TAKEOFF, 0, 0, 5.0));
    assert_eq!(requested(&to(&out, &GCS)), Some(1));
}

#[test]
fn a_client_repeating_count_cannot_lock_out_a_legitimate_uploader() {
    let mut r = Rig::new();
    r.step();
    let t0 = r.now_s;
    let mut legit_done_at = None;
    let mut denied = 0;
    // The stranger repeats COUNT once a second from t = 1 s, forever, and never sends an item;
    // from t = 1.25 s the GCS retries its upload every 0.5 s until it is accepted.
    let dt = 0.01;
    for k in 1..=2000 {
        r.now_s = t0 + f64::from(k) * dt;
        if k % 100 == 0 {
            r.send_as(&OTHER, count(5));
        }
        if legit_done_at.is_none() && k > 100 && k % 50 == 25 {
            let out = r.send(count(2));
            if ack_result(&to(&out, &GCS)) == Some(MavMissionResult::MAV_MISSION_DENIED) {
                denied += 1;
            } else {
                let (lat, lon) = latlon(&r);
                assert_eq!(requested(&to(&out, &GCS)), Some(0));
                r.send(item(0, MavCmd::MAV_CMD_NAV_TAKEOFF, 0, 0, 5.0));
                let out = r.send(item(1, MavCmd::MAV_CMD_NAV_WAYPOINT, lat + 899, lon, 5.0));
                assert_eq!(
                    ack_result(&to(&out, &GCS)),
                    Some(MavMissionResult::MAV_MISSION_ACCEPTED)
                );
                legit_done_at = Some(r.now_s - t0);
            }
        }
        r.bridge.mission_tick(r.now_s, &mut r.vehicle);
        r.bridge.out.clear();
    }
    // The stranger held the lock from t = 1 s; it loses it after its retry budget.
    let budget_s = RETRY_S * f64::from(MAX_RETRIES + 1);
    let done = legit_done_at.expect("the legitimate upload never got in");
    assert!(done <= 1.0 + budget_s + 0.5 + 1e-6, "accepted at {done} s");
    assert!(denied >= 1, "the stranger really held the lock");
    assert_eq!(r.vehicle.mission().len(), 2);
}

#[test]
fn a_stalled_partner_expires_even_if_it_repeats_count_faster_than_the_retry_timer() {
    let mut r = Rig::new();
    r.step();
    let t0 = r.now_s;
    let mut expired_at = None;
    for k in 1..=400 {
        r.now_s = t0 + f64::from(k) * 0.01;
        if k % 20 == 0 {
            // Every 0.2 s: faster than RETRY_S, so the retry timer alone never fires.
            r.send_as(&OTHER, count(5));
        }
        r.bridge.mission_tick(r.now_s, &mut r.vehicle);
        r.bridge.out.clear();
        if expired_at.is_none() && k > 20 && !r.bridge.mission.uploading() {
            expired_at = Some(r.now_s - t0);
        }
    }
    let at = expired_at.expect("the stalled upload never expired");
    assert!(
        at <= 0.2 * f64::from(MAX_RETRIES + 2) + 1e-6,
        "expired at {at} s"
    );
    // While penalised its COUNTs are denied, so the lock stays free for others...
    let out = r.send_as(&OTHER, count(5));
    assert!(r.now_s - t0 - at < STALL_PENALTY_S);
    assert_eq!(
        ack_result(&to(&out, &OTHER)),
        Some(MavMissionResult::MAV_MISSION_DENIED)
    );
    assert!(!r.bridge.mission.uploading());
    // ...and a legitimate upload goes through.
    let opaque_id = upload(&mut r, &GCS, 899);
    assert_eq!(r.vehicle.mission().opaque_id(), opaque_id);
    // After the penalty the stranger may upload again (it is not banned for ever).
    r.now_s += STALL_PENALTY_S;
    let out = r.send_as(&OTHER, count(5));
    assert_eq!(requested(&to(&out, &OTHER)), Some(0));
}
