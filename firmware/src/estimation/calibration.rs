//! Sensor calibration applied to the raw samples before the filter, as PX4's sensors module
//! applies its calibrations before EKF2 (`src/lib/sensor_calibration`): accelerometer
//! `corrected = (raw - CAL_ACC0_*OFF) .* CAL_ACC0_*SCALE` (`calibration::Accelerometer::Correct`,
//! element-wise scale), gyro `raw - CAL_GYRO0_*OFF` (`Gyroscope::Correct`), magnetometer
//! `raw - CAL_MAG0_*OFF` (the hard iron of `Magnetometer::Correct`; its soft-iron matrix and
//! power compensation are not modelled). Body FRD; PX4's board rotation is the identity here
//! (SENS_BOARD_ROT is not modelled). The thermal offsets (TC_*) are not modelled.
//!
//! With every parameter at its default (offsets 0, scales 1) the samples are used as given (no
//! copy, bit for bit what they were before the calibration existed).

use crate::params::Params;
use crate::sensors::SensorFrame;
use crate::Vec3;

/// The calibration of the parameters `p`, or `None` when it is the identity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration {
    /// Accelerometer offset, FRD, m/s^2.
    pub accel_offset_m_s2: Vec3,
    /// Accelerometer scale, FRD, unitless.
    pub accel_scale: Vec3,
    /// Gyro offset, FRD, rad/s.
    pub gyro_offset_rad_s: Vec3,
    /// Magnetometer hard-iron offset, FRD, gauss.
    pub mag_offset_gauss: Vec3,
}

impl Calibration {
    /// The calibration the CAL_* parameters describe; `None` when it changes nothing.
    pub fn of(p: &Params) -> Option<Self> {
        let c = Self {
            accel_offset_m_s2: p.cal_acc0_offset_m_s2(),
            accel_scale: p.cal_acc0_scale(),
            gyro_offset_rad_s: p.cal_gyro0_offset_rad_s(),
            mag_offset_gauss: p.cal_mag0_offset_gauss(),
        };
        let zero = Vec3::zeros();
        let identity = c.accel_offset_m_s2 == zero
            && c.accel_scale == Vec3::repeat(1.0)
            && c.gyro_offset_rad_s == zero
            && c.mag_offset_gauss == zero;
        (!identity).then_some(c)
    }

    /// `raw` with the IMU and magnetometer samples corrected (the others as given).
    pub fn correct(&self, raw: &SensorFrame) -> SensorFrame {
        let mut out = *raw;
        if let Some(imu) = out.imu.as_mut() {
            imu.accel_frd_m_s2 =
                (imu.accel_frd_m_s2 - self.accel_offset_m_s2).component_mul(&self.accel_scale);
            imu.gyro_frd_rad_s -= self.gyro_offset_rad_s;
        }
        if let Some(mag) = out.mag.as_mut() {
            mag.field_frd_gauss -= self.mag_offset_gauss;
        }
        out
    }
}
