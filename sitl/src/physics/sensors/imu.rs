//! Inertial measurement unit: gyroscope and accelerometer, body FRD.
//!
//! Per axis and per sample of interval `h` (s):
//! `y = clamp((1 + s) x + b + sigma_w / sqrt(h) n, -range, range)`, with `x` the true angular rate
//! (rad/s) or specific force `R^T (a - g e3)` (m/s^2, `(0, 0, -g)` at rest level), `s` a scale
//! error drawn once at start-up, `b` a bias that starts at a turn-on draw and random-walks with
//! density `sigma_b` (`b += sigma_b sqrt(h) n`), `sigma_w` the white-noise density. The model and
//! the defaults (the PX4 Gazebo-classic IMU plugin's densities) are in `docs/estimation.md`.
//! May use `firmware` math types and [`super::noise`].

use super::noise::{Drift, Noise, Schedule};
use firmware::sensors::ImuSample;
use firmware::state::VehicleState;
use firmware::Vec3;

/// Parameters of one inertial sensor (gyro or accel), in its unit `u` (rad/s or m/s^2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InertialParams {
    /// White-noise density, u/sqrt(Hz), >= 0.
    pub noise_density: f64,
    /// Bias random-walk density, u/s/sqrt(Hz) (u/sqrt(s)), >= 0.
    pub bias_random_walk: f64,
    /// Standard deviation of the turn-on bias, u, >= 0.
    pub turn_on_bias_sigma: f64,
    /// Standard deviation of the per-axis scale error (unitless, e.g. 0.002 = 0.2 %), >= 0.
    pub scale_error_sigma: f64,
    /// Measurement range: outputs saturate at +-range, u, > 0.
    pub range: f64,
}

impl InertialParams {
    /// A perfect sensor with the range `range`.
    pub fn ideal(range: f64) -> Self {
        Self {
            noise_density: 0.0,
            bias_random_walk: 0.0,
            turn_on_bias_sigma: 0.0,
            scale_error_sigma: 0.0,
            range,
        }
    }
}

/// Gyro range, rad/s: 2000 deg/s (the usual MEMS full scale, PX4's default IMU setting).
pub const GYRO_RANGE_RAD_S: f64 = 2000.0 * core::f64::consts::PI / 180.0;
/// Accelerometer range, m/s^2: 16 g.
pub const ACCEL_RANGE_M_S2: f64 = 16.0 * firmware::GRAVITY_M_S2;

/// IMU parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuParams {
    /// Gyroscope, rad/s.
    pub gyro: InertialParams,
    /// Accelerometer, m/s^2.
    pub accel: InertialParams,
    /// Sample rate, Hz, > 0.
    pub rate_hz: f64,
}

impl ImuParams {
    /// No noise, no bias, no scale error, 1 kHz (every control step of the SITL; a slower tick
    /// gets one sample per tick).
    pub fn ideal() -> Self {
        Self {
            gyro: InertialParams::ideal(GYRO_RANGE_RAD_S),
            accel: InertialParams::ideal(ACCEL_RANGE_M_S2),
            rate_hz: 1000.0,
        }
    }

    /// PX4-like: the densities of PX4's Gazebo-classic IMU plugin (gyro 1.8665e-4 rad/s/sqrt(Hz),
    /// bias walk 3.8785e-5; accel 1.86e-3 m/s^2/sqrt(Hz), bias walk 6e-3), turn-on biases
    /// 0.5 deg/s and 0.1 m/s^2, scale errors 0.2 %, 1 kHz.
    pub fn px4_default() -> Self {
        Self {
            gyro: InertialParams {
                noise_density: 1.8665e-4,
                bias_random_walk: 3.8785e-5,
                turn_on_bias_sigma: 0.0087,
                scale_error_sigma: 0.002,
                range: GYRO_RANGE_RAD_S,
            },
            accel: InertialParams {
                noise_density: 1.86e-3,
                bias_random_walk: 6.0e-3,
                turn_on_bias_sigma: 0.1,
                scale_error_sigma: 0.002,
                range: ACCEL_RANGE_M_S2,
            },
            rate_hz: 1000.0,
        }
    }
}

/// State of one inertial sensor.
#[derive(Clone, Debug)]
struct Inertial {
    p: InertialParams,
    scale: Vec3,
    bias: Drift,
}

impl Inertial {
    fn new(p: InertialParams, noise: &mut Noise) -> Self {
        let scale = noise.vec3(&Vec3::repeat(p.scale_error_sigma));
        let bias = Drift::at(noise.vec3(&Vec3::repeat(p.turn_on_bias_sigma)));
        Self { p, scale, bias }
    }

    fn measure(&mut self, noise: &mut Noise, x: &Vec3, h_s: f64) -> Vec3 {
        let white = noise.vec3(&Vec3::repeat(self.p.noise_density / h_s.sqrt()));
        let y = x.component_mul(&(Vec3::repeat(1.0) + self.scale)) + self.bias.value + white;
        self.bias.step(
            noise,
            h_s,
            &Vec3::repeat(self.p.bias_random_walk),
            f64::INFINITY,
        );
        let r = self.p.range;
        y.map(|v| v.clamp(-r, r))
    }
}

/// The IMU model.
#[derive(Clone, Debug)]
pub struct Imu {
    gyro: Inertial,
    accel: Inertial,
    /// Sample clock.
    pub schedule: Schedule,
    noise: Noise,
}

impl Imu {
    /// The model of `p` drawing from `noise` (turn-on bias and scale drawn now).
    pub fn new(p: &ImuParams, mut noise: Noise) -> Self {
        Self {
            gyro: Inertial::new(p.gyro, &mut noise),
            accel: Inertial::new(p.accel, &mut noise),
            schedule: Schedule::new(p.rate_hz),
            noise,
        }
    }

    /// The current gyro and accel biases, body FRD (rad/s, m/s^2): for the estimator figures.
    pub fn biases(&self) -> (Vec3, Vec3) {
        (self.gyro.bias.value, self.accel.bias.value)
    }

    /// A sample of the truth `s` with the world acceleration `accel_ned_m_s2` (contact reaction
    /// included) and gravity `g_m_s2`, over the interval `h_s`.
    pub fn measure(
        &mut self,
        s: &VehicleState,
        accel_ned_m_s2: &Vec3,
        g_m_s2: f64,
        h_s: f64,
    ) -> ImuSample {
        let f_frd = s.rot_frd_to_ned.transpose() * (accel_ned_m_s2 - Vec3::new(0.0, 0.0, g_m_s2));
        ImuSample {
            dt_s: h_s,
            gyro_frd_rad_s: self.gyro.measure(&mut self.noise, &s.rate_frd_rad_s, h_s),
            accel_frd_m_s2: self.accel.measure(&mut self.noise, &f_frd, h_s),
        }
    }
}
