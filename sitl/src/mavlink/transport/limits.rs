//! Inbound limits: frames per datagram ([`MAX_FRAMES_PER_DATAGRAM`], [`cap_frames`]) and the
//! per-peer token bucket ([`TokenBucket`], [`PEER_RATE_HZ`], [`PEER_BURST`]).
//!
//! Owns no I/O and no clock: callers pass the time (s, monotonic).

/// Frames taken from one datagram; the rest is counted and dropped. PX4 handles a datagram's
/// frames one by one in its receive loop; a real client packs a few frames per datagram at most
/// (MAVSDK and pymavlink: one), so 32 never bothers one and caps what one datagram can ask for.
pub const MAX_FRAMES_PER_DATAGRAM: usize = 32;

/// Sustained frames per second accepted from one peer. A GCS sends 50-100 msgs/s, a fast
/// offboard client about 250 (setpoints at 50-100 Hz plus heartbeats, commands, parameters).
pub const PEER_RATE_HZ: f64 = 500.0;

/// Burst of frames one peer may send at once above [`PEER_RATE_HZ`] (a full bucket).
pub const PEER_BURST: f64 = 500.0;

/// Keep the first [`MAX_FRAMES_PER_DATAGRAM`] frames; returns how many were dropped.
pub fn cap_frames<T>(frames: &mut Vec<T>) -> u64 {
    let excess = frames.len().saturating_sub(MAX_FRAMES_PER_DATAGRAM);
    frames.truncate(MAX_FRAMES_PER_DATAGRAM);
    excess as u64
}

/// A token bucket: `rate_hz` tokens per second up to `burst`; one token per frame.
#[derive(Clone, Copy, Debug)]
pub struct TokenBucket {
    rate_hz: f64,
    burst: f64,
    tokens: f64,
    last_s: f64,
}

impl TokenBucket {
    /// A full bucket at `now_s` (s).
    pub fn new(rate_hz: f64, burst: f64, now_s: f64) -> Self {
        Self {
            rate_hz,
            burst,
            tokens: burst,
            last_s: now_s,
        }
    }

    /// The per-peer bucket ([`PEER_RATE_HZ`], [`PEER_BURST`]), full at `now_s`.
    pub fn peer(now_s: f64) -> Self {
        Self::new(PEER_RATE_HZ, PEER_BURST, now_s)
    }

    /// Take one token at `now_s` (s); false when the bucket is empty. Time going backwards
    /// adds nothing.
    pub fn allow(&mut self, now_s: f64) -> bool {
        let dt = (now_s - self.last_s).max(0.0);
        if dt.is_finite() {
            self.tokens = (self.tokens + dt * self.rate_hz).min(self.burst);
        }
        self.last_s = self.last_s.max(now_s);
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_beyond_the_cap_are_dropped_and_counted() {
        let mut v: Vec<u32> = (0..100).collect();
        assert_eq!(cap_frames(&mut v), 68);
        assert_eq!(v, (0..32).collect::<Vec<_>>());
        let mut few = vec![1, 2, 3];
        assert_eq!(cap_frames(&mut few), 0);
        assert_eq!(few.len(), 3);
    }

    #[test]
    fn bucket_allows_the_burst_then_the_rate() {
        let mut b = TokenBucket::new(100.0, 10.0, 0.0);
        let burst = (0..50).filter(|_| b.allow(0.0)).count();
        assert_eq!(burst, 10);
        // One second later: 100 more at most (capped at the burst of 10 at once).
        assert_eq!((0..50).filter(|_| b.allow(1.0)).count(), 10);
        // Sustained: one frame every 10 ms passes forever.
        let mut b = TokenBucket::new(100.0, 10.0, 0.0);
        for k in 1..=1000 {
            assert!(b.allow(f64::from(k) * 0.01), "frame {k}");
        }
        // Time going backwards adds no token.
        let mut b = TokenBucket::new(100.0, 1.0, 5.0);
        assert!(b.allow(5.0));
        assert!(!b.allow(0.0));
        assert!(!b.allow(5.0));
    }

    #[test]
    fn a_real_gcs_at_100_hz_is_never_limited() {
        let mut b = TokenBucket::peer(0.0);
        // 100 msgs/s for 60 s plus a 50-message burst every second (mission, parameters).
        let mut refused = 0;
        for s in 0..60 {
            for k in 0..150 {
                let t = f64::from(s) + f64::from(k) * if k < 100 { 0.01 } else { 0.0001 };
                if !b.allow(t) {
                    refused += 1;
                }
            }
        }
        assert_eq!(refused, 0);
        // A flood is cut to the burst plus the rate.
        let mut b = TokenBucket::peer(0.0);
        let passed = (0..100_000)
            .filter(|k| b.allow(f64::from(*k) * 1e-5))
            .count();
        assert!(
            passed <= (PEER_BURST + PEER_RATE_HZ + 1.0) as usize,
            "{passed}"
        );
    }
}
