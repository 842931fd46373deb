//! The delayed-state buffer: the nominal position and velocity of the last
//! [`DELAY_BUFFER_LEN`] covariance steps (10 ms apart: 320 ms), so a GPS sample that is `age_s`
//! old is compared with the state of its time of validity. The correction is applied to the
//! current error state (the error is taken as constant over the delay; the simple delay
//! compensation of the ArduPilot/PX4 predecessors, cheaper than PX4's delayed fusion horizon with
//! an output predictor). Older samples are compared with the oldest entry.

use crate::{Real, Vec3};

/// Entries kept: 32 x 10 ms = 320 ms (GPS latency 100-200 ms, EKF2_GPS_DELAY 110 ms).
pub const DELAY_BUFFER_LEN: usize = 32;

#[derive(Clone, Copy, Debug)]
struct Entry {
    t_s: Real,
    pos_ned_m: Vec3,
    vel_ned_m_s: Vec3,
}

/// Fixed-capacity ring of past nominal position and velocity.
#[derive(Clone, Debug)]
pub struct DelayBuffer {
    entries: [Entry; DELAY_BUFFER_LEN],
    /// Index of the newest entry.
    head: usize,
    len: usize,
}

impl DelayBuffer {
    /// Empty.
    pub const fn new() -> Self {
        Self {
            entries: [Entry {
                t_s: 0.0,
                pos_ned_m: crate::const_zeros(),
                vel_ned_m_s: crate::const_zeros(),
            }; DELAY_BUFFER_LEN],
            head: 0,
            len: 0,
        }
    }

    /// Record the state at filter time `t_s`.
    pub fn push(&mut self, t_s: Real, pos_ned_m: &Vec3, vel_ned_m_s: &Vec3) {
        self.head = (self.head + 1) % DELAY_BUFFER_LEN;
        if let Some(slot) = self.entries.get_mut(self.head) {
            *slot = Entry {
                t_s,
                pos_ned_m: *pos_ned_m,
                vel_ned_m_s: *vel_ned_m_s,
            };
        }
        self.len = (self.len + 1).min(DELAY_BUFFER_LEN);
    }

    /// Shift every stored position and velocity by a reset's step, so delayed innovations stay
    /// consistent with the reset state.
    pub fn shift(&mut self, dpos_ned_m: &Vec3, dvel_ned_m_s: &Vec3) {
        for e in self.entries.iter_mut() {
            e.pos_ned_m += dpos_ned_m;
            e.vel_ned_m_s += dvel_ned_m_s;
        }
    }

    /// (position, velocity) at the newest entry not later than `t_s` (the oldest if all are
    /// later); `None` when empty.
    pub fn at(&self, t_s: Real) -> Option<(Vec3, Vec3)> {
        if self.len == 0 {
            return None;
        }
        let mut best = *self.entries.get(self.head)?;
        for k in 0..self.len {
            let i = (self.head + DELAY_BUFFER_LEN - k) % DELAY_BUFFER_LEN;
            let Some(e) = self.entries.get(i) else { break };
            best = *e;
            if best.t_s <= t_s + 1e-6 {
                break;
            }
        }
        Some((best.pos_ned_m, best.vel_ned_m_s))
    }
}

impl Default for DelayBuffer {
    fn default() -> Self {
        Self::new()
    }
}
