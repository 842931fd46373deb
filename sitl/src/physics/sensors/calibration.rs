//! The accelerometer calibration a SITL vehicle boots with: PX4's six-point calibration
//! (`commander/accelerometer_calibration.cpp`) done on the simulated IMU at start-up, so the
//! flight software's CAL_ACC0_* parameters hold the drawn turn-on bias and scale error up to the
//! calibration's own residual.
//!
//! PX4 averages `samples_num = 750` samples on each of the six sides (`accel_calibration_worker`)
//! and takes per axis the offset `(a_up + a_down) / 2` and the scale `g / ((a_up - a_down) / 2)`
//! (`calculate_calibration_values`); the firmware corrects `(raw - offset) .* scale`
//! (`calibration::Accelerometer::Correct`). With the model `y = (1 + s) x + b + white`, the
//! calibration finds `offset = b + e`, `scale = 1 / ((1 + s) + e' / g)`, where `e`, `e'` are the
//! errors of the means: the white noise (density `sigma_w`, one sample per `1 / rate`) averaged
//! over 2 x 750 samples, `sigma_e = sigma_w sqrt(rate / 1500)` (1.5e-3 m/s^2 for the PX4-like
//! 1.86e-3 m/s^2/sqrt(Hz) at 1 kHz). Not in the residual: the bias random walk from boot on (the
//! estimator's bias states track it, as on PX4) and temperature (the model has none). The errors
//! are drawn from their own noise stream, so the sensor samples are those of an uncalibrated
//! vehicle with the same seed. An ideal IMU gives offset 0 and scale 1 (no draw).
//! May use `firmware` math types and [`super::noise`].

use super::imu::InertialParams;
use super::noise::Noise;
use firmware::params::{ParamType, Params};
use firmware::Vec3;

/// Samples PX4 averages on each side (`accel_calibration_worker`, `samples_num`).
pub const PX4_ACCEL_CAL_SAMPLES_PER_SIDE: f64 = 750.0;

/// CAL_ACC0_* values, body FRD.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelCalibration {
    /// CAL_ACC0_XOFF/YOFF/ZOFF, m/s^2.
    pub offset_m_s2: Vec3,
    /// CAL_ACC0_XSCALE/YSCALE/ZSCALE, unitless.
    pub scale: Vec3,
}

impl AccelCalibration {
    /// No correction (offset 0, scale 1): the uncalibrated vehicle.
    pub fn identity() -> Self {
        Self {
            offset_m_s2: Vec3::zeros(),
            scale: Vec3::repeat(1.0),
        }
    }

    /// PX4's six-point calibration of an accelerometer `p` sampled at `rate_hz` (Hz, > 0) whose
    /// bias is `bias_m_s2` and scale error `scale_error` (FRD) at the time of the calibration,
    /// with gravity `g_m_s2` (m/s^2, > 0); the residual drawn from `noise` (module doc).
    pub fn six_point(
        p: &InertialParams,
        rate_hz: f64,
        bias_m_s2: &Vec3,
        scale_error: &Vec3,
        g_m_s2: f64,
        noise: &mut Noise,
    ) -> Self {
        let sigma = Self::residual_sigma_m_s2(p, rate_hz);
        let e_off = noise.vec3(&Vec3::repeat(sigma));
        let e_scale = noise.vec3(&Vec3::repeat(sigma));
        Self {
            offset_m_s2: bias_m_s2 + e_off,
            scale: (Vec3::repeat(1.0) + scale_error + e_scale / g_m_s2).map(|v| 1.0 / v),
        }
    }

    /// Standard deviation of the offset residual per axis, m/s^2 (module doc).
    pub fn residual_sigma_m_s2(p: &InertialParams, rate_hz: f64) -> f64 {
        p.noise_density * (rate_hz / (2.0 * PX4_ACCEL_CAL_SAMPLES_PER_SIDE)).sqrt()
    }

    /// The parameters and their values, F32 (PX4 names).
    pub fn params(&self) -> [(&'static str, f64); 6] {
        let (o, s) = (&self.offset_m_s2, &self.scale);
        [
            ("CAL_ACC0_XOFF", o.x),
            ("CAL_ACC0_YOFF", o.y),
            ("CAL_ACC0_ZOFF", o.z),
            ("CAL_ACC0_XSCALE", s.x),
            ("CAL_ACC0_YSCALE", s.y),
            ("CAL_ACC0_ZSCALE", s.z),
        ]
    }

    /// Sets each CAL_ACC0_* parameter of `p` that is still at its table default (not stored,
    /// not given by the user) to this calibration. The values are within the parameters' ranges
    /// for any plausible draw; one refused keeps its previous value (that axis then flies
    /// uncalibrated).
    pub fn fill(&self, p: &mut Params) {
        let defaults = Params::new();
        for (name, value) in self.params() {
            if p.get_by_name(name) == defaults.get_by_name(name) {
                let _ = p.set(name, value, ParamType::F32);
            }
        }
    }
}
