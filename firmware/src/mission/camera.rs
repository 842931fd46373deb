//! Camera triggering of missions without a camera: [`CameraCommand`] (DO_SET_CAM_TRIGG_DIST,
//! IMAGE_START_CAPTURE, IMAGE_STOP_CAPTURE) and the trigger state [`Camera`] that decides when a
//! picture would be taken, as PX4's `camera_trigger` does (distance mode: each time the vehicle
//! has moved the distance horizontally since the last picture; interval mode: every interval
//! until the count is reached). The link turns each trigger into CAMERA_TRIGGER (seq,
//! time_usec), which PX4 sends without a camera attached.

use super::cmd;
use super::items::ItemError;
use crate::Real;
use nalgebra::ComplexField;

/// Most pictures one update may take; interval pictures missed beyond it are dropped, so the
/// link is never flooded.
pub const CAMERA_MAX_TRIGGERS_PER_UPDATE: u32 = 4;

/// Smallest capture interval, s (PX4's camera_trigger minimum is of this order).
const MIN_INTERVAL_S: Real = 0.1;

/// A validated camera item.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CameraCommand {
    /// DO_SET_CAM_TRIGG_DIST: a picture every `dist_m` m travelled horizontally (0: stop);
    /// `now`: one picture at once (p3 = 1).
    TriggerDistance {
        /// Distance, m, >= 0.
        dist_m: Real,
        /// Trigger once at once.
        now: bool,
    },
    /// IMAGE_START_CAPTURE: a picture now, then every `interval_s` until `count` pictures
    /// (`None`: until IMAGE_STOP_CAPTURE).
    StartCapture {
        /// Interval, s, >= 0 (0: a single picture).
        interval_s: Real,
        /// Pictures in total (`None`: unlimited).
        count: Option<u32>,
    },
    /// IMAGE_STOP_CAPTURE: stop the interval capture.
    StopCapture,
}

impl CameraCommand {
    /// One of the camera trigger commands.
    pub fn is_camera(command: u16) -> bool {
        matches!(
            command,
            cmd::DO_SET_CAM_TRIGG_DIST | cmd::IMAGE_START_CAPTURE | cmd::IMAGE_STOP_CAPTURE
        )
    }

    /// Validate p1..p4 of a camera command: a finite, non-negative distance (PARAM1), interval
    /// (PARAM2, NaN = 0) and whole count (PARAM3, NaN = 0 = unlimited).
    pub fn parse(command: u16, params: [Real; 4]) -> Result<CameraCommand, ItemError> {
        let [p1, p2, p3, _] = params;
        Ok(match command {
            cmd::DO_SET_CAM_TRIGG_DIST => {
                if !(p1.is_finite() && p1 >= 0.0) {
                    return Err(ItemError::InvalidParam(1));
                }
                CameraCommand::TriggerDistance {
                    dist_m: p1,
                    now: p3 == 1.0,
                }
            }
            cmd::IMAGE_START_CAPTURE => {
                let interval = if p2.is_nan() { 0.0 } else { p2 };
                if !(interval.is_finite() && interval >= 0.0) {
                    return Err(ItemError::InvalidParam(2));
                }
                let n = if p3.is_nan() { 0.0 } else { p3 };
                if !(n.is_finite()
                    && n >= 0.0
                    && n <= u32::MAX as Real
                    && ComplexField::floor(n) == n)
                {
                    return Err(ItemError::InvalidParam(3));
                }
                let single = interval == 0.0 || n == 1.0;
                CameraCommand::StartCapture {
                    interval_s: if single {
                        0.0
                    } else {
                        interval.max(MIN_INTERVAL_S)
                    },
                    count: if single {
                        Some(1)
                    } else if n == 0.0 {
                        None
                    } else {
                        Some(n as u32)
                    },
                }
            }
            cmd::IMAGE_STOP_CAPTURE => CameraCommand::StopCapture,
            _ => return Err(ItemError::Unsupported),
        })
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Interval {
    period_s: Real,
    next_s: Real,
    left: Option<u32>,
}

/// Trigger state: distance and interval triggering, and the picture sequence number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    dist_m: Option<Real>,
    last_ne_m: [Real; 2],
    interval: Option<Interval>,
    pending: u32,
    seq: u32,
}

impl Camera {
    /// Nothing triggering, sequence 0.
    pub const NEW: Camera = Camera {
        dist_m: None,
        last_ne_m: [0.0, 0.0],
        interval: None,
        pending: 0,
        seq: 0,
    };

    /// Apply a camera command at `now_s` (s), the vehicle at `ne_m` (north, east, m).
    pub fn command(&mut self, c: CameraCommand, now_s: Real, ne_m: [Real; 2]) {
        match c {
            CameraCommand::TriggerDistance { dist_m, now } => {
                self.dist_m = (dist_m > 0.0).then_some(dist_m);
                self.last_ne_m = ne_m;
                if now {
                    self.pending += 1;
                }
            }
            CameraCommand::StartCapture { interval_s, count } => {
                self.pending += 1;
                let left = count.map(|n| n.saturating_sub(1));
                self.interval = (left != Some(0)).then_some(Interval {
                    period_s: interval_s,
                    next_s: now_s + interval_s,
                    left,
                });
            }
            CameraCommand::StopCapture => self.interval = None,
        }
    }

    /// Stop every triggering (the mission was replaced or cleared); the sequence continues.
    pub fn stop(&mut self) {
        self.dist_m = None;
        self.interval = None;
        self.pending = 0;
    }

    /// Advance to `now_s` with the vehicle at `ne_m`; returns the sequence numbers of the
    /// pictures taken now (first, count), at most [`CAMERA_MAX_TRIGGERS_PER_UPDATE`].
    pub fn update(&mut self, now_s: Real, ne_m: [Real; 2]) -> (u32, u32) {
        if let Some(d) = self.dist_m {
            let (dn, de) = (ne_m[0] - self.last_ne_m[0], ne_m[1] - self.last_ne_m[1]);
            if crate::fastmath::sqrt_cold(dn * dn + de * de) >= d {
                self.pending += 1;
                self.last_ne_m = ne_m;
            }
        }
        if let Some(mut iv) = self.interval {
            while now_s >= iv.next_s && self.pending < CAMERA_MAX_TRIGGERS_PER_UPDATE {
                self.pending += 1;
                iv.next_s += iv.period_s;
                iv.left = iv.left.map(|n| n.saturating_sub(1));
                if iv.left == Some(0) {
                    break;
                }
            }
            if now_s >= iv.next_s {
                // Still behind (e.g. after a disarmed spell): the missed pictures are dropped.
                iv.next_s = now_s + iv.period_s;
            }
            self.interval = (iv.left != Some(0)).then_some(iv);
        }
        let n = self.pending.min(CAMERA_MAX_TRIGGERS_PER_UPDATE);
        self.pending -= n;
        let first = self.seq;
        self.seq = self.seq.wrapping_add(n);
        (first, n)
    }
}
