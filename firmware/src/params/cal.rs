//! Typed access to the sensor calibration parameters (PX4's CAL_ACC0_*, CAL_GYRO0_*, CAL_MAG0_*),
//! body FRD, SI units (the magnetic field in gauss). Applied to the raw samples before the
//! estimator by `estimation::calibration`, as PX4's sensors module applies
//! `calibration::Accelerometer::Correct` before EKF2. Kept apart from `access` so the calibration
//! work touches only its own file.

use super::{ParamId, Params};
use crate::Vec3;

impl Params {
    fn cal3(&self, x: ParamId, y: ParamId, z: ParamId) -> Vec3 {
        Vec3::new(self.real_of(x), self.real_of(y), self.real_of(z))
    }
    /// CAL_ACC0_XOFF/YOFF/ZOFF, m/s^2, FRD, each in [-20, 20].
    pub fn cal_acc0_offset_m_s2(&self) -> Vec3 {
        self.cal3(
            ParamId::CalAcc0Xoff,
            ParamId::CalAcc0Yoff,
            ParamId::CalAcc0Zoff,
        )
    }
    /// CAL_ACC0_XSCALE/YSCALE/ZSCALE, unitless, FRD, each in [0.1, 3].
    pub fn cal_acc0_scale(&self) -> Vec3 {
        self.cal3(
            ParamId::CalAcc0Xscale,
            ParamId::CalAcc0Yscale,
            ParamId::CalAcc0Zscale,
        )
    }
    /// CAL_GYRO0_XOFF/YOFF/ZOFF, rad/s, FRD, each in [-10, 10].
    pub fn cal_gyro0_offset_rad_s(&self) -> Vec3 {
        self.cal3(
            ParamId::CalGyro0Xoff,
            ParamId::CalGyro0Yoff,
            ParamId::CalGyro0Zoff,
        )
    }
    /// CAL_MAG0_XOFF/YOFF/ZOFF (hard iron), gauss, FRD, each in [-10, 10].
    pub fn cal_mag0_offset_gauss(&self) -> Vec3 {
        self.cal3(
            ParamId::CalMag0Xoff,
            ParamId::CalMag0Yoff,
            ParamId::CalMag0Zoff,
        )
    }
}
