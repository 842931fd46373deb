//! GPS receiver: position and velocity relative to home (NED), accuracy, fix and satellites,
//! with a fixed latency.
//!
//! Position `y_p = p + b + sigma_p n`, `b` a first-order Gauss-Markov error per axis (correlation
//! time `bias_tau_s`, stationary sigma `bias_sigma_*`: the slow wander of a real fix); velocity
//! `y_v = v + sigma_v n`. Each measurement is taken at its sample time and delivered `latency_s`
//! later through a fixed-capacity delay line ([`DELAY_SLOTS`] entries, no heap growth); its
//! `age_s` is the time since it was taken. eph/epv, fix type and satellites are reported as set
//! (PX4's `SensorGpsSim` reports 0.9 m / 1.78 m, a 3D fix and `SIM_GPS_USED` = 10 satellites).
//! May use `firmware` math types and [`super::noise`].

use super::noise::{Drift, Noise, Schedule};
use firmware::sensors::GpsSample;
use firmware::state::VehicleState;
use firmware::Vec3;

/// Entries of the delay line: 10 Hz x 0.2 s is 2 in flight; 8 leaves room for 20 Hz x 0.35 s.
pub const DELAY_SLOTS: usize = 8;
/// GPS_FIX_TYPE_3D_FIX.
pub const FIX_3D: u8 = 3;

/// GPS parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GpsParams {
    /// White position noise, horizontal / vertical, m (1 sigma), >= 0.
    pub noise_h_m: f64,
    /// See `noise_h_m`.
    pub noise_v_m: f64,
    /// Stationary sigma of the wandering error, horizontal / vertical, m, >= 0.
    pub bias_sigma_h_m: f64,
    /// See `bias_sigma_h_m`.
    pub bias_sigma_v_m: f64,
    /// Correlation time of the wandering error, s, > 0.
    pub bias_tau_s: f64,
    /// White velocity noise per axis, m/s (1 sigma), >= 0.
    pub vel_noise_m_s: f64,
    /// Latency, s, in [0, 0.35].
    pub latency_s: f64,
    /// Reported horizontal / vertical accuracy, m, > 0.
    pub eph_m: f64,
    /// See `eph_m`.
    pub epv_m: f64,
    /// Satellites used (`SIM_GPS_USED`).
    pub satellites: u8,
    /// Sample rate, Hz, in (0, 20].
    pub rate_hz: f64,
}

impl GpsParams {
    /// No noise, no latency, 10 Hz, PX4's reported accuracy and 10 satellites.
    pub fn ideal() -> Self {
        Self {
            noise_h_m: 0.0,
            noise_v_m: 0.0,
            bias_sigma_h_m: 0.0,
            bias_sigma_v_m: 0.0,
            bias_tau_s: 60.0,
            vel_noise_m_s: 0.0,
            latency_s: 0.0,
            eph_m: 0.9,
            epv_m: 1.78,
            satellites: 10,
            rate_hz: 10.0,
        }
    }

    /// PX4-like: white 0.05 m / 0.1 m, wander 0.05 m / 0.1 m over 60 s, velocity 0.05 m/s,
    /// 120 ms latency (the Gazebo-classic GPS plugin's `gps_delay`), 10 Hz.
    pub fn px4_default() -> Self {
        Self {
            noise_h_m: 0.05,
            noise_v_m: 0.1,
            bias_sigma_h_m: 0.05,
            bias_sigma_v_m: 0.1,
            vel_noise_m_s: 0.05,
            latency_s: 0.12,
            ..Self::ideal()
        }
    }
}

/// The GPS model.
#[derive(Clone, Debug)]
pub struct Gps {
    p: GpsParams,
    wander: Drift,
    /// Sample clock.
    pub schedule: Schedule,
    noise: Noise,
    /// (taken at, s; reading) in flight, oldest first; `len` used.
    line: [(f64, GpsSample); DELAY_SLOTS],
    len: usize,
}

impl Gps {
    /// The model of `p` drawing from `noise`.
    pub fn new(p: &GpsParams, noise: Noise) -> Self {
        Self {
            p: *p,
            wander: Drift::default(),
            schedule: Schedule::new(p.rate_hz),
            noise,
            line: [(0.0, GpsSample::default()); DELAY_SLOTS],
            len: 0,
        }
    }

    /// Takes a measurement of `s` (position relative to home) at `now_s` into the delay line
    /// (the oldest is dropped when it is full), over the interval `h_s`.
    pub fn take(&mut self, now_s: f64, s: &VehicleState, h_s: f64) {
        let p = &self.p;
        let sigma_p = Vec3::new(p.noise_h_m, p.noise_h_m, p.noise_v_m);
        let tau = p.bias_tau_s;
        // Gauss-Markov with stationary sigma: q = sigma sqrt(1 - a^2) per step, as a density.
        let a2 = (-2.0 * h_s / tau).exp();
        let rw = Vec3::new(p.bias_sigma_h_m, p.bias_sigma_h_m, p.bias_sigma_v_m)
            * ((1.0 - a2).max(0.0) / h_s).sqrt();
        self.wander.step(&mut self.noise, h_s, &rw, tau);
        let r = GpsSample {
            pos_ned_m: s.pos_ned_m + self.wander.value + self.noise.vec3(&sigma_p),
            vel_ned_m_s: s.vel_ned_m_s + self.noise.vec3(&Vec3::repeat(p.vel_noise_m_s)),
            eph_m: p.eph_m,
            epv_m: p.epv_m,
            fix_type: FIX_3D,
            satellites: p.satellites,
            age_s: 0.0,
        };
        if self.len == DELAY_SLOTS {
            self.line.rotate_left(1);
            self.len -= 1;
        }
        self.line[self.len] = (now_s, r);
        self.len += 1;
    }

    /// The newest measurement whose latency has passed at `now_s` (older released ones are
    /// dropped: a receiver sends only its latest), with its age.
    pub fn release(&mut self, now_s: f64) -> Option<GpsSample> {
        let ready = self.line[..self.len]
            .iter()
            .take_while(|(t, _)| now_s + 1e-9 >= t + self.p.latency_s)
            .count();
        if ready == 0 {
            return None;
        }
        let (t, mut r) = self.line[ready - 1];
        r.age_s = (now_s - t).max(0.0);
        self.line.rotate_left(ready);
        self.len -= ready;
        Some(r)
    }

    /// Forgets what is in flight (GPS switched off).
    pub fn clear(&mut self) {
        self.len = 0;
    }
}
