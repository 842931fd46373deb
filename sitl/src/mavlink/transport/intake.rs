//! The one datagram intake of every link, a vehicle's own endpoints and the swarm endpoint alike:
//! decode under the panic guard (tlogging every frame whose CRC and signature pass), cap the
//! frames per datagram, drop and count the frames addressed to a system the link does not serve,
//! spot a HEARTBEAT, and admit the peer to the endpoint's table. What to do with each admitted
//! frame (spend the peer's tokens, route it, queue it) is the caller's: one vehicle queues it, the
//! swarm routes it by target system.
//!
//! Every counter it touches is in [`LinkStats`]; every bound in `docs/security-bounds.md`. Owns no
//! I/O: the caller passes the datagram, the peer's address and the time (s, monotonic).

use super::framing::decode_datagram_tapped;
use super::limits::{self, TokenBucket};
use super::peers::PeerTable;
use super::LinkStats;
use crate::mavlink::guard;
use crate::mavlink::signing::LinkSigning;
use crate::mavlink::wire::InMsg;
use crate::storage::tlog::Tlog;
use ::mavlink::dialects::common::MavMessage;
use ::mavlink::MavHeader;
use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::sync::Mutex;

/// What a link's intake shares: its counters, its signing (none for the swarm), its tlog and the
/// peer table of the endpoint a datagram came in on.
pub(super) struct Intake<'a> {
    /// The datagram-level counters (received, malformed, capped, foreign, refused).
    pub stats: &'a LinkStats,
    /// The link's signing state; `None` takes unsigned frames only as the signing-off path does.
    pub signing: Option<&'a LinkSigning>,
    /// Where every frame that passes the CRC (and signature) goes, if logging.
    pub tlog: Option<&'a Tlog>,
    /// The guard's label for a contained decode panic (logs only).
    pub what: &'static str,
    /// The peer tables of the link's endpoints.
    pub peers: &'a Mutex<Vec<PeerTable>>,
    /// The endpoint the datagram came in on (its table in `peers`).
    pub endpoint: usize,
}

impl Intake<'_> {
    /// Take one `datagram` from `peer` on [`Intake::endpoint`] at `now_s` (s).
    /// `serves(t)` says whether a frame with target_system `t` (never 0: broadcast always passes)
    /// is for this link. Each admitted frame goes to `each(bucket, header, msg)` in order, with the
    /// peer's token bucket for the caller to spend. A datagram that decodes to nothing, that only
    /// carries foreign frames, or whose peer the table refuses, reaches `each` not at all.
    pub fn take(
        &self,
        peer: SocketAddr,
        now_s: f64,
        datagram: &[u8],
        serves: impl Fn(u8) -> bool,
        mut each: impl FnMut(&mut TokenBucket, MavHeader, InMsg),
    ) {
        let stats = self.stats;
        stats.datagrams_rx.fetch_add(1, Ordering::Relaxed);
        let Some((mut frames, errors)) = guard::contain(self.what, || {
            let mut log = |f: &[u8]| {
                if let Some(t) = self.tlog {
                    t.frame(f);
                }
            };
            decode_datagram_tapped(datagram, self.signing, &mut log)
        }) else {
            stats.decode_panics.fetch_add(1, Ordering::Relaxed);
            stats.malformed.fetch_add(1, Ordering::Relaxed);
            return;
        };
        stats.malformed.fetch_add(errors, Ordering::Relaxed);
        let excess = limits::cap_frames(&mut frames);
        stats.frames_capped.fetch_add(excess, Ordering::Relaxed);
        let before = frames.len();
        frames.retain(|(_, m)| m.target_system().is_none_or(|t| t == 0 || serves(t)));
        stats
            .foreign
            .fetch_add((before - frames.len()) as u64, Ordering::Relaxed);
        if frames.is_empty() {
            return;
        }
        let heartbeat = frames
            .iter()
            .any(|(_, m)| matches!(m, InMsg::Msg(MavMessage::HEARTBEAT(_))));
        let Ok(mut tables) = self.peers.lock() else {
            return;
        };
        let Some(p) = tables
            .get_mut(self.endpoint)
            .and_then(|t| t.admit(peer, now_s, heartbeat))
        else {
            stats
                .refused_frames
                .fetch_add(frames.len() as u64, Ordering::Relaxed);
            return;
        };
        for (header, msg) in frames {
            each(&mut p.bucket, header, msg);
        }
    }
}
