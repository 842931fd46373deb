//! The MAVLink transport: PX4 SITL's UDP endpoints, peers, framing and drop counters.
//!
//! Each endpoint binds a UDP port and starts out sending to a default remote (PX4 SITL layout:
//! GCS binds 18570+i and sends to 14550; API binds 14580+i and sends to 14540+i). A peer that
//! sends a valid MAVLink frame addressed to this system (or broadcast) is adopted and receives
//! everything the endpoint sends afterwards, so several clients can share one link
//! ([`peers`]: bounded table, expiry, no churn). MAVLink 1 and 2 frames are accepted; we always
//! send MAVLink 2. Datagrams without one valid frame, frames that fail to parse, frames beyond
//! [`limits::MAX_FRAMES_PER_DATAGRAM`], frames addressed to another system and frames beyond a
//! peer's rate ([`limits`]) are counted and dropped. The link runs on a tokio runtime of its own
//! thread, so a flood of garbage never touches the simulation loop's period; it talks to the loop
//! through bounded queues ([`queues`]). Every bound is in `docs/security-bounds.md`. This module
//! knows MAVLink framing only; what messages mean is in `bridge`. May use
//! [`crate::mavlink::wire`] (the message types it carries) and the `mavlink` crate.

use crate::mavlink::wire::{Dest, InMsg, Inbound, OutMsg, Outbound, UndecodedItem};
// MISSION_ITEM is deprecated, but still sent by older ground stations.
#[allow(deprecated)]
use ::mavlink::dialects::common::MISSION_ITEM_DATA;
use ::mavlink::dialects::common::{
    MavMessage, COMMAND_ACK_DATA, COMMAND_INT_DATA, COMMAND_LONG_DATA, MISSION_ITEM_INT_DATA,
};
use ::mavlink::{MavHeader, Message, MessageData};
use peers::PeerTable;
use queues::{BoundedQueue, OutQueues, Overflow, INBOUND_CAPACITY};
use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::Instant;
use tokio::net::UdpSocket;
use tokio::sync::Notify;

pub mod limits;
pub mod peers;
pub mod queues;
pub mod stats;

pub use stats::{LinkReport, LinkStats};

/// One UDP endpoint of a vehicle.
#[derive(Clone, Debug)]
pub struct EndpointConfig {
    /// Short name for logs ("gcs", "api").
    pub name: &'static str,
    /// Local address to bind, e.g. 0.0.0.0:18570.
    pub bind: SocketAddr,
    /// Where to send before any peer has spoken, e.g. 127.0.0.1:14550.
    pub default_remote: SocketAddr,
}

/// The simulation side of a vehicle's links.
pub struct LinkHandle {
    /// Decoded inbound messages, drained by the simulation loop each tick (bounded).
    inbound: Arc<BoundedQueue<Inbound>>,
    /// Outbound lanes (bounded); the link thread is woken by `wake`.
    outbound: Arc<OutQueues>,
    wake: Arc<Notify>,
    peers: Arc<Mutex<Vec<PeerTable>>>,
    /// Counters.
    pub stats: Arc<LinkStats>,
    /// Actually bound local addresses, in config order (port 0 resolved).
    pub local_addrs: Vec<SocketAddr>,
}

impl LinkHandle {
    /// The oldest inbound message, if any; never blocks.
    pub fn recv(&self) -> Option<Inbound> {
        self.inbound.pop()
    }

    /// Queue `o` for sending (replies lane or telemetry lane); never blocks.
    pub fn send(&self, o: Outbound) {
        self.outbound.push(o);
        self.wake.notify_one();
    }

    /// Free room in the replies lane now, messages.
    pub fn reply_room(&self) -> usize {
        let q = &self.outbound.replies;
        q.capacity().saturating_sub(q.len())
    }

    /// Counters, queue depths and peer tables now.
    pub fn report(&self) -> LinkReport {
        stats::report(&self.stats, &self.inbound, &self.outbound, &self.peers)
    }
}

/// MAVLink ids and CRC extras of the messages handled by raw bytes.
const COMMAND_INT_ID: u32 = COMMAND_INT_DATA::ID;
const COMMAND_LONG_ID: u32 = COMMAND_LONG_DATA::ID;
const COMMAND_ACK_ID: u32 = COMMAND_ACK_DATA::ID;
const COMMAND_ACK_CRC_EXTRA: u8 = COMMAND_ACK_DATA::EXTRA_CRC;
#[allow(deprecated)]
const MISSION_ITEM_ID: u32 = MISSION_ITEM_DATA::ID;
const MISSION_ITEM_INT_ID: u32 = MISSION_ITEM_INT_DATA::ID;

/// Decode every valid MAVLink 1/2 frame in `datagram`. Returns the frames and how many frame-level
/// errors were seen; a non-empty datagram that yields no frame counts as one error.
pub fn decode_datagram(datagram: &[u8]) -> (Vec<(MavHeader, InMsg)>, u64) {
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
                let mut p = [0u8; 35];
                let n = raw.payload().len().min(35);
                p[..n].copy_from_slice(&raw.payload()[..n]);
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
                let mut p = [0u8; 38];
                let n = raw.payload().len().min(38);
                p[..n].copy_from_slice(&raw.payload()[..n]);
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
    if frames.is_empty() && errors == 0 && !datagram.is_empty() {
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
            frame.extend_from_slice(&id[..3]);
            frame.extend_from_slice(&payload);
            let crc = ::mavlink::calculate_crc(&frame[1..], COMMAND_ACK_CRC_EXTRA);
            frame.extend_from_slice(&crc.to_le_bytes());
            frame
        }
    }
}

/// Bind all endpoints and start the link thread. `system_id` is the vehicle's; frames whose
/// target_system is neither 0 nor `system_id` are counted as foreign and dropped.
pub fn spawn(endpoints: Vec<EndpointConfig>, system_id: u8) -> std::io::Result<LinkHandle> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    let mut sockets = Vec::new();
    for ep in &endpoints {
        let std_sock = std::net::UdpSocket::bind(ep.bind).map_err(|e| {
            std::io::Error::new(
                e.kind(),
                format!("cannot bind {} link on {}: {e}", ep.name, ep.bind),
            )
        })?;
        std_sock.set_nonblocking(true)?;
        sockets.push(std_sock);
    }
    let local_addrs = sockets
        .iter()
        .map(|s| s.local_addr())
        .collect::<Result<Vec<_>, _>>()?;
    let link = Link {
        system_id,
        inbound: Arc::new(BoundedQueue::new(INBOUND_CAPACITY, Overflow::DropNewest)),
        outbound: Arc::new(OutQueues::default()),
        wake: Arc::new(Notify::new()),
        peers: Arc::new(Mutex::new(
            endpoints
                .iter()
                .map(|e| PeerTable::new(e.default_remote))
                .collect(),
        )),
        stats: Arc::new(LinkStats::default()),
        start: Instant::now(),
    };
    let handle = LinkHandle {
        inbound: link.inbound.clone(),
        outbound: link.outbound.clone(),
        wake: link.wake.clone(),
        peers: link.peers.clone(),
        stats: link.stats.clone(),
        local_addrs,
    };
    std::thread::Builder::new()
        .name(format!("mavlink-sys{system_id}"))
        .spawn(move || {
            rt.block_on(async move {
                let mut socks = Vec::new();
                for s in sockets {
                    match UdpSocket::from_std(s) {
                        Ok(s) => socks.push(Arc::new(s)),
                        Err(e) => {
                            tracing::error!("link socket: {e}");
                            return;
                        }
                    }
                }
                run_link(socks, Arc::new(link)).await;
            })
        })?;
    Ok(handle)
}

/// What the link thread shares between its receive tasks and its send loop.
struct Link {
    system_id: u8,
    inbound: Arc<BoundedQueue<Inbound>>,
    outbound: Arc<OutQueues>,
    wake: Arc<Notify>,
    peers: Arc<Mutex<Vec<PeerTable>>>,
    stats: Arc<LinkStats>,
    start: Instant,
}

impl Link {
    fn now_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    /// One datagram from `peer` on endpoint `i`: decode, cap, filter, admit, rate-limit, queue.
    fn receive(&self, i: usize, peer: SocketAddr, datagram: &[u8]) {
        let stats = &self.stats;
        stats.datagrams_rx.fetch_add(1, Ordering::Relaxed);
        let (mut frames, errors) = decode_datagram(datagram);
        stats.malformed.fetch_add(errors, Ordering::Relaxed);
        let excess = limits::cap_frames(&mut frames);
        stats.frames_capped.fetch_add(excess, Ordering::Relaxed);
        let before = frames.len();
        frames.retain(|(_, m)| {
            m.target_system()
                .is_none_or(|t| t == 0 || t == self.system_id)
        });
        stats
            .foreign
            .fetch_add((before - frames.len()) as u64, Ordering::Relaxed);
        if frames.is_empty() {
            return;
        }
        let heartbeat = frames
            .iter()
            .any(|(_, m)| matches!(m, InMsg::Msg(MavMessage::HEARTBEAT(_))));
        let now_s = self.now_s();
        let Ok(mut tables) = self.peers.lock() else {
            return;
        };
        let Some(p) = tables
            .get_mut(i)
            .and_then(|t| t.admit(peer, now_s, heartbeat))
        else {
            stats
                .refused_frames
                .fetch_add(frames.len() as u64, Ordering::Relaxed);
            return;
        };
        for (header, msg) in frames {
            if !p.bucket.allow(now_s) {
                stats.rate_limited.fetch_add(1, Ordering::Relaxed);
                continue;
            }
            stats.frames_rx.fetch_add(1, Ordering::Relaxed);
            self.inbound.push(Inbound {
                endpoint: i,
                peer,
                header,
                msg,
            });
        }
    }

    /// Where `dest` reaches now: (endpoint, address) pairs of live peers.
    fn targets(&self, dest: Dest) -> Vec<(usize, SocketAddr)> {
        let now_s = self.now_s();
        let Ok(mut tables) = self.peers.lock() else {
            return Vec::new();
        };
        match dest {
            Dest::All => tables
                .iter_mut()
                .enumerate()
                .flat_map(|(i, t)| t.targets(now_s).into_iter().map(move |a| (i, a)))
                .collect(),
            Dest::Endpoint(i) => tables
                .get_mut(i)
                .map(|t| t.targets(now_s).into_iter().map(|a| (i, a)).collect())
                .unwrap_or_default(),
            Dest::Peer(i, a) => vec![(i, a)],
        }
    }
}

async fn run_link(socks: Vec<Arc<UdpSocket>>, link: Arc<Link>) {
    for (i, sock) in socks.iter().enumerate() {
        let (sock, link) = (sock.clone(), link.clone());
        tokio::spawn(async move {
            let mut buf = vec![0u8; 65536];
            loop {
                match sock.recv_from(&mut buf).await {
                    Ok((n, peer)) => link.receive(i, peer, &buf[..n]),
                    // ICMP port-unreachable from a remote that is not listening: ignore.
                    Err(_) => continue,
                }
            }
        });
    }
    let mut seq: u8 = 0;
    loop {
        while let Some(out) = link.outbound.pop() {
            let header = MavHeader {
                system_id: u32::from(link.system_id),
                component_id: out.component_id,
                sequence: seq,
            };
            seq = seq.wrapping_add(1);
            let bytes = encode(header, &out.msg);
            for (i, addr) in link.targets(out.dest) {
                if let Some(s) = socks.get(i) {
                    if s.send_to(&bytes, addr).await.is_ok() {
                        link.stats.frames_tx.fetch_add(1, Ordering::Relaxed);
                    }
                }
            }
        }
        link.wake.notified().await;
    }
}

#[cfg(test)]
mod flood_tests;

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
