//! The peer table of one endpoint: who receives what the endpoint sends, and each peer's inbound
//! token bucket.
//!
//! A peer is adopted only for a frame addressed to this system or broadcast (the caller filters
//! foreign frames first). It expires [`PEER_TIMEOUT_S`] after its last valid frame. The table holds
//! [`MAX_PEERS`] entries, the configured default remote included (it never expires: PX4 always
//! sends to its configured partner). A newcomer to a full table takes the place of an expired peer,
//! else of the peer silent longest among those without a HEARTBEAT within the timeout; a peer that
//! sent a HEARTBEAT within the timeout is never evicted by a newcomer. A newcomer that finds no
//! place is not adopted (its frames are dropped) and counted. Owns no I/O and no clock.

use super::limits::{TokenBucket, PEER_BURST, PEER_RATE_HZ};
use std::net::SocketAddr;

/// Most peers one endpoint answers, the default remote included.
pub const MAX_PEERS: usize = 16;
/// A peer silent this long (no valid frame), s, is dropped.
pub const PEER_TIMEOUT_S: f64 = 10.0;

/// One peer.
#[derive(Clone, Copy, Debug)]
pub struct Peer {
    /// Its address.
    pub addr: SocketAddr,
    /// When its last valid frame arrived, s.
    pub last_heard_s: f64,
    /// When its last HEARTBEAT arrived, s.
    pub last_heartbeat_s: Option<f64>,
    /// Its inbound rate limit.
    pub bucket: TokenBucket,
    /// The configured default remote (never expires, never evicted).
    pub permanent: bool,
}

/// Counters of one table.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PeerCounters {
    /// Peers adopted.
    pub adopted: u64,
    /// Peers dropped after [`PEER_TIMEOUT_S`] of silence.
    pub expired: u64,
    /// Silent peers evicted by a newcomer to a full table.
    pub evicted: u64,
    /// Datagrams from newcomers that found the table full of live peers.
    pub refused: u64,
}

/// The peers of one endpoint.
#[derive(Clone, Debug)]
pub struct PeerTable {
    peers: Vec<Peer>,
    /// Rate (frames/s) and burst of a newcomer's bucket.
    bucket_rate_hz: f64,
    bucket_burst: f64,
    /// What happened so far.
    pub counters: PeerCounters,
}

impl PeerTable {
    /// A table with no peer yet: the endpoint sends nothing until someone speaks to it (an
    /// ephemeral-port endpoint has no a-priori partner).
    pub fn empty() -> Self {
        Self {
            peers: Vec::new(),
            bucket_rate_hz: PEER_RATE_HZ,
            bucket_burst: PEER_BURST,
            counters: PeerCounters::default(),
        }
    }

    /// The same table with every newcomer's token bucket `factor` times the per-peer rate and
    /// burst (a swarm peer speaks to `factor` vehicles). `factor` below 1 (or NaN) is taken as 1.
    pub fn with_bucket_scale(mut self, factor: f64) -> Self {
        let f = if factor >= 1.0 { factor } else { 1.0 };
        self.bucket_rate_hz = PEER_RATE_HZ * f;
        self.bucket_burst = PEER_BURST * f;
        self
    }

    /// A table holding only the permanent `default_remote`.
    pub fn new(default_remote: SocketAddr) -> Self {
        Self {
            peers: vec![Peer {
                addr: default_remote,
                last_heard_s: 0.0,
                last_heartbeat_s: None,
                bucket: TokenBucket::peer(0.0),
                permanent: true,
            }],
            bucket_rate_hz: PEER_RATE_HZ,
            bucket_burst: PEER_BURST,
            counters: PeerCounters::default(),
        }
    }

    fn live(p: &Peer, now_s: f64) -> bool {
        p.permanent || now_s - p.last_heard_s < PEER_TIMEOUT_S
    }

    fn heartbeat_live(p: &Peer, now_s: f64) -> bool {
        p.permanent
            || p.last_heartbeat_s
                .is_some_and(|t| now_s - t < PEER_TIMEOUT_S)
    }

    /// Drop the peers silent for [`PEER_TIMEOUT_S`] at `now_s`.
    pub fn expire(&mut self, now_s: f64) {
        let before = self.peers.len();
        self.peers.retain(|p| Self::live(p, now_s));
        self.counters.expired += (before - self.peers.len()) as u64;
    }

    /// A valid frame for us from `addr` at `now_s` (`heartbeat`: the datagram held a HEARTBEAT):
    /// the peer, adopted if new and there is room; `None` if refused.
    pub fn admit(&mut self, addr: SocketAddr, now_s: f64, heartbeat: bool) -> Option<&mut Peer> {
        self.expire(now_s);
        let idx = match self.peers.iter().position(|p| p.addr == addr) {
            Some(i) => i,
            None => {
                if self.peers.len() >= MAX_PEERS {
                    let victim = self
                        .peers
                        .iter()
                        .enumerate()
                        .filter(|(_, p)| !Self::heartbeat_live(p, now_s))
                        .min_by(|a, b| a.1.last_heard_s.total_cmp(&b.1.last_heard_s))
                        .map(|(i, _)| i);
                    match victim {
                        Some(i) => {
                            self.peers.remove(i);
                            self.counters.evicted += 1;
                        }
                        None => {
                            self.counters.refused += 1;
                            return None;
                        }
                    }
                }
                self.counters.adopted += 1;
                self.peers.push(Peer {
                    addr,
                    last_heard_s: now_s,
                    last_heartbeat_s: None,
                    bucket: TokenBucket::new(self.bucket_rate_hz, self.bucket_burst, now_s),
                    permanent: false,
                });
                self.peers.len() - 1
            }
        };
        let p = self.peers.get_mut(idx)?;
        p.last_heard_s = p.last_heard_s.max(now_s);
        if heartbeat {
            p.last_heartbeat_s = Some(now_s);
        }
        Some(p)
    }

    /// The live peers' addresses at `now_s` (expired ones are dropped first).
    pub fn targets(&mut self, now_s: f64) -> Vec<SocketAddr> {
        self.expire(now_s);
        self.peers.iter().map(|p| p.addr).collect()
    }

    /// Peers in the table.
    pub fn len(&self) -> usize {
        self.peers.len()
    }

    /// True when the table is empty (only without a default remote, before anyone spoke).
    pub fn is_empty(&self) -> bool {
        self.peers.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn addr(port: u16) -> SocketAddr {
        ([127, 0, 0, 1], port).into()
    }

    #[test]
    fn an_empty_table_answers_whoever_speaks_first() {
        let mut t = PeerTable::empty();
        assert!(t.is_empty());
        assert!(t.targets(0.0).is_empty());
        assert!(t.admit(addr(1000), 1.0, true).is_some());
        assert_eq!(t.targets(1.0), vec![addr(1000)]);
        assert!(
            t.targets(20.0).is_empty(),
            "no permanent peer to fall back to"
        );
    }

    #[test]
    fn peers_are_adopted_and_expire_after_the_timeout() {
        let mut t = PeerTable::new(addr(14550));
        assert!(t.admit(addr(1000), 1.0, false).is_some());
        assert_eq!(t.targets(1.0), vec![addr(14550), addr(1000)]);
        // Heard again at 5 s: alive until 15 s.
        t.admit(addr(1000), 5.0, false);
        assert_eq!(t.targets(14.9).len(), 2);
        assert_eq!(t.targets(15.0), vec![addr(14550)]);
        assert_eq!(t.counters.expired, 1);
        // The default remote never expires.
        assert_eq!(t.targets(1e6), vec![addr(14550)]);
    }

    #[test]
    fn a_full_table_evicts_the_peer_silent_longest_never_a_heartbeating_gcs() {
        let mut t = PeerTable::new(addr(14550));
        // A GCS with heartbeats, heard first (oldest).
        t.admit(addr(2000), 0.0, true);
        for k in 0..(MAX_PEERS as u16 - 2) {
            t.admit(addr(3000 + k), 0.1 + f64::from(k) * 0.01, false);
        }
        assert_eq!(t.len(), MAX_PEERS);
        // The GCS goes on heart-beating; a churn of newcomers evicts only silent strangers.
        for k in 0..2000u16 {
            let now = 1.0 + f64::from(k) * 0.001;
            if k % 500 == 0 {
                t.admit(addr(2000), now, true);
            }
            t.admit(addr(10_000 + k), now, false);
            assert!(t.targets(now).contains(&addr(2000)), "GCS evicted at {k}");
            assert!(t.len() <= MAX_PEERS);
        }
        assert_eq!(t.counters.refused, 0);
        assert!(t.counters.evicted >= 2000 - 1);
        // The evicted one was silent longest: the first stranger went first.
        assert!(!t.targets(3.0).contains(&addr(3000)));
    }

    #[test]
    fn newcomers_beyond_a_table_of_live_heartbeats_are_refused_and_counted() {
        let mut t = PeerTable::new(addr(14550));
        for k in 0..(MAX_PEERS as u16 - 1) {
            assert!(t.admit(addr(4000 + k), 1.0, true).is_some());
        }
        for k in 0..100u16 {
            assert!(t.admit(addr(9000 + k), 2.0, true).is_none());
        }
        assert_eq!(t.counters.refused, 100);
        assert_eq!(t.len(), MAX_PEERS);
        // Once their heartbeats are older than the timeout they may be replaced.
        assert!(t.admit(addr(9999), 11.5, false).is_some());
        assert!(t.counters.expired >= 1);
    }
}
