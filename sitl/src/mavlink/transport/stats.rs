//! The link's counters ([`LinkStats`], atomics bumped by the link thread) and the report the
//! `--stats` line prints ([`LinkReport`]: counters, queue depths and high-water marks, peers).
//! Owns no I/O.

use super::peers::{PeerCounters, PeerTable};
use super::queues::{BoundedQueue, OutQueues, QueueSnapshot};
use crate::mavlink::wire::Inbound;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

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
    /// Frames dropped beyond the per-datagram cap.
    pub frames_capped: AtomicU64,
    /// Frames dropped by a peer's token bucket.
    pub rate_limited: AtomicU64,
    /// Frames dropped because their sender could not be adopted (table full of live peers).
    pub refused_frames: AtomicU64,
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

/// Everything `--stats` prints about one vehicle's links at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LinkReport {
    /// (datagrams_rx, frames_rx, malformed, foreign, frames_tx), see [`LinkStats::snapshot`].
    pub counters: [u64; 5],
    /// Frames dropped beyond the per-datagram cap.
    pub frames_capped: u64,
    /// Frames dropped by the per-peer rate limit.
    pub rate_limited: u64,
    /// Frames dropped from senders that could not be adopted.
    pub refused_frames: u64,
    /// The inbound queue.
    pub inbound: QueueSnapshot,
    /// The outbound replies lane.
    pub replies: QueueSnapshot,
    /// The outbound telemetry lane.
    pub telemetry: QueueSnapshot,
    /// Peer-table counters summed over endpoints.
    pub peers: PeerCounters,
    /// Peers in the tables now (default remotes included).
    pub peers_now: u64,
}

fn add_queue(a: &mut QueueSnapshot, b: QueueSnapshot) {
    a.depth += b.depth;
    a.high_water = a.high_water.max(b.high_water);
    a.dropped += b.dropped;
    a.capacity = a.capacity.max(b.capacity);
}

impl LinkReport {
    /// Sum `other` into `self` (several vehicles): counters add, high-water marks take the max.
    pub fn add(&mut self, other: &LinkReport) {
        for (a, b) in self.counters.iter_mut().zip(other.counters) {
            *a += b;
        }
        self.frames_capped += other.frames_capped;
        self.rate_limited += other.rate_limited;
        self.refused_frames += other.refused_frames;
        add_queue(&mut self.inbound, other.inbound);
        add_queue(&mut self.replies, other.replies);
        add_queue(&mut self.telemetry, other.telemetry);
        self.peers.adopted += other.peers.adopted;
        self.peers.expired += other.peers.expired;
        self.peers.evicted += other.peers.evicted;
        self.peers.refused += other.peers.refused;
        self.peers_now += other.peers_now;
    }
}

/// The report of one link's parts.
pub(super) fn report(
    stats: &LinkStats,
    inbound: &BoundedQueue<Inbound>,
    outbound: &OutQueues,
    peers: &Mutex<Vec<PeerTable>>,
) -> LinkReport {
    let mut r = LinkReport {
        counters: stats.snapshot(),
        frames_capped: stats.frames_capped.load(Ordering::Relaxed),
        rate_limited: stats.rate_limited.load(Ordering::Relaxed),
        refused_frames: stats.refused_frames.load(Ordering::Relaxed),
        inbound: inbound.snapshot(),
        replies: outbound.replies.snapshot(),
        telemetry: outbound.telemetry.snapshot(),
        ..Default::default()
    };
    if let Ok(tables) = peers.lock() {
        for t in tables.iter() {
            r.peers.adopted += t.counters.adopted;
            r.peers.expired += t.counters.expired;
            r.peers.evicted += t.counters.evicted;
            r.peers.refused += t.counters.refused;
            r.peers_now += t.len() as u64;
        }
    }
    r
}
