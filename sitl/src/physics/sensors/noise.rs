//! Seeded noise for the sensor models: one ChaCha8 stream per sensor, standard normal draws,
//! and the two processes every model uses (white noise and a first-order Gauss-Markov bias,
//! which is a pure random walk when its correlation time is infinite).
//!
//! ChaCha8 (`rand_chacha`) is counter based and portable, so the same seed gives the same draws
//! on every platform; `rand_distr::StandardNormal` turns them into N(0, 1) (the batch studies use
//! the same pair, `headless::batch::sample`). May use `firmware` math types only.

use firmware::Vec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// A seeded standard normal source.
#[derive(Clone, Debug)]
pub struct Noise {
    rng: ChaCha8Rng,
}

impl Noise {
    /// The stream `stream` (one per sensor) of `seed`.
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        Self { rng }
    }

    /// One N(0, 1) draw.
    pub fn normal(&mut self) -> f64 {
        StandardNormal.sample(&mut self.rng)
    }

    /// Three independent N(0, sigma_i^2) draws; no draw for an axis whose sigma is 0, so an
    /// ideal sensor never touches its stream.
    pub fn vec3(&mut self, sigma: &Vec3) -> Vec3 {
        sigma.map(|s| if s == 0.0 { 0.0 } else { s * self.normal() })
    }

    /// One uniform draw in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        let u: f64 = rand::Rng::random(&mut self.rng);
        u
    }
}

/// A first-order Gauss-Markov process per axis, `b_{k+1} = a b_k + q n_k`, `a = exp(-h / tau)`;
/// with `tau = inf` a random walk `b_{k+1} = b_k + sigma_rw sqrt(h) n_k`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Drift {
    /// Current value, the sensor's unit.
    pub value: Vec3,
}

impl Drift {
    /// Starts at `value`.
    pub fn at(value: Vec3) -> Self {
        Self { value }
    }

    /// One step of `h_s` (s, > 0) with the random-walk density `rw` (unit/sqrt(s)) and the
    /// correlation time `tau_s` (s; `f64::INFINITY` = pure random walk).
    pub fn step(&mut self, noise: &mut Noise, h_s: f64, rw: &Vec3, tau_s: f64) {
        let a = if tau_s.is_finite() && tau_s > 0.0 {
            (-h_s / tau_s).exp()
        } else {
            1.0
        };
        let n = noise.vec3(&(rw * h_s.max(0.0).sqrt()));
        self.value = self.value * a + n;
    }
}

/// A sample clock: due every `1 / rate_hz` s from the first call on (`rate_hz` > 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Schedule {
    /// Sample rate, Hz.
    pub rate_hz: f64,
    next_s: Option<f64>,
    last_s: Option<f64>,
}

impl Schedule {
    /// A clock at `rate_hz` (Hz, > 0).
    pub fn new(rate_hz: f64) -> Self {
        Self {
            rate_hz,
            next_s: None,
            last_s: None,
        }
    }

    /// `Some(interval_s)` (time since the previous sample, or the period for the first) when a
    /// sample is due at `now_s`; the period is `1 / (rate_hz * rate_factor)` (a SLOW failure
    /// halves the rate with `rate_factor = 0.5`).
    pub fn due(&mut self, now_s: f64, rate_factor: f64) -> Option<f64> {
        let period_s = 1.0 / (self.rate_hz * rate_factor);
        // Tolerate the rounding of tick times (1e-9 s).
        if self.next_s.is_some_and(|n| now_s + 1e-9 < n) {
            return None;
        }
        let interval_s = self.last_s.map_or(period_s, |l| (now_s - l).max(1e-9));
        let base = self.next_s.unwrap_or(now_s);
        let mut next = base + period_s;
        if next <= now_s {
            // Fell behind (a long tick): restart from now instead of bursting.
            next = now_s + period_s;
        }
        self.next_s = Some(next);
        self.last_s = Some(now_s);
        Some(interval_s)
    }
}
