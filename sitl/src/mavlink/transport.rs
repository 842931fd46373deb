//! The MAVLink transport: PX4 SITL's UDP endpoints, peers, framing and drop counters.
//!
//! Each endpoint binds a UDP port and starts out sending to a default remote (PX4 SITL layout:
//! GCS binds 18570+i and sends to 14550; API binds 14580+i and sends to 14540+i). Every peer that
//! sends a valid MAVLink frame to the bound port is adopted and receives everything the endpoint
//! sends afterwards, so several clients can share one link. MAVLink 1 and 2 frames are accepted;
//! we always send MAVLink 2. Datagrams without one valid frame, frames that fail to parse, and frames
//! addressed to another system are counted and dropped. The link runs on a tokio runtime of its own
//! thread, so a flood of garbage never touches the simulation loop's period; it talks to the loop
//! through channels. This module knows MAVLink framing only; what messages mean is in `bridge`.
//! May use [`crate::mavlink::wire`] (the message types it carries), [`crate::mavlink::guard`] (the
//! panic boundary each datagram's decode runs under) and the `mavlink` crate.

use crate::mavlink::guard;
use crate::mavlink::wire::{Dest, InMsg, Inbound, OutMsg, Outbound, UndecodedItem};
// MISSION_ITEM is deprecated, but still sent by older ground stations.
#[allow(deprecated)]
use ::mavlink::dialects::common::MISSION_ITEM_DATA;
use ::mavlink::dialects::common::{
    MavMessage, COMMAND_ACK_DATA, COMMAND_INT_DATA, COMMAND_LONG_DATA, MISSION_ITEM_INT_DATA,
};
use ::mavlink::{MavHeader, Message, MessageData};
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{mpsc, Arc};
use tokio::net::UdpSocket;

/// Most peers one endpoint answers (oldest dropped beyond that).
const MAX_PEERS: usize = 16;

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

/// Counters of one vehicle's links (all endpoints), readable while running.
#[derive(Debug, Default)]
pub struct LinkStats {
    /// UDP datagrams received.
    pub datagrams_rx: AtomicU64,
    /// Valid frames decoded and passed on.
    pub frames_rx: AtomicU64,
    /// Datagrams or frames dropped as malformed (no valid frame, bad CRC, unparseable payload).
    pub malformed: AtomicU64,
    /// Frames dropped because they target another system.
    pub foreign: AtomicU64,
    /// Frames sent (per peer).
    pub frames_tx: AtomicU64,
    /// Datagrams dropped because decoding them panicked (also counted in `malformed`); see
    /// [`crate::mavlink::guard`].
    pub decode_panics: AtomicU64,
}

impl LinkStats {
    /// (datagrams_rx, frames_rx, malformed, foreign, frames_tx).
    pub fn snapshot(&self) -> [u64; 5] {
        [
            self.datagrams_rx.load(Ordering::Relaxed),
            self.frames_rx.load(Ordering::Relaxed),
            self.malformed.load(Ordering::Relaxed),
            self.foreign.load(Ordering::Relaxed),
            self.frames_tx.load(Ordering::Relaxed),
        ]
    }
}

/// The simulation side of a vehicle's links.
pub struct LinkHandle {
    /// Decoded inbound messages, drained by the simulation loop each tick.
    pub inbound: mpsc::Receiver<Inbound>,
    /// Outbound messages; never blocks.
    pub outbound: tokio::sync::mpsc::UnboundedSender<Outbound>,
    /// Counters.
    pub stats: Arc<LinkStats>,
    /// Actually bound local addresses, in config order (port 0 resolved).
    pub local_addrs: Vec<SocketAddr>,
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
    let (in_tx, in_rx) = mpsc::channel();
    let (out_tx, out_rx) = tokio::sync::mpsc::unbounded_channel();
    let stats = Arc::new(LinkStats::default());
    let stats2 = stats.clone();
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
                run_link(socks, endpoints, system_id, in_tx, out_rx, stats2).await;
            })
        })?;
    Ok(LinkHandle {
        inbound: in_rx,
        outbound: out_tx,
        stats,
        local_addrs,
    })
}

async fn run_link(
    socks: Vec<Arc<UdpSocket>>,
    endpoints: Vec<EndpointConfig>,
    system_id: u8,
    in_tx: mpsc::Sender<Inbound>,
    mut out_rx: tokio::sync::mpsc::UnboundedReceiver<Outbound>,
    stats: Arc<LinkStats>,
) {
    let peers: Arc<std::sync::Mutex<Vec<Vec<SocketAddr>>>> = Arc::new(std::sync::Mutex::new(
        endpoints.iter().map(|e| vec![e.default_remote]).collect(),
    ));
    for (i, sock) in socks.iter().enumerate() {
        let (sock, in_tx, stats, peers) =
            (sock.clone(), in_tx.clone(), stats.clone(), peers.clone());
        tokio::spawn(async move {
            let mut buf = vec![0u8; 65536];
            loop {
                let (n, peer) = match sock.recv_from(&mut buf).await {
                    Ok(r) => r,
                    // ICMP port-unreachable from a remote that is not listening: ignore.
                    Err(_) => continue,
                };
                stats.datagrams_rx.fetch_add(1, Ordering::Relaxed);
                let Some((frames, errors)) =
                    guard::contain("datagram decode", || decode_datagram(&buf[..n]))
                else {
                    stats.decode_panics.fetch_add(1, Ordering::Relaxed);
                    stats.malformed.fetch_add(1, Ordering::Relaxed);
                    continue;
                };
                stats.malformed.fetch_add(errors, Ordering::Relaxed);
                if frames.is_empty() {
                    continue;
                }
                if let Ok(mut p) = peers.lock() {
                    let list = &mut p[i];
                    if !list.contains(&peer) {
                        if list.len() >= MAX_PEERS {
                            list.remove(1.min(list.len() - 1));
                        }
                        list.push(peer);
                    }
                }
                for (header, msg) in frames {
                    if let Some(t) = msg.target_system() {
                        if t != 0 && t != system_id {
                            stats.foreign.fetch_add(1, Ordering::Relaxed);
                            continue;
                        }
                    }
                    stats.frames_rx.fetch_add(1, Ordering::Relaxed);
                    if in_tx
                        .send(Inbound {
                            endpoint: i,
                            peer,
                            header,
                            msg,
                        })
                        .is_err()
                    {
                        return;
                    }
                }
            }
        });
    }
    let mut seq: u8 = 0;
    while let Some(out) = out_rx.recv().await {
        let header = MavHeader {
            system_id: u32::from(system_id),
            component_id: out.component_id,
            sequence: seq,
        };
        seq = seq.wrapping_add(1);
        let bytes = encode(header, &out.msg);
        let targets: Vec<(usize, SocketAddr)> = match peers.lock() {
            Ok(p) => match out.dest {
                Dest::All => p
                    .iter()
                    .enumerate()
                    .flat_map(|(i, l)| l.iter().map(move |a| (i, *a)))
                    .collect(),
                Dest::Endpoint(i) => p
                    .get(i)
                    .map(|l| l.iter().map(|a| (i, *a)).collect())
                    .unwrap_or_default(),
                Dest::Peer(i, a) => vec![(i, a)],
            },
            Err(_) => return,
        };
        for (i, addr) in targets {
            if let Some(s) = socks.get(i) {
                if s.send_to(&bytes, addr).await.is_ok() {
                    stats.frames_tx.fetch_add(1, Ordering::Relaxed);
                }
            }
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
