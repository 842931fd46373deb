//! The swarm endpoint (`octolink sitl --vehicles N --swarm udp:HOST:PORT`): one UDP socket serving
//! N vehicles, as a MAVLink router in front of N autopilots would.
//!
//! - Every vehicle keeps its own system id, inbound queue and outbound lanes (a [`LinkHandle`] each,
//!   so the simulation loop cannot tell a swarm vehicle from one with its own link).
//! - A frame from a client goes to the vehicle whose system id is its target_system; target 0 and
//!   frames without a target (HEARTBEAT) go to every vehicle; a target no vehicle has is counted
//!   foreign and dropped. Client frames are not forwarded to other clients.
//! - Every vehicle's frames go to every live swarm peer (replies to the peer that asked), each frame
//!   with its vehicle's system id and sequence, packed several to a datagram (at most
//!   [`MAX_DATAGRAM_BYTES`], as PX4 packs its network buffer; pymavlink and MAVSDK parse them all). The peer table, decode limits and frame cap are those
//!   of one endpoint; a peer's token bucket is N times a single link's (it speaks to N vehicles),
//!   and a broadcast frame takes one token per vehicle it reaches, so broadcasts cannot multiply a
//!   peer's load on the simulation loop by N.
//! - The swarm is unsigned (`--signing-key` with `--swarm` is refused by the CLI) and writes one tlog
//!   for all vehicles. Bounds as for one link (`docs/security-bounds.md`); N memory is bounded by N
//!   queues of fixed capacity.
//!
//! May use the transport's framing, peers, limits, queues and stats, the guard and the tlog.

use super::framing::{decode_datagram_tapped, encode};
use super::limits;
use super::peers::PeerTable;
use super::queues::{BoundedQueue, OutQueues, Overflow, INBOUND_CAPACITY};
use super::{LinkHandle, LinkStats};
use crate::mavlink::guard;
use crate::mavlink::signing::LinkSigning;
use crate::mavlink::wire::{Dest, InMsg, Inbound};
use crate::storage::tlog::Tlog;
use ::mavlink::dialects::common::MavMessage;
use ::mavlink::MavHeader;
use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::Instant;
use tokio::net::UdpSocket;
use tokio::sync::Notify;

/// Most vehicles one swarm serves: the MAVLink system ids 1..=254.
pub const MAX_SWARM_VEHICLES: usize = 254;

/// A running swarm endpoint.
pub struct Swarm {
    /// One handle per vehicle, in the order of the system ids given to [`spawn_swarm`].
    pub handles: Vec<LinkHandle>,
    /// The bound address (port 0 resolved).
    pub local_addr: SocketAddr,
}

struct Member {
    system_id: u8,
    inbound: Arc<BoundedQueue<Inbound>>,
    outbound: Arc<OutQueues>,
    stats: Arc<LinkStats>,
}

struct SwarmLink {
    members: Vec<Member>,
    /// Member index by system id.
    by_sysid: Vec<Option<usize>>,
    peers: Arc<Mutex<Vec<PeerTable>>>,
    /// Datagram-level counters (also in the first handle's report).
    stats: Arc<LinkStats>,
    wake: Arc<Notify>,
    start: Instant,
    tlog: Option<Arc<Tlog>>,
}

/// Bind `bind` and start the swarm thread for vehicles `system_ids` (distinct, 1..=254; at most
/// [`MAX_SWARM_VEHICLES`]). Frames in and out go to `tlog` if given.
pub fn spawn_swarm(
    bind: SocketAddr,
    system_ids: &[u8],
    tlog: Option<Arc<Tlog>>,
) -> std::io::Result<Swarm> {
    let invalid = |m: String| std::io::Error::new(std::io::ErrorKind::InvalidInput, m);
    if system_ids.is_empty() || system_ids.len() > MAX_SWARM_VEHICLES {
        return Err(invalid(format!(
            "a swarm serves 1..={MAX_SWARM_VEHICLES} vehicles, got {}",
            system_ids.len()
        )));
    }
    let mut by_sysid = vec![None; 256];
    for (k, &id) in system_ids.iter().enumerate() {
        let slot = by_sysid.get_mut(usize::from(id));
        match slot {
            Some(s @ None) if id != 0 => *s = Some(k),
            _ => return Err(invalid(format!("system id {id} is 0 or given twice"))),
        }
    }
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    let std_sock = std::net::UdpSocket::bind(bind).map_err(|e| {
        std::io::Error::new(
            e.kind(),
            format!("cannot bind the swarm link on {bind}: {e}"),
        )
    })?;
    std_sock.set_nonblocking(true)?;
    let local_addr = std_sock.local_addr()?;
    let stats = Arc::new(LinkStats::default());
    let peers = Arc::new(Mutex::new(vec![
        PeerTable::empty().with_bucket_scale(system_ids.len() as f64)
    ]));
    let wake = Arc::new(Notify::new());
    let members: Vec<Member> = system_ids
        .iter()
        .map(|&system_id| Member {
            system_id,
            inbound: Arc::new(BoundedQueue::new(INBOUND_CAPACITY, Overflow::DropNewest)),
            outbound: Arc::new(OutQueues::default()),
            stats: Arc::new(LinkStats::default()),
        })
        .collect();
    let handles = members
        .iter()
        .enumerate()
        .map(|(k, m)| LinkHandle {
            inbound: m.inbound.clone(),
            outbound: m.outbound.clone(),
            wake: wake.clone(),
            // The shared table and datagram counters are reported once, by the first vehicle.
            peers: if k == 0 {
                peers.clone()
            } else {
                Arc::new(Mutex::new(Vec::new()))
            },
            stats: if k == 0 {
                stats.clone()
            } else {
                m.stats.clone()
            },
            local_addrs: vec![local_addr],
            signing: Arc::new(LinkSigning::disabled()),
        })
        .collect();
    let link = SwarmLink {
        members,
        by_sysid,
        peers,
        stats,
        wake,
        start: Instant::now(),
        tlog,
    };
    std::thread::Builder::new()
        .name("mavlink-swarm".into())
        .spawn(move || {
            rt.block_on(async move {
                match UdpSocket::from_std(std_sock) {
                    Ok(s) => run_swarm(Arc::new(s), Arc::new(link)).await,
                    Err(e) => tracing::error!("swarm socket: {e}"),
                }
            })
        })?;
    Ok(Swarm {
        handles,
        local_addr,
    })
}

impl SwarmLink {
    fn now_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    fn member_stats(&self, k: usize) -> &LinkStats {
        // The first member's counters are the swarm's.
        if k == 0 {
            &self.stats
        } else {
            self.members.get(k).map_or(&self.stats, |m| &m.stats)
        }
    }

    /// One datagram from `peer`: decode, cap, route by target system, admit, rate-limit, queue.
    fn receive(&self, peer: SocketAddr, datagram: &[u8]) {
        let stats = &self.stats;
        stats.datagrams_rx.fetch_add(1, Ordering::Relaxed);
        let Some((mut frames, errors)) = guard::contain("swarm datagram decode", || {
            let mut log = |f: &[u8]| {
                if let Some(t) = &self.tlog {
                    t.frame(f);
                }
            };
            decode_datagram_tapped(datagram, None, &mut log)
        }) else {
            stats.decode_panics.fetch_add(1, Ordering::Relaxed);
            stats.malformed.fetch_add(1, Ordering::Relaxed);
            return;
        };
        stats.malformed.fetch_add(errors, Ordering::Relaxed);
        let excess = limits::cap_frames(&mut frames);
        stats.frames_capped.fetch_add(excess, Ordering::Relaxed);
        let before = frames.len();
        frames.retain(|(_, m)| match m.target_system() {
            None | Some(0) => true,
            Some(t) => self
                .by_sysid
                .get(usize::from(t))
                .is_some_and(Option::is_some),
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
            .get_mut(0)
            .and_then(|t| t.admit(peer, now_s, heartbeat))
        else {
            stats
                .refused_frames
                .fetch_add(frames.len() as u64, Ordering::Relaxed);
            return;
        };
        for (header, msg) in frames {
            let target = msg.target_system().filter(|&t| t != 0);
            let deliver = |k: usize, msg: InMsg| {
                if let Some(m) = self.members.get(k) {
                    self.member_stats(k)
                        .frames_rx
                        .fetch_add(1, Ordering::Relaxed);
                    m.inbound.push(Inbound {
                        endpoint: 0,
                        peer,
                        header,
                        msg,
                    });
                }
            };
            // One token per vehicle reached: a broadcast costs N, so a peer's budget (N times a
            // single link's) is the same per vehicle whatever it addresses.
            match target.and_then(|t| self.by_sysid.get(usize::from(t)).copied().flatten()) {
                Some(k) if p.bucket.allow(now_s) => deliver(k, msg),
                Some(_) => {
                    stats.rate_limited.fetch_add(1, Ordering::Relaxed);
                }
                None => {
                    for k in 0..self.members.len() {
                        if !p.bucket.allow(now_s) {
                            stats.rate_limited.fetch_add(1, Ordering::Relaxed);
                            break;
                        }
                        deliver(k, msg.clone());
                    }
                }
            }
        }
    }

    /// The live peers `dest` reaches now (the swarm has one endpoint, 0).
    fn targets(&self, dest: Dest, into: &mut Vec<SocketAddr>) {
        into.clear();
        match dest {
            Dest::All | Dest::Endpoint(0) => {
                let now_s = self.now_s();
                if let Ok(mut tables) = self.peers.lock() {
                    if let Some(t) = tables.get_mut(0) {
                        into.extend(t.targets(now_s));
                    }
                }
            }
            Dest::Peer(0, a) => into.push(a),
            Dest::Endpoint(_) | Dest::Peer(..) => {}
        }
    }
}

async fn run_swarm(sock: Arc<UdpSocket>, link: Arc<SwarmLink>) {
    {
        let (sock, link) = (sock.clone(), link.clone());
        tokio::spawn(async move {
            let mut buf = vec![0u8; 65536];
            loop {
                match sock.recv_from(&mut buf).await {
                    Ok((n, peer)) => link.receive(peer, buf.get(..n).unwrap_or(&[])),
                    // ICMP port-unreachable from a peer that went away: ignore.
                    Err(_) => continue,
                }
            }
        });
    }
    let mut seq = vec![0u8; link.members.len()];
    let mut targets = Vec::new();
    let mut batches = Batches::default();
    loop {
        let mut sent_any = true;
        while sent_any {
            sent_any = false;
            for (k, m) in link.members.iter().enumerate() {
                while let Some(out) = m.outbound.pop() {
                    sent_any = true;
                    let s = seq.get_mut(k).map_or(0, |s| {
                        let v = *s;
                        *s = v.wrapping_add(1);
                        v
                    });
                    let header = MavHeader {
                        system_id: u32::from(m.system_id),
                        component_id: out.component_id,
                        sequence: s,
                    };
                    let bytes = encode(header, &out.msg);
                    if let Some(t) = &link.tlog {
                        t.frame(&bytes);
                    }
                    link.targets(out.dest, &mut targets);
                    for addr in &targets {
                        if let Some(full) = batches.add(*addr, &bytes) {
                            let _ = sock.send_to(&full, *addr).await;
                        }
                    }
                    link.member_stats(k)
                        .frames_tx
                        .fetch_add(targets.len() as u64, Ordering::Relaxed);
                }
            }
            for (addr, datagram) in batches.drain() {
                let _ = sock.send_to(&datagram, addr).await;
            }
        }
        link.wake.notified().await;
    }
}

/// Largest datagram the swarm sends, bytes: frames are packed as PX4's MAVLink module packs its
/// network buffer (several frames per UDP datagram), below a 1500-byte Ethernet MTU.
pub const MAX_DATAGRAM_BYTES: usize = 1400;

/// Frames waiting to be sent, packed per peer into datagrams of at most [`MAX_DATAGRAM_BYTES`].
#[derive(Default)]
struct Batches {
    open: Vec<(SocketAddr, Vec<u8>)>,
}

impl Batches {
    /// Append `frame` to `addr`'s datagram; returns the full datagram to send first when the frame
    /// does not fit (the frame then starts the next one).
    fn add(&mut self, addr: SocketAddr, frame: &[u8]) -> Option<Vec<u8>> {
        let i = match self.open.iter().position(|(a, _)| *a == addr) {
            Some(i) => i,
            None => {
                self.open
                    .push((addr, Vec::with_capacity(MAX_DATAGRAM_BYTES)));
                self.open.len() - 1
            }
        };
        let buf = &mut self.open.get_mut(i)?.1;
        let full = if !buf.is_empty() && buf.len() + frame.len() > MAX_DATAGRAM_BYTES {
            Some(std::mem::replace(
                buf,
                Vec::with_capacity(MAX_DATAGRAM_BYTES),
            ))
        } else {
            None
        };
        buf.extend_from_slice(frame);
        full
    }

    /// Every non-empty datagram, emptied.
    fn drain(&mut self) -> impl Iterator<Item = (SocketAddr, Vec<u8>)> + '_ {
        self.open.drain(..).filter(|(_, b)| !b.is_empty())
    }
}

#[cfg(test)]
#[path = "swarm_tests.rs"]
mod tests;
