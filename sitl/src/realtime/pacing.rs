//! Lockstep pacing: the simulation advances a fixed `dt` per tick; the pacer sleeps until each
//! tick's wall-clock deadline (`dt / speed_factor` apart), and resynchronises instead of racing to
//! catch up when far behind (suspended process, debugger). May use the standard library only.

use std::time::{Duration, Instant};

/// How far behind its deadline the loop may fall before the pacer resynchronises.
pub const RESYNC_AFTER: Duration = Duration::from_millis(100);

/// Wall-clock pacing of the lockstep loop.
#[derive(Clone, Debug)]
pub struct Pacer {
    period: Duration,
    start: Instant,
    ticks_since_start: u32,
    /// Ticks paced so far.
    pub ticks: u64,
    /// Ticks that reached their deadline more than one period late (the `--stats` "late" figure).
    pub late_ticks: u64,
    /// Times the grid was restarted (more than [`RESYNC_AFTER`] behind).
    pub resyncs: u64,
}

impl Pacer {
    /// A pacer for ticks of `dt_s` simulated seconds at `speed_factor` simulated s per wall s.
    pub fn new(dt_s: f64, speed_factor: f64) -> Self {
        Self {
            period: Duration::from_secs_f64(dt_s / speed_factor),
            start: Instant::now(),
            ticks_since_start: 0,
            ticks: 0,
            late_ticks: 0,
            resyncs: 0,
        }
    }

    /// Wall-clock period of one tick.
    pub fn period(&self) -> Duration {
        self.period
    }

    /// The wall-clock deadline of the next tick and the time now: returns how long to sleep
    /// (`None` if late) and resynchronises when more than [`RESYNC_AFTER`] late.
    pub fn next_sleep(&mut self, now: Instant) -> Option<Duration> {
        self.ticks_since_start += 1;
        self.ticks += 1;
        let deadline = self.start + self.period * self.ticks_since_start;
        if now < deadline {
            Some(deadline - now)
        } else {
            let late = now - deadline;
            if late > self.period {
                self.late_ticks += 1;
            }
            if late > RESYNC_AFTER {
                self.start = now;
                self.ticks_since_start = 0;
                self.resyncs += 1;
            }
            None
        }
    }

    /// Sleep until the next tick's deadline.
    pub fn wait(&mut self) {
        if let Some(d) = self.next_sleep(Instant::now()) {
            std::thread::sleep(d);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deadlines_are_one_period_apart_and_resync_when_far_behind() {
        let mut p = Pacer::new(0.001, 2.0);
        assert_eq!(p.period(), Duration::from_micros(500));
        let t0 = p.start;
        assert_eq!(p.next_sleep(t0), Some(Duration::from_micros(500)));
        assert_eq!(p.next_sleep(t0), Some(Duration::from_micros(1000)));
        // Slightly late: no sleep, no resync (the next deadline stays on the grid).
        assert_eq!(p.next_sleep(t0 + Duration::from_millis(3)), None);
        assert_eq!(p.start, t0);
        assert_eq!((p.ticks, p.late_ticks), (3, 1), "1.5 ms late = 3 periods");
        // Far behind: the grid restarts at `now`.
        let late = t0 + Duration::from_secs(1);
        assert_eq!(p.next_sleep(late), None);
        assert_eq!(p.start, late);
        assert_eq!(p.resyncs, 1);
        assert_eq!(p.next_sleep(late), Some(Duration::from_micros(500)));
        assert_eq!((p.ticks, p.late_ticks), (5, 2));
    }
}
