//! Inertial measurement unit: gyroscope and accelerometer, body FRD.
//!
//! Per axis and per sample of interval `h` (s):
//! `y = clamp((1 + s) x + b + sigma_w / sqrt(h) n, -range, range)`, with `x` the true angular rate
//! (rad/s) or specific force (m/s^2, `(0, 0, -g)` at rest level) *averaged over the interval*, as a
//! real IMU's delta angle and delta velocity divided by `h` (PX4 fuses those): with `R0`, `v0` the
//! attitude and velocity at the previous sample and `R1`, `v1` now,
//! `x_gyro = Log(R0^T R1) / h` and `x_accel = R0^T ((v1 - v0) / h - g e3)`, i.e. expressed in the
//! body axes at the start of the interval, where the estimator's strapdown integration
//! (`firmware::estimation`, `v += (R (a_m - b_a) + g) dt`) applies it, so an ideal IMU integrates
//! back to the true velocity and attitude exactly. Instantaneous values would miss what the
//! plant's ground contact does without an acceleration or a rate: the velocity a touchdown or the
//! friction removes in one projection step and the levelling of a vehicle resting on its gear
//! (`physics::plant`, ground contact); missing those, the estimate kept the touchdown speed on the
//! ground (issue 18, the ground wander). The first sample (no previous state) uses the
//! instantaneous rate and `R^T (a - g e3)`. `s` a scale
//! error drawn once at start-up, `b` a bias that starts at a turn-on draw and random-walks with
//! density `sigma_b` (`b += sigma_b sqrt(h) n`), `sigma_w` the white-noise density. The model and
//! the defaults (the PX4 Gazebo-classic IMU plugin's densities) are in `docs/estimation.md`.
//! May use `firmware` math types and [`super::noise`].

use super::noise::{Drift, Noise, Schedule};
use firmware::sensors::ImuSample;
use firmware::state::VehicleState;
use firmware::{Mat3, Vec3};
use nalgebra::{Rotation3, UnitQuaternion};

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

/// Largest integral a saturated sensor carries over to its next samples, per axis, in u s
/// (m/s for the accelerometer: a hard touchdown; rad for the gyro).
const MAX_CARRY: f64 = 20.0;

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

    /// The reading of the mean `x` (u) over `h_s` (s), saturated at the range, and the integral
    /// the range clipped off (u s).
    fn measure(&mut self, noise: &mut Noise, x: &Vec3, h_s: f64) -> (Vec3, Vec3) {
        let white = noise.vec3(&Vec3::repeat(self.p.noise_density / h_s.sqrt()));
        let y = x.component_mul(&(Vec3::repeat(1.0) + self.scale)) + self.bias.value + white;
        self.bias.step(
            noise,
            h_s,
            &Vec3::repeat(self.p.bias_random_walk),
            f64::INFINITY,
        );
        let r = self.p.range;
        let out = y.map(|v| v.clamp(-r, r));
        (out, (y - out) * h_s)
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
    /// True velocity (NED, m/s) and attitude (FRD -> NED) at the previous sample.
    prev: Option<(Vec3, Mat3)>,
    /// Rotation the gyro range clipped off, body FRD, rad (see [`Imu::measure`]).
    gyro_carry_rad: Vec3,
    /// Velocity change the accelerometer range clipped off, NED, m/s.
    accel_carry_ned_m_s: Vec3,
}

impl Imu {
    /// The model of `p` drawing from `noise` (turn-on bias and scale drawn now).
    pub fn new(p: &ImuParams, mut noise: Noise) -> Self {
        Self {
            gyro: Inertial::new(p.gyro, &mut noise),
            accel: Inertial::new(p.accel, &mut noise),
            schedule: Schedule::new(p.rate_hz),
            noise,
            prev: None,
            gyro_carry_rad: Vec3::zeros(),
            accel_carry_ned_m_s: Vec3::zeros(),
        }
    }

    /// The current gyro and accel biases, body FRD (rad/s, m/s^2): for the estimator figures.
    pub fn biases(&self) -> (Vec3, Vec3) {
        (self.gyro.bias.value, self.accel.bias.value)
    }

    /// The gyro and accel scale errors drawn at start-up, body FRD (unitless).
    pub fn scale_errors(&self) -> (Vec3, Vec3) {
        (self.gyro.scale, self.accel.scale)
    }

    /// A sample over the interval `h_s` (s) ending at the truth `s`: the mean rate and specific
    /// force since the previous sample (module doc); for the first sample the instantaneous rate
    /// and the specific force of the world acceleration `accel_ned_m_s2` (contact reaction
    /// included) with gravity `g_m_s2` (m/s^2, down).
    ///
    /// Beyond the range the output saturates and the clipped integral (at most [`MAX_CARRY`] per
    /// axis; the velocity kept in NED so that it is not turned by the attitude meanwhile) is
    /// added to the next samples: the plant's contact is rigid (a touchdown stops the vehicle
    /// within one step, thousands of m/s^2), a real gear's compliance spreads that impulse over
    /// tens of ms within the range, so the delta velocity the estimator integrates is kept, only
    /// delayed by a few ms.
    pub fn measure(
        &mut self,
        s: &VehicleState,
        accel_ned_m_s2: &Vec3,
        g_m_s2: f64,
        h_s: f64,
    ) -> ImuSample {
        let (rate_frd, f_frd) = match self.prev {
            Some((v0, r0)) => mean_rate_and_specific_force(&v0, &r0, s, g_m_s2, h_s),
            None => (
                s.rate_frd_rad_s,
                s.rot_frd_to_ned.transpose() * (accel_ned_m_s2 - Vec3::new(0.0, 0.0, g_m_s2)),
            ),
        };
        // The body axes the specific force is expressed in (module doc).
        let r0 = self.prev.map_or(s.rot_frd_to_ned, |(_, r)| r);
        self.prev = Some((s.vel_ned_m_s, s.rot_frd_to_ned));
        let rate = rate_frd + self.gyro_carry_rad / h_s;
        let f = f_frd + r0.transpose() * self.accel_carry_ned_m_s / h_s;
        let (gyro, gyro_clip) = self.gyro.measure(&mut self.noise, &rate, h_s);
        let (accel, accel_clip) = self.accel.measure(&mut self.noise, &f, h_s);
        let limit = |c: Vec3| c.map(|v| v.clamp(-MAX_CARRY, MAX_CARRY));
        self.gyro_carry_rad = limit(gyro_clip);
        self.accel_carry_ned_m_s = limit(r0 * accel_clip);
        ImuSample {
            dt_s: h_s,
            gyro_frd_rad_s: gyro,
            accel_frd_m_s2: accel,
        }
    }
}

/// The mean body rate (FRD, rad/s) and specific force (FRD at the start, m/s^2) over the interval
/// `h_s` (s, > 0) from the velocity `v0` (NED, m/s) and attitude `r0` (FRD -> NED) at its start to
/// the state `s` at its end, with gravity `g_m_s2` (m/s^2, down).
fn mean_rate_and_specific_force(
    v0: &Vec3,
    r0: &Mat3,
    s: &VehicleState,
    g_m_s2: f64,
    h_s: f64,
) -> (Vec3, Vec3) {
    // Through the quaternion: its angle is an atan2, robust to round-off (the rotation matrix's
    // trace-based angle is NaN for a trace a little above 3).
    let turn = Rotation3::from_matrix_unchecked(r0.transpose() * s.rot_frd_to_ned);
    let rate = UnitQuaternion::from_rotation_matrix(&turn).scaled_axis() / h_s;
    let f_ned = (s.vel_ned_m_s - v0) / h_s - Vec3::new(0.0, 0.0, g_m_s2);
    (rate, r0.transpose() * f_ned)
}
