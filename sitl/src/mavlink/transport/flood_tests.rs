//! The receive path under floods, without sockets: 64 KB datagrams of PARAM_REQUEST_LISTs, a
//! source-port churn, foreign frames.

use super::limits::{MAX_FRAMES_PER_DATAGRAM, PEER_BURST, PEER_RATE_HZ};
use super::peers::{PeerTable, MAX_PEERS};
use super::queues::{BoundedQueue, OutQueues, Overflow, INBOUND_CAPACITY};
use super::{encode, Link, LinkStats};
use crate::mavlink::wire::OutMsg;
use ::mavlink::dialects::common::{MavMessage, HEARTBEAT_DATA, PARAM_REQUEST_LIST_DATA};
use ::mavlink::MavHeader;
use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::Instant;
use tokio::sync::Notify;

const GCS: u16 = 14550;

fn link() -> Link {
    Link {
        system_id: 1,
        inbound: Arc::new(BoundedQueue::new(INBOUND_CAPACITY, Overflow::DropNewest)),
        outbound: Arc::new(OutQueues::default()),
        wake: Arc::new(Notify::new()),
        peers: Arc::new(Mutex::new(vec![PeerTable::new(addr(GCS))])),
        stats: Arc::new(LinkStats::default()),
        start: Instant::now(),
        signing: Arc::new(crate::mavlink::signing::LinkSigning::disabled()),
        tlog: None,
    }
}

fn addr(port: u16) -> SocketAddr {
    ([127, 0, 0, 1], port).into()
}

fn frame(msg: MavMessage) -> Vec<u8> {
    let h = MavHeader {
        system_id: 255,
        component_id: 190,
        sequence: 0,
    };
    encode(h, &OutMsg::Msg(msg))
}

fn request_list(target_system: u8) -> Vec<u8> {
    frame(MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system,
        target_component: 1,
    }))
}

/// As many frames as fit in one 64 KB UDP datagram (65,507 bytes).
fn packed(one: &[u8]) -> (Vec<u8>, usize) {
    let n = 65_507 / one.len();
    (one.repeat(n), n)
}

#[test]
fn a_64_kb_datagram_of_param_request_lists_stays_under_every_bound() {
    let l = link();
    let (d, n) = packed(&request_list(1));
    assert!(n > 4000, "{n}");
    l.receive(0, addr(40_000), &d);
    assert_eq!(l.inbound.len(), MAX_FRAMES_PER_DATAGRAM);
    let capped = l.stats.frames_capped.load(Ordering::Relaxed);
    assert_eq!(capped, (n - MAX_FRAMES_PER_DATAGRAM) as u64);
    for _ in 0..99 {
        l.receive(0, addr(40_000), &d);
        assert!(l.inbound.len() <= INBOUND_CAPACITY);
    }
    let passed = l.stats.frames_rx.load(Ordering::Relaxed);
    // One bucket (the burst) plus the rate over the time it took passes, the rest is limited.
    let bound = PEER_BURST + PEER_RATE_HZ * l.now_s() + 1.0;
    assert!((passed as f64) <= bound, "{passed} > {bound}");
    assert_eq!(
        l.stats.rate_limited.load(Ordering::Relaxed),
        100 * MAX_FRAMES_PER_DATAGRAM as u64 - passed
    );
    assert_eq!(l.inbound.len() as u64, passed);
    assert!(l.inbound.snapshot().high_water <= INBOUND_CAPACITY as u64);
}

#[test]
fn foreign_frames_adopt_nobody_and_a_churn_cannot_push_out_a_gcs() {
    let l = link();
    // Addressed to system 7: counted as foreign, sender not adopted.
    l.receive(0, addr(50_000), &request_list(7));
    assert_eq!(l.stats.foreign.load(Ordering::Relaxed), 1);
    assert_eq!(l.peers.lock().unwrap()[0].len(), 1);
    // A GCS on another port with heartbeats.
    let hb = frame(MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()));
    l.receive(0, addr(41_000), &hb);
    for k in 0..2000u16 {
        l.receive(0, addr(20_000 + k), &hb);
        if k % 200 == 0 {
            l.receive(0, addr(41_000), &hb);
        }
    }
    let mut tables = l.peers.lock().unwrap();
    let t = &mut tables[0];
    assert_eq!(t.len(), MAX_PEERS);
    let targets = t.targets(l.now_s());
    assert!(targets.contains(&addr(41_000)));
    assert!(targets.contains(&addr(GCS)));
    assert!(t.counters.refused >= 2000 - MAX_PEERS as u64);
    assert_eq!(
        l.stats.refused_frames.load(Ordering::Relaxed),
        t.counters.refused
    );
}

#[test]
fn every_valid_frame_in_goes_to_the_tlog_garbage_does_not() {
    let dir = tempfile::tempdir().unwrap();
    let tlog = Arc::new(crate::storage::tlog::Tlog::start(dir.path().to_path_buf()).unwrap());
    let mut l = link();
    l.tlog = Some(tlog.clone());
    let hb = frame(MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()));
    let foreign = request_list(7);
    let mut d = hb.clone();
    d.extend_from_slice(b"garbage!");
    d.extend_from_slice(&foreign);
    l.receive(0, addr(41_000), &d);
    let path = tlog.current_path();
    drop(l);
    drop(tlog);
    let b = std::fs::read(path).unwrap();
    // Heartbeat and the foreign frame (both valid on the wire), each after its 8-byte timestamp.
    assert_eq!(b.len(), 8 + hb.len() + 8 + foreign.len());
    assert_eq!(&b[8..8 + hb.len()], &hb[..]);
    assert_eq!(&b[16 + hb.len()..], &foreign[..]);
}
