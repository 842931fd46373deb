//! The MAVLink transport: PX4 SITL's UDP endpoints, peers, framing and drop counters.
//!
//! Each endpoint binds a UDP port and starts out sending to a default remote (PX4 SITL layout:
//! GCS binds 18570+i and sends to 14550; API binds 14580+i and sends to 14540+i), or to nobody
//! (an ephemeral port: it answers whoever speaks first). A peer that
//! sends a valid MAVLink frame addressed to this system (or broadcast) is adopted and receives
//! everything the endpoint sends afterwards, so several clients can share one link
//! ([`peers`]: bounded table, expiry, no churn). MAVLink 1 and 2 frames are accepted; we always
//! send MAVLink 2. Datagrams without one valid frame, frames that fail to parse, frames beyond
//! [`limits::MAX_FRAMES_PER_DATAGRAM`], frames addressed to another system and frames beyond a
//! peer's rate ([`limits`]) are counted and dropped. The link runs on a tokio runtime of its own
//! thread, so a flood of garbage never touches the simulation loop's period; it talks to the loop
//! through bounded queues ([`queues`]). Every bound is in `docs/security-bounds.md`. With a
//! signing key, every frame goes through [`crate::mavlink::signing`] in and out (refused frames are
//! counted there) and SETUP_SIGNING is handled here, where the key lives. This module knows
//! MAVLink framing only; what messages mean is in `bridge`. May use [`crate::mavlink::wire`] (the
//! message types it carries), [`crate::mavlink::signing`], [`crate::mavlink::guard`] (the panic
//! boundary each datagram's decode runs under, in [`intake`], the one intake of every link) and
//! the `mavlink` crate.

use crate::mavlink::signing::LinkSigning;
use crate::mavlink::wire::{Dest, Inbound, Outbound};
use crate::storage::tlog::Tlog;
use ::mavlink::MavHeader;
pub use framing::{decode_datagram, decode_datagram_signed, decode_datagram_tapped, encode};
use intake::Intake;
use peers::PeerTable;
use queues::{BoundedQueue, OutQueues, Overflow, INBOUND_CAPACITY};
use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::Instant;
use tokio::net::UdpSocket;
use tokio::sync::Notify;

pub mod framing;
mod intake;
pub mod limits;
pub mod peers;
pub mod queues;
pub mod stats;
pub mod swarm;

pub use stats::{LinkReport, LinkStats};

/// One UDP endpoint of a vehicle.
#[derive(Clone, Debug)]
pub struct EndpointConfig {
    /// Short name for logs ("gcs", "api").
    pub name: &'static str,
    /// Local address to bind, e.g. 0.0.0.0:18570.
    pub bind: SocketAddr,
    /// Where to send before any peer has spoken, e.g. 127.0.0.1:14550; `None`: nowhere until a
    /// peer speaks (an ephemeral-port endpoint, `--gcs-port 0`).
    pub default_remote: Option<SocketAddr>,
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
    /// Message signing (key, verdicts, counters), see [`crate::mavlink::signing`].
    pub signing: Arc<LinkSigning>,
}

impl LinkHandle {
    /// The oldest inbound message, if any; never blocks.
    pub fn recv(&self) -> Option<Inbound> {
        self.inbound.pop()
    }

    /// Queue `o` for sending (replies lane or telemetry lane) and wake the link thread; never
    /// blocks.
    pub fn send(&self, o: Outbound) {
        self.queue(o);
        self.flush();
    }

    /// Queue `o` without waking the link thread: a tick queues all its messages, then calls
    /// [`LinkHandle::flush`] once, so the thread sends them together (one datagram per peer on
    /// the swarm, where up to [`swarm::MAX_DATAGRAM_BYTES`] of frames are packed) instead of
    /// racing the tick message by message. Never blocks.
    pub fn queue(&self, o: Outbound) {
        self.outbound.push(o);
    }

    /// Wake the link thread to send what [`LinkHandle::queue`] queued.
    pub fn flush(&self) {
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

/// Bind all endpoints and start the link thread. `system_id` is the vehicle's; frames whose
/// target_system is neither 0 nor `system_id` are counted as foreign and dropped.
pub fn spawn(endpoints: Vec<EndpointConfig>, system_id: u8) -> std::io::Result<LinkHandle> {
    spawn_signed(endpoints, system_id, Arc::new(LinkSigning::disabled()))
}

/// [`spawn`] with message signing `signing` (key, or none).
pub fn spawn_signed(
    endpoints: Vec<EndpointConfig>,
    system_id: u8,
    signing: Arc<LinkSigning>,
) -> std::io::Result<LinkHandle> {
    spawn_logged(endpoints, system_id, signing, None)
}

/// [`spawn_signed`], writing every frame received (CRC and signature valid, before the peer,
/// target and rate filters) and every frame sent (once, however many peers it goes to) to
/// `tlog` (`docs/logging.md`).
pub fn spawn_logged(
    endpoints: Vec<EndpointConfig>,
    system_id: u8,
    signing: Arc<LinkSigning>,
    tlog: Option<Arc<Tlog>>,
) -> std::io::Result<LinkHandle> {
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
                .map(|e| {
                    e.default_remote
                        .map_or_else(PeerTable::empty, PeerTable::new)
                })
                .collect(),
        )),
        stats: Arc::new(LinkStats::default()),
        start: Instant::now(),
        signing: signing.clone(),
        tlog,
    };
    let handle = LinkHandle {
        inbound: link.inbound.clone(),
        outbound: link.outbound.clone(),
        wake: link.wake.clone(),
        peers: link.peers.clone(),
        stats: link.stats.clone(),
        local_addrs,
        signing,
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
    signing: Arc<LinkSigning>,
    tlog: Option<Arc<Tlog>>,
}

impl Link {
    fn now_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    /// One datagram from `peer` on endpoint `i`: the shared intake (decode, cap, filter, admit),
    /// then rate-limit and queue each frame.
    fn receive(&self, i: usize, peer: SocketAddr, datagram: &[u8]) {
        let intake = Intake {
            stats: &self.stats,
            signing: Some(&self.signing),
            tlog: self.tlog.as_deref(),
            what: "datagram decode",
            peers: &self.peers,
            endpoint: i,
        };
        let now_s = self.now_s();
        let serves = |t: u8| t == self.system_id;
        intake.take(peer, now_s, datagram, serves, |bucket, header, msg| {
            if !bucket.allow(now_s) {
                self.stats.rate_limited.fetch_add(1, Ordering::Relaxed);
                return;
            }
            // SETUP_SIGNING is the link's business: the key lives here.
            self.signing.observe(&msg, self.system_id);
            self.stats.frames_rx.fetch_add(1, Ordering::Relaxed);
            self.inbound.push(Inbound {
                endpoint: i,
                peer,
                header,
                msg,
            });
        });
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
                    Ok((n, peer)) => link.receive(i, peer, buf.get(..n).unwrap_or(&[])),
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
            let bytes = link.signing.sign(encode(header, &out.msg));
            if let Some(t) = &link.tlog {
                t.frame(&bytes);
            }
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
