//! The bounded queues between the simulation loop and the link thread, and what each one drops.
//!
//! - inbound ([`INBOUND_CAPACITY`]): decoded frames waiting for the loop; when full the newest
//!   frame is dropped and counted (the per-peer rate limit keeps one peer from filling it);
//! - outbound replies ([`REPLY_CAPACITY`]): COMMAND_ACK, PARAM_VALUE, MISSION_*, TIMESYNC, PING,
//!   STATUSTEXT and anything addressed to one peer. Never dropped by telemetry and always sent
//!   first; its producers are rate-limited (inbound token buckets, the paced parameter stream), so
//!   it stays far below its bound. Should it ever fill, the overflow is counted, not stored;
//! - outbound telemetry ([`TELEMETRY_CAPACITY`]): the periodic streams; when full the oldest
//!   message is dropped (a fresher sample of the same stream is on its way).
//!
//! Each queue keeps its depth, high-water mark and drop count for `--stats`. Owns no I/O. May use
//! [`crate::mavlink::wire`].

use crate::mavlink::wire::{Dest, OutMsg, Outbound};
use ::mavlink::dialects::common::MavMessage;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Mutex;

/// Inbound frames queued for the loop at most (the loop takes 256 per 1 ms tick).
pub const INBOUND_CAPACITY: usize = 1024;
/// Outbound replies queued at most.
pub const REPLY_CAPACITY: usize = 2048;
/// Outbound telemetry messages queued at most (about 0.3 s of all streams to 16 peers).
pub const TELEMETRY_CAPACITY: usize = 1024;

/// What a full queue does with one more item.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Overflow {
    /// Drop the newcomer (count it).
    DropNewest,
    /// Drop the oldest queued item to make room (count it).
    DropOldest,
}

/// Depth, high-water mark and drops of one queue at one instant (items).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct QueueSnapshot {
    /// Items queued now.
    pub depth: u64,
    /// Most items ever queued at once.
    pub high_water: u64,
    /// Items dropped because the queue was full.
    pub dropped: u64,
    /// The bound.
    pub capacity: u64,
}

/// A FIFO of at most `capacity` items, shared between threads.
#[derive(Debug)]
pub struct BoundedQueue<T> {
    items: Mutex<VecDeque<T>>,
    /// `items.len()` as of the last push or pop, so that polling an empty queue takes no lock
    /// (the consumer of every queue here is woken, or polls again, after each push).
    depth: AtomicUsize,
    capacity: usize,
    overflow: Overflow,
    high_water: AtomicU64,
    dropped: AtomicU64,
}

impl<T> BoundedQueue<T> {
    /// An empty queue of at most `capacity` items (at least 1).
    pub fn new(capacity: usize, overflow: Overflow) -> Self {
        let capacity = capacity.max(1);
        Self {
            items: Mutex::new(VecDeque::with_capacity(capacity)),
            depth: AtomicUsize::new(0),
            capacity,
            overflow,
            high_water: AtomicU64::new(0),
            dropped: AtomicU64::new(0),
        }
    }

    /// Queue `item`; false when something (it or the oldest item) was dropped.
    pub fn push(&self, item: T) -> bool {
        let Ok(mut q) = self.items.lock() else {
            return false;
        };
        let mut kept = true;
        if q.len() >= self.capacity {
            self.dropped.fetch_add(1, Ordering::Relaxed);
            kept = false;
            match self.overflow {
                Overflow::DropNewest => return false,
                Overflow::DropOldest => {
                    q.pop_front();
                }
            }
        }
        q.push_back(item);
        self.depth.store(q.len(), Ordering::Release);
        self.high_water.fetch_max(q.len() as u64, Ordering::Relaxed);
        kept
    }

    /// The oldest item, if any. An item a concurrent push is still adding may be missed: it is
    /// there for the next call.
    pub fn pop(&self) -> Option<T> {
        if self.depth.load(Ordering::Acquire) == 0 {
            return None;
        }
        let mut q = self.items.lock().ok()?;
        let item = q.pop_front();
        self.depth.store(q.len(), Ordering::Release);
        item
    }

    /// Move every queued item, oldest first, to the end of `into` (one lock); returns how many.
    /// As [`BoundedQueue::pop`], an item still being pushed is left for the next call.
    pub fn drain_into(&self, into: &mut Vec<T>) -> usize {
        if self.depth.load(Ordering::Acquire) == 0 {
            return 0;
        }
        let Ok(mut q) = self.items.lock() else {
            return 0;
        };
        let n = q.len();
        into.extend(q.drain(..));
        self.depth.store(0, Ordering::Release);
        n
    }

    /// Items queued now.
    pub fn len(&self) -> usize {
        self.items.lock().map_or(0, |q| q.len())
    }

    /// True when nothing is queued.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The bound, items.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Depth, high-water mark, drops and bound now.
    pub fn snapshot(&self) -> QueueSnapshot {
        QueueSnapshot {
            depth: self.len() as u64,
            high_water: self.high_water.load(Ordering::Relaxed),
            dropped: self.dropped.load(Ordering::Relaxed),
            capacity: self.capacity as u64,
        }
    }
}

/// True for what must not be dropped for telemetry: protocol replies and events.
// PING and MISSION_REQUEST are deprecated but still answered.
#[allow(deprecated)]
pub fn is_reply(o: &Outbound) -> bool {
    if matches!(o.dest, Dest::Peer(..)) {
        return true;
    }
    match &o.msg {
        OutMsg::Ack { .. } => true,
        OutMsg::Msg(m) => matches!(
            m,
            MavMessage::COMMAND_ACK(_)
                | MavMessage::PARAM_VALUE(_)
                | MavMessage::STATUSTEXT(_)
                | MavMessage::TIMESYNC(_)
                | MavMessage::PING(_)
                | MavMessage::MISSION_ACK(_)
                | MavMessage::MISSION_COUNT(_)
                | MavMessage::MISSION_REQUEST(_)
                | MavMessage::MISSION_REQUEST_INT(_)
                | MavMessage::MISSION_ITEM_INT(_)
                | MavMessage::MISSION_ITEM_REACHED(_)
        ),
    }
}

/// The two outbound lanes: replies (sent first) and telemetry (drop-oldest).
#[derive(Debug)]
pub struct OutQueues {
    /// Replies and events.
    pub replies: BoundedQueue<Outbound>,
    /// Periodic telemetry.
    pub telemetry: BoundedQueue<Outbound>,
}

impl Default for OutQueues {
    fn default() -> Self {
        Self {
            replies: BoundedQueue::new(REPLY_CAPACITY, Overflow::DropNewest),
            telemetry: BoundedQueue::new(TELEMETRY_CAPACITY, Overflow::DropOldest),
        }
    }
}

impl OutQueues {
    /// Queue `o` on its lane.
    pub fn push(&self, o: Outbound) {
        if is_reply(&o) {
            self.replies.push(o);
        } else {
            self.telemetry.push(o);
        }
    }

    /// The next message to send: replies first.
    pub fn pop(&self) -> Option<Outbound> {
        self.replies.pop().or_else(|| self.telemetry.pop())
    }

    /// Every queued message to the end of `into`: the replies, then the telemetry (what
    /// [`OutQueues::pop`] would give one by one now). Returns how many.
    pub fn drain_into(&self, into: &mut Vec<Outbound>) -> usize {
        self.replies.drain_into(into) + self.telemetry.drain_into(into)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mavlink::wire::statustext;
    use ::mavlink::dialects::common::{MavSeverity, ATTITUDE_DATA, PARAM_VALUE_DATA};

    fn attitude(t: u32) -> Outbound {
        Outbound::msg(
            Dest::All,
            MavMessage::ATTITUDE(ATTITUDE_DATA {
                time_boot_ms: t,
                ..Default::default()
            }),
        )
    }

    fn time_of(o: &Outbound) -> u32 {
        match &o.msg {
            OutMsg::Msg(MavMessage::ATTITUDE(a)) => a.time_boot_ms,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn drop_oldest_keeps_the_newest_and_counts() {
        let q = BoundedQueue::new(3, Overflow::DropOldest);
        for t in 0..10 {
            q.push(attitude(t));
            assert!(q.len() <= 3);
        }
        let s = q.snapshot();
        assert_eq!((s.depth, s.high_water, s.dropped, s.capacity), (3, 3, 7, 3));
        let left: Vec<u32> = std::iter::from_fn(|| q.pop())
            .map(|o| time_of(&o))
            .collect();
        assert_eq!(left, vec![7, 8, 9]);
        assert_eq!(q.snapshot().depth, 0);
        assert_eq!(q.snapshot().high_water, 3);
    }

    #[test]
    fn drop_newest_keeps_the_oldest_and_counts() {
        let q = BoundedQueue::new(2, Overflow::DropNewest);
        assert!(q.push(1));
        assert!(q.push(2));
        assert!(!q.push(3));
        assert_eq!(q.snapshot().dropped, 1);
        assert_eq!((q.pop(), q.pop(), q.pop()), (Some(1), Some(2), None));
    }

    #[test]
    fn replies_go_first_and_are_never_dropped_by_telemetry() {
        let q = OutQueues::default();
        for t in 0..(TELEMETRY_CAPACITY as u32 * 4) {
            q.push(attitude(t));
        }
        let param = Outbound::msg(
            Dest::All,
            MavMessage::PARAM_VALUE(PARAM_VALUE_DATA::default()),
        );
        q.push(param.clone());
        q.push(statustext(MavSeverity::MAV_SEVERITY_INFO, "hi"));
        q.push(Outbound {
            dest: Dest::Endpoint(0),
            component_id: 1,
            msg: OutMsg::Ack {
                command: 400,
                result: 0,
                target_system: 255,
                target_component: 190,
            },
        });
        assert_eq!(q.telemetry.len(), TELEMETRY_CAPACITY);
        assert_eq!(
            q.telemetry.snapshot().dropped,
            3 * TELEMETRY_CAPACITY as u64
        );
        assert_eq!(q.replies.snapshot().dropped, 0);
        assert_eq!(q.pop().map(|o| o.msg), Some(param.msg));
        assert!(matches!(
            q.pop().map(|o| o.msg),
            Some(OutMsg::Msg(MavMessage::STATUSTEXT(_)))
        ));
        assert!(matches!(q.pop().map(|o| o.msg), Some(OutMsg::Ack { .. })));
        // Then the newest telemetry.
        let first_tel = q.pop().expect("telemetry");
        assert_eq!(time_of(&first_tel), TELEMETRY_CAPACITY as u32 * 3);
        // Anything addressed to one peer is a reply.
        assert!(is_reply(&Outbound::msg(
            Dest::Peer(0, ([127, 0, 0, 1], 1).into()),
            MavMessage::ATTITUDE(ATTITUDE_DATA::default())
        )));
        assert!(!is_reply(&attitude(0)));
    }

    #[test]
    fn drain_takes_replies_then_telemetry_in_order_and_leaves_the_queues_empty() {
        let q = OutQueues::default();
        assert!(q.pop().is_none());
        let mut got = Vec::new();
        assert_eq!(q.drain_into(&mut got), 0);
        for t in 0..5 {
            q.push(attitude(t));
        }
        q.push(statustext(MavSeverity::MAV_SEVERITY_INFO, "hi"));
        assert_eq!(q.drain_into(&mut got), 6);
        assert!(matches!(got[0].msg, OutMsg::Msg(MavMessage::STATUSTEXT(_))));
        assert_eq!(
            got[1..].iter().map(time_of).collect::<Vec<_>>(),
            [0, 1, 2, 3, 4]
        );
        assert_eq!((q.replies.len(), q.telemetry.len()), (0, 0));
        assert!(q.pop().is_none(), "the empty fast path sees the drain");
        q.push(attitude(9));
        assert_eq!(q.pop().map(|o| time_of(&o)), Some(9));
        assert!(q.pop().is_none());
        // The high-water mark and drops survive a drain.
        assert_eq!(q.telemetry.snapshot().high_water, 5);
    }
}
