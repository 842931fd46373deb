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

use super::framing::encode;
use super::intake::Intake;
use super::peers::PeerTable;
use super::queues::{BoundedQueue, OutQueues, Overflow, INBOUND_CAPACITY};
use super::{LinkHandle, LinkStats};
use crate::mavlink::signing::LinkSigning;
use crate::mavlink::wire::{Dest, InMsg, Inbound};
use crate::storage::tlog::Tlog;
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

/// The routing half of the swarm endpoint, with no socket: [`SwarmRouter::receive`] takes the
/// datagrams a socket (or a fuzz target) hands it and routes their frames to the vehicles' queues.
pub struct SwarmRouter {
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
    SwarmRouter::check_ids(system_ids)?;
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
    let (link, handles) = SwarmRouter::new(system_ids, local_addr, tlog)?;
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

impl SwarmRouter {
    fn check_ids(system_ids: &[u8]) -> std::io::Result<Vec<Option<usize>>> {
        let invalid = |m: String| std::io::Error::new(std::io::ErrorKind::InvalidInput, m);
        if system_ids.is_empty() || system_ids.len() > MAX_SWARM_VEHICLES {
            return Err(invalid(format!(
                "a swarm serves 1..={MAX_SWARM_VEHICLES} vehicles, got {}",
                system_ids.len()
            )));
        }
        let mut by_sysid = vec![None; 256];
        for (k, &id) in system_ids.iter().enumerate() {
            match by_sysid.get_mut(usize::from(id)) {
                Some(s @ None) if id != 0 => *s = Some(k),
                _ => return Err(invalid(format!("system id {id} is 0 or given twice"))),
            }
        }
        Ok(by_sysid)
    }

    /// A router for vehicles `system_ids` (distinct, 1..=254) behind the endpoint bound at
    /// `local_addr`, and one [`LinkHandle`] per vehicle in the order of `system_ids`. Refuses an
    /// empty list, more than [`MAX_SWARM_VEHICLES`], a 0 or a repeated id.
    pub fn new(
        system_ids: &[u8],
        local_addr: SocketAddr,
        tlog: Option<Arc<Tlog>>,
    ) -> std::io::Result<(Self, Vec<LinkHandle>)> {
        let by_sysid = Self::check_ids(system_ids)?;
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
        let router = Self {
            members,
            by_sysid,
            peers,
            stats,
            wake,
            start: Instant::now(),
            tlog,
        };
        Ok((router, handles))
    }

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

    /// One datagram from `peer`: the shared intake (decode, cap, drop targets no vehicle has,
    /// admit), then route each frame by target system, spending the peer's tokens.
    pub fn receive(&self, peer: SocketAddr, datagram: &[u8]) {
        let intake = Intake {
            stats: &self.stats,
            signing: None,
            tlog: self.tlog.as_deref(),
            what: "swarm datagram decode",
            peers: &self.peers,
            endpoint: 0,
        };
        let now_s = self.now_s();
        let member_of = |t: u8| self.by_sysid.get(usize::from(t)).copied().flatten();
        let serves = |t: u8| member_of(t).is_some();
        intake.take(peer, now_s, datagram, serves, |bucket, header, msg| {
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
            match msg.target_system().filter(|&t| t != 0).and_then(member_of) {
                Some(k) if bucket.allow(now_s) => deliver(k, msg),
                Some(_) => {
                    self.stats.rate_limited.fetch_add(1, Ordering::Relaxed);
                }
                None => {
                    for k in 0..self.members.len() {
                        if !bucket.allow(now_s) {
                            self.stats.rate_limited.fetch_add(1, Ordering::Relaxed);
                            break;
                        }
                        deliver(k, msg.clone());
                    }
                }
            }
        });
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

async fn run_swarm(sock: Arc<UdpSocket>, link: Arc<SwarmRouter>) {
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
    let mut pending = Vec::new();
    loop {
        // One pass per wake: the loop queues every vehicle's tick, then wakes this thread once
        // (`LinkHandle::flush`); what is queued during the pass has woken it again.
        for (k, m) in link.members.iter().enumerate() {
            pending.clear();
            m.outbound.drain_into(&mut pending);
            for out in pending.drain(..) {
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
