//! Tests of the swarm endpoint over real loopback sockets: routing by target system, broadcast,
//! telemetry from every vehicle, the broadcast token cost, datagram packing, bad system id lists.

use super::*;
use crate::mavlink::wire::Outbound;
use ::mavlink::dialects::common::*;
use std::time::Duration;

fn frame(sysid: u8, msg: &MavMessage) -> Vec<u8> {
    let h = MavHeader {
        system_id: u32::from(sysid),
        component_id: 190,
        sequence: 0,
    };
    encode(h, &crate::mavlink::wire::OutMsg::Msg(msg.clone()))
}

fn param_read(target: u8) -> MavMessage {
    MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        target_system: target,
        target_component: 1,
        param_index: 0,
        ..Default::default()
    })
}

fn wait_recv(h: &LinkHandle) -> Option<Inbound> {
    for _ in 0..200 {
        if let Some(m) = h.recv() {
            return Some(m);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    None
}

#[test]
fn frames_are_routed_by_target_system_and_every_vehicle_reaches_the_peer() {
    let ids: Vec<u8> = (1..=5).collect();
    let sw = spawn_swarm(([127, 0, 0, 1], 0).into(), &ids, None).unwrap();
    let client = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    client
        .set_read_timeout(Some(Duration::from_secs(2)))
        .unwrap();
    // Targeted: only vehicle 3 gets it.
    client
        .send_to(&frame(255, &param_read(3)), sw.local_addr)
        .unwrap();
    let got = wait_recv(&sw.handles[2]).expect("vehicle 3 got its frame");
    assert_eq!(got.msg.target_system(), Some(3));
    std::thread::sleep(Duration::from_millis(50));
    for (k, h) in sw.handles.iter().enumerate() {
        assert!(h.recv().is_none(), "vehicle {} got a frame for 3", k + 1);
    }
    // Broadcast (0) and untargeted (HEARTBEAT) frames reach all five.
    client
        .send_to(&frame(255, &param_read(0)), sw.local_addr)
        .unwrap();
    for h in &sw.handles {
        assert!(wait_recv(h).is_some());
    }
    // Unknown target: foreign, dropped.
    client
        .send_to(&frame(255, &param_read(77)), sw.local_addr)
        .unwrap();
    std::thread::sleep(Duration::from_millis(50));
    assert!(sw.handles.iter().all(|h| h.recv().is_none()));
    assert_eq!(sw.handles[0].report().counters[3], 1, "one foreign frame");
    // Every vehicle's telemetry goes to the peer, with its own system id.
    for h in &sw.handles {
        h.send(Outbound::msg(
            Dest::All,
            MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()),
        ));
    }
    let mut seen = std::collections::BTreeSet::new();
    let mut buf = [0u8; 2048];
    while seen.len() < 5 {
        let (n, _) = client
            .recv_from(&mut buf)
            .expect("telemetry from every vehicle");
        let (frames, errors) = super::super::decode_datagram(&buf[..n]);
        assert_eq!(errors, 0);
        for (h, _) in frames {
            seen.insert(h.system_id);
        }
    }
    assert_eq!(seen.into_iter().collect::<Vec<_>>(), vec![1, 2, 3, 4, 5]);
}

#[test]
fn batches_never_pass_the_datagram_size_and_keep_the_frame_order() {
    let mut b = Batches::default();
    let a: SocketAddr = ([127, 0, 0, 1], 9).into();
    let mut sent = Vec::new();
    for k in 0..100u8 {
        if let Some(d) = b.add(a, &[k; 50]) {
            sent.push(d);
        }
    }
    sent.extend(b.drain().map(|(_, d)| d));
    assert!(sent.iter().all(|d| d.len() <= MAX_DATAGRAM_BYTES));
    let all: Vec<u8> = sent.concat();
    assert_eq!(all.len(), 5000);
    assert!(all.chunks(50).enumerate().all(|(k, c)| c[0] == k as u8));
    assert_eq!(b.drain().count(), 0);
}

#[test]
fn a_broadcast_flood_costs_a_token_per_vehicle_reached() {
    let ids: Vec<u8> = (1..=4).collect();
    let sw = spawn_swarm(([127, 0, 0, 1], 0).into(), &ids, None).unwrap();
    let client = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    // 4 x 500 tokens of burst: 2000 deliveries, i.e. 500 broadcast frames, then drops.
    let one = frame(255, &param_read(0));
    let packed = one.repeat(crate::mavlink::transport::limits::MAX_FRAMES_PER_DATAGRAM);
    for _ in 0..40 {
        client.send_to(&packed, sw.local_addr).unwrap();
    }
    std::thread::sleep(Duration::from_millis(300));
    let report = sw.handles[0].report();
    let delivered: u64 = sw.handles.iter().map(|h| h.report().counters[1]).sum();
    assert!(report.rate_limited > 0, "{report:?}");
    // Burst plus what refilled during the test (2000 tokens/s), never 4 x 1280.
    assert!(delivered <= 2000 + 2000, "{delivered}");
    for h in &sw.handles {
        assert!(h.report().inbound.depth <= INBOUND_CAPACITY as u64);
    }
}

#[test]
fn bad_system_id_lists_are_refused() {
    let any: SocketAddr = ([127, 0, 0, 1], 0).into();
    assert!(spawn_swarm(any, &[], None).is_err());
    assert!(spawn_swarm(any, &[1, 1], None).is_err());
    assert!(spawn_swarm(any, &[0], None).is_err());
}
