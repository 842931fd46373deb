//! Barometer: altitude above home, up positive, m, and the ISA pressure it stands for.
//!
//! `y = h + o + d + sigma n + e_ge`: `h` the true altitude of the centre of mass above home,
//! `o` a constant offset (`SIM_BARO_OFF_P` in PX4 is a pressure offset; here its altitude
//! equivalent), `d` a drift (random walk of density `drift_m_sqrt_s`), `sigma` white noise, and the
//! optional ground-effect error `e_ge = -ground_effect_m * (1 - g / ground_effect_height_m)` while
//! the gear is within `ground_effect_height_m` of the ground (rotor wash raises the static
//! pressure: the baro reads low, PX4's `EKF2_GND_EFF_DZ` case). May use `firmware` math types and
//! [`super::noise`].

use super::noise::{Drift, Noise, Schedule};
use firmware::Vec3;

/// ISA sea-level pressure, Pa.
pub const SEA_LEVEL_PA: f64 = 101_325.0;

/// Barometer parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaroParams {
    /// White noise, m (1 sigma), >= 0.
    pub noise_m: f64,
    /// Drift random-walk density, m/sqrt(s), >= 0.
    pub drift_m_sqrt_s: f64,
    /// Constant offset, m.
    pub offset_m: f64,
    /// Ground-effect error at touchdown, m, >= 0 (0 = off).
    pub ground_effect_m: f64,
    /// Gear height below which the ground-effect error acts, m, > 0.
    pub ground_effect_height_m: f64,
    /// Sample rate, Hz, > 0.
    pub rate_hz: f64,
}

impl BaroParams {
    /// No noise, no drift, no offset, no ground effect, 50 Hz.
    pub fn ideal() -> Self {
        Self {
            noise_m: 0.0,
            drift_m_sqrt_s: 0.0,
            offset_m: 0.0,
            ground_effect_m: 0.0,
            ground_effect_height_m: 0.5,
            rate_hz: 50.0,
        }
    }

    /// PX4-like: 0.1 m noise (about 1.2 Pa, a MS5611 at its highest oversampling), 0.005 m/sqrt(s)
    /// drift, no offset, no ground effect (opt-in), 50 Hz.
    pub fn px4_default() -> Self {
        Self {
            noise_m: 0.1,
            drift_m_sqrt_s: 0.005,
            ..Self::ideal()
        }
    }
}

/// ISA (troposphere) static pressure at `alt_amsl_m` (m above mean sea level), Pa.
pub fn isa_pressure_pa(alt_amsl_m: f64) -> f64 {
    SEA_LEVEL_PA * (1.0 - 2.255_77e-5 * alt_amsl_m).max(0.0).powf(5.255_88)
}

/// The barometer model.
#[derive(Clone, Debug)]
pub struct Baro {
    p: BaroParams,
    drift: Drift,
    /// Sample clock.
    pub schedule: Schedule,
    noise: Noise,
}

impl Baro {
    /// The model of `p` drawing from `noise`.
    pub fn new(p: &BaroParams, noise: Noise) -> Self {
        Self {
            p: *p,
            drift: Drift::default(),
            schedule: Schedule::new(p.rate_hz),
            noise,
        }
    }

    /// A sample of the true altitude `alt_m` (above home, up, m) with the gear `gear_height_m`
    /// above the ground (None: no ground), over the interval `h_s`. Returns the altitude, m.
    pub fn measure(&mut self, alt_m: f64, gear_height_m: Option<f64>, h_s: f64) -> f64 {
        let n = self.noise.vec3(&Vec3::new(self.p.noise_m, 0.0, 0.0)).x;
        let ge = match gear_height_m {
            Some(g) if self.p.ground_effect_m > 0.0 && g < self.p.ground_effect_height_m => {
                -self.p.ground_effect_m * (1.0 - g.max(0.0) / self.p.ground_effect_height_m)
            }
            _ => 0.0,
        };
        let y = alt_m + self.p.offset_m + self.drift.value.x + n + ge;
        self.drift.step(
            &mut self.noise,
            h_s,
            &Vec3::new(self.p.drift_m_sqrt_s, 0.0, 0.0),
            f64::INFINITY,
        );
        y
    }
}
