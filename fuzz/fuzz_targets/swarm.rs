//! The swarm router (`octolink sitl --swarm`) fed datagrams from four peers: CRC-valid frames of
//! every message id, packed up to 46 to a datagram (beyond the 32-frame cap), or raw bytes.
//!
//! Input: records `[ctl, id_lo, id_hi, len, payload[len]...]`. `ctl` bits 0-1: the peer
//! (127.0.0.1:40000+k); bit 2: the payload is the datagram itself (raw bytes, no framing); bits
//! 3-6: the frame is packed 1 + 3 v times into the datagram; bit 7: MAVLink 1. The payload
//! carries the target system, so the fuzzer addresses any vehicle, none, or a foreign one.
//!
//! Checked after every datagram: no panic; each vehicle's queue holds only frames for its own
//! system id or broadcast (target 0 / none); no more targeted frames are delivered than the
//! datagram carried; a broadcast reaches each vehicle at most once per frame; every datagram is
//! counted.
#![no_main]
use libfuzzer_sys::fuzz_target;
use sitl::mavlink::transport::swarm::SwarmRouter;
use std::net::SocketAddr;
use std::sync::atomic::Ordering;

/// The vehicles: seven contiguous ids and one far away (the sysid map is not an offset).
const IDS: [u8; 8] = [1, 2, 3, 4, 5, 6, 7, 200];

fuzz_target!(|data: &[u8]| {
    let local: SocketAddr = ([127, 0, 0, 1], 14550).into();
    let Ok((router, handles)) = SwarmRouter::new(&IDS, local, None) else {
        panic!("the fixed id list is valid");
    };
    let ids = octolink_fuzz::all_ids();
    let mut rest = data;
    let mut seq: u8 = 0;
    let mut datagrams = 0u64;
    while rest.len() >= 4 {
        let ctl = rest[0];
        let raw_id = u16::from_le_bytes([rest[1], rest[2]]);
        let len = usize::from(rest[3]).min(rest.len() - 4);
        let payload = &rest[4..4 + len];
        rest = &rest[4 + len..];
        let peer: SocketAddr = ([127, 0, 0, 1], 40000 + u16::from(ctl & 3)).into();
        let copies = 1 + 3 * usize::from((ctl >> 3) & 0x0f);
        let datagram = if ctl & 4 != 0 {
            payload.to_vec()
        } else {
            let id = if ids.contains(&u32::from(raw_id)) {
                u32::from(raw_id)
            } else {
                ids[usize::from(raw_id) % ids.len()]
            };
            let v1 = ctl & 0x80 != 0 && id <= 255;
            let mut d = Vec::new();
            for _ in 0..copies {
                seq = seq.wrapping_add(1);
                d.extend(octolink_fuzz::frame(v1, seq, 255, 190, id, payload));
            }
            d
        };
        router.receive(peer, &datagram);
        datagrams += 1;
        let frames_in = copies.min(32);
        let mut targeted = 0;
        for (k, h) in handles.iter().enumerate() {
            let mut broadcast = 0;
            while let Some(m) = h.recv() {
                match m.msg.target_system() {
                    None | Some(0) => broadcast += 1,
                    Some(t) => {
                        assert_eq!(t, IDS[k], "vehicle {} got a frame for {t}", IDS[k]);
                        targeted += 1;
                    }
                }
                assert_eq!(m.peer, peer);
            }
            // Raw bytes may hold up to 32 frames of their own.
            assert!(broadcast <= 32, "{broadcast} broadcast frames from one datagram");
        }
        assert!(targeted <= 32 && (ctl & 4 != 0 || targeted <= frames_in));
    }
    let stats = &handles[0].stats;
    assert_eq!(stats.datagrams_rx.load(Ordering::Relaxed), datagrams);
    // The guard contains a decoder panic; the fuzzer must still see it as a bug.
    assert_eq!(stats.decode_panics.load(Ordering::Relaxed), 0);
});
