//! Optional downward rangefinder: distance along body +z (down) to the ground, m.
//!
//! `y = g / cos(theta) + sigma n` with `g` the height of the sensor (at the landing gear's lowest
//! point) above the surface below and `theta` the tilt (`R_33 = cos theta`); nothing outside
//! `[min_m, max_m]` or beyond 60 degrees of tilt (no return). PX4 SIH's `SIH_DISTSNSR_MIN` /
//! `SIH_DISTSNSR_MAX` are the bounds (defaults 0 and 100 m). May use `firmware` math types and
//! [`super::noise`].

use super::noise::{Noise, Schedule};
use firmware::{Mat3, Vec3};

/// Rangefinder parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RangeParams {
    /// Smallest distance reported, m, >= 0.
    pub min_m: f64,
    /// Largest distance reported, m, > `min_m`.
    pub max_m: f64,
    /// White noise, m (1 sigma), >= 0.
    pub noise_m: f64,
    /// Sample rate, Hz, > 0.
    pub rate_hz: f64,
}

impl RangeParams {
    /// PX4 SIH's bounds (0..100 m), 0.01 m noise, 20 Hz.
    pub fn px4_default() -> Self {
        Self {
            min_m: 0.0,
            max_m: 100.0,
            noise_m: 0.01,
            rate_hz: 20.0,
        }
    }
}

/// The rangefinder model.
#[derive(Clone, Debug)]
pub struct Range {
    p: RangeParams,
    /// Sample clock.
    pub schedule: Schedule,
    noise: Noise,
}

impl Range {
    /// The model of `p` drawing from `noise`.
    pub fn new(p: &RangeParams, noise: Noise) -> Self {
        Self {
            p: *p,
            schedule: Schedule::new(p.rate_hz),
            noise,
        }
    }

    /// A sample at the gear height `gear_height_m` (None: no surface below) with the attitude
    /// `rot_frd_to_ned`; None when out of range or tilted beyond 60 degrees.
    pub fn measure(&mut self, gear_height_m: Option<f64>, rot_frd_to_ned: &Mat3) -> Option<f64> {
        let cos_tilt = rot_frd_to_ned[(2, 2)];
        let g = gear_height_m?;
        if cos_tilt < 0.5 {
            return None;
        }
        let d = g.max(0.0) / cos_tilt + self.noise.vec3(&Vec3::new(self.p.noise_m, 0.0, 0.0)).x;
        (self.p.min_m..=self.p.max_m).contains(&d).then_some(d)
    }
}
