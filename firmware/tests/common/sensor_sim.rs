//! Synthetic, seeded sensors for the estimator tests: IMU (white noise, constant bias), baro
//! (noise, offset), magnetometer (a fixed Earth field), GPS (noise, latency, 10 Hz) and an
//! optional rangefinder, all produced here from the true state. A tiny SplitMix64 + Box-Muller
//! generator keeps the tests free of a random-number dependency and bit-reproducible.

use firmware::sensors::{BaroSample, GpsSample, ImuSample, MagSample, RangeSample, SensorFrame};
use firmware::state::VehicleState;
use firmware::{Real, Vec3, GRAVITY_M_S2};
use std::collections::VecDeque;

/// SplitMix64 with a Box-Muller normal.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in (0, 1).
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// Standard normal.
    pub fn normal(&mut self) -> Real {
        let (u1, u2) = (self.uniform(), self.uniform());
        ((-2.0 * u1.ln()).sqrt() * (2.0 * core::f64::consts::PI * u2).cos()) as Real
    }
    pub fn vec(&mut self, sd: Real) -> Vec3 {
        Vec3::new(self.normal(), self.normal(), self.normal()) * sd
    }
}

/// Noise levels and biases of the synthetic sensors (0 = ideal).
#[derive(Clone, Copy, Debug)]
pub struct SensorConfig {
    pub gyro_sd_rad_s: Real,
    pub accel_sd_m_s2: Real,
    pub gyro_bias_rad_s: Vec3,
    pub accel_bias_m_s2: Vec3,
    pub baro_sd_m: Real,
    pub baro_offset_m: Real,
    pub mag_sd_gauss: Real,
    pub gps_pos_sd_m: Real,
    pub gps_vel_sd_m_s: Real,
    pub gps_delay_s: Real,
    pub range: bool,
}

impl SensorConfig {
    pub fn ideal() -> Self {
        Self {
            gyro_sd_rad_s: 0.0,
            accel_sd_m_s2: 0.0,
            gyro_bias_rad_s: Vec3::zeros(),
            accel_bias_m_s2: Vec3::zeros(),
            baro_sd_m: 0.0,
            baro_offset_m: 0.0,
            mag_sd_gauss: 0.0,
            gps_pos_sd_m: 0.0,
            gps_vel_sd_m_s: 0.0,
            gps_delay_s: 0.15,
            range: false,
        }
    }
    /// Per-sample noise at 1 kHz IMU / 50 Hz baro and mag / 10 Hz GPS, close to PX4 SITL's.
    pub fn noisy() -> Self {
        Self {
            gyro_sd_rad_s: 0.01,
            accel_sd_m_s2: 0.1,
            baro_sd_m: 0.1,
            baro_offset_m: 1.5,
            mag_sd_gauss: 0.005,
            gps_pos_sd_m: 0.3,
            gps_vel_sd_m_s: 0.1,
            ..Self::ideal()
        }
    }
}

/// The Earth field used, NED, gauss (declination ~5 deg, inclination ~63 deg).
pub const MAG_NED_GAUSS: Vec3 = Vec3::new(0.21, 0.018, 0.42);

/// Sensor sample generator with its GPS latency line.
pub struct SensorSim {
    pub cfg: SensorConfig,
    pub rng: Rng,
    step: u64,
    gps_line: VecDeque<(Real, VehicleState)>,
    pub gps_on: bool,
    pub baro_on: bool,
    pub mag_on: bool,
}

impl SensorSim {
    pub fn new(cfg: SensorConfig, seed: u64) -> Self {
        Self {
            cfg,
            rng: Rng::new(seed),
            step: 0,
            gps_line: VecDeque::new(),
            gps_on: true,
            baro_on: true,
            mag_on: true,
        }
    }

    /// The samples of one 1 kHz step at time `t_s` for the true state `s` moving with world
    /// acceleration `acc_ned_m_s2` over the step of length `dt_s`.
    pub fn frame(
        &mut self,
        t_s: Real,
        s: &VehicleState,
        acc_ned_m_s2: &Vec3,
        dt_s: Real,
    ) -> SensorFrame {
        let c = self.cfg;
        let r = s.rot_frd_to_ned;
        let specific = r.transpose() * (acc_ned_m_s2 - Vec3::new(0.0, 0.0, GRAVITY_M_S2));
        let imu = ImuSample {
            dt_s,
            gyro_frd_rad_s: s.rate_frd_rad_s + c.gyro_bias_rad_s + self.rng.vec(c.gyro_sd_rad_s),
            accel_frd_m_s2: specific + c.accel_bias_m_s2 + self.rng.vec(c.accel_sd_m_s2),
        };
        let mut f = SensorFrame {
            imu: Some(imu),
            mag_ref_ned_gauss: Some(MAG_NED_GAUSS),
            ..SensorFrame::default()
        };
        self.gps_line.push_back((t_s, *s));
        while self
            .gps_line
            .front()
            .is_some_and(|(t, _)| *t < t_s - c.gps_delay_s - 1e-9)
        {
            self.gps_line.pop_front();
        }
        let k = self.step;
        self.step += 1;
        if k.is_multiple_of(20) && self.baro_on {
            f.baro = Some(BaroSample {
                alt_m: -s.pos_ned_m.z + c.baro_offset_m + self.rng.normal() * c.baro_sd_m,
            });
        }
        if k % 20 == 10 && self.mag_on {
            f.mag = Some(MagSample {
                field_frd_gauss: r.transpose() * MAG_NED_GAUSS + self.rng.vec(c.mag_sd_gauss),
            });
        }
        if k % 100 == 50 && self.gps_on {
            let (t0, old) = *self.gps_line.front().unwrap();
            f.gps = Some(GpsSample {
                pos_ned_m: old.pos_ned_m + self.rng.vec(c.gps_pos_sd_m),
                vel_ned_m_s: old.vel_ned_m_s + self.rng.vec(c.gps_vel_sd_m_s),
                eph_m: 0.8,
                epv_m: 1.2,
                fix_type: 3,
                satellites: 12,
                age_s: t_s - t0,
            });
        }
        if c.range && k % 20 == 5 && r[(2, 2)] > 0.5 {
            f.range = Some(RangeSample {
                dist_m: (-s.pos_ned_m.z).max(0.0) / r[(2, 2)],
            });
        }
        f
    }
}
