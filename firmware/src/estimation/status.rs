//! What the estimator reports: [`EstimatorStatus`] (MAVLink ESTIMATOR_STATUS, the pre-arm checks,
//! PX4's `estimator_status`) and [`Innovations`] (PX4's `estimator_innovations`, for the ULog).

use crate::{Real, Vec3};

/// MAVLink ESTIMATOR_STATUS_FLAGS bits (the values of `mavlink::common::EstimatorStatusFlags`).
pub mod flags {
    /// The attitude estimate is good.
    pub const ATTITUDE: u16 = 1;
    /// The horizontal velocity estimate is good.
    pub const VELOCITY_HORIZ: u16 = 2;
    /// The vertical velocity estimate is good.
    pub const VELOCITY_VERT: u16 = 4;
    /// The horizontal position (relative) estimate is good.
    pub const POS_HORIZ_REL: u16 = 8;
    /// The horizontal position (absolute) estimate is good.
    pub const POS_HORIZ_ABS: u16 = 16;
    /// The vertical position (absolute) estimate is good.
    pub const POS_VERT_ABS: u16 = 32;
    /// The vertical position (above ground) estimate is good.
    pub const POS_VERT_AGL: u16 = 64;
    /// The filter is in constant position mode (no horizontal aiding: GPS lost or not yet good).
    pub const CONST_POS_MODE: u16 = 128;
    /// The filter has enough inputs for a relative horizontal position (after GPS checks).
    pub const PRED_POS_HORIZ_REL: u16 = 256;
    /// The filter has enough inputs for an absolute horizontal position (after GPS checks).
    pub const PRED_POS_HORIZ_ABS: u16 = 512;
    /// The filter detected a GPS glitch (position innovations rejected).
    pub const GPS_GLITCH: u16 = 1024;
    /// The filter detected bad accelerometer data.
    pub const ACCEL_ERROR: u16 = 2048;
}

/// Innovations (measurement minus prediction) and their variances of the last fusion of each
/// sensor, PX4 `estimator_innovations` / `estimator_innovation_variances`; 0 until fused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Innovations {
    /// GPS velocity innovation, NED, m/s.
    pub gps_vel_ned_m_s: Vec3,
    /// GPS velocity innovation variance, NED, (m/s)^2.
    pub gps_vel_var_ned: Vec3,
    /// GPS position innovation, NED, m.
    pub gps_pos_ned_m: Vec3,
    /// GPS position innovation variance, NED, m^2.
    pub gps_pos_var_ned: Vec3,
    /// Barometric height innovation, m, up positive.
    pub baro_hgt_m: Real,
    /// Barometric height innovation variance, m^2.
    pub baro_hgt_var: Real,
    /// Magnetic heading innovation, rad, in (-pi, pi].
    pub heading_rad: Real,
    /// Magnetic heading innovation variance, rad^2.
    pub heading_var: Real,
    /// Rangefinder height innovation, m, up positive.
    pub rng_hgt_m: Real,
    /// Rangefinder height innovation variance, m^2.
    pub rng_hgt_var: Real,
}

/// Health of the estimate, as ESTIMATOR_STATUS and PX4's pre-arm checks see it.
///
/// Test ratios are PX4's: innovation^2 / (gate^2 * innovation variance), so a value above 1 means
/// the sample was rejected (EKF2_*_GATE); for the horizontal GPS channels the larger of north and
/// east. 0 before the first fusion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorStatus {
    /// GPS velocity test ratio (largest of the three axes).
    pub test_ratio_vel: Real,
    /// GPS horizontal position test ratio.
    pub test_ratio_pos: Real,
    /// Height test ratio of the active height source (baro, else GPS).
    pub test_ratio_hgt: Real,
    /// Magnetic heading test ratio.
    pub test_ratio_mag: Real,
    /// Rangefinder height test ratio.
    pub test_ratio_rng: Real,
    /// ESTIMATOR_STATUS_FLAGS bits ([`flags`]).
    pub flags: u16,
    /// Horizontal position accuracy (1 sigma, sqrt(P_nn + P_ee)), m.
    pub pos_horiz_accuracy_m: Real,
    /// Vertical position accuracy (1 sigma, sqrt(P_dd)), m.
    pub pos_vert_accuracy_m: Real,
    /// Tilt and heading aligned, and (with GPS checks passed) the horizontal position aided and
    /// within EKF2_REQ_EPH: what the pre-arm check "ekf2 not ready" waits for. True when EKF2_EN = 0.
    pub converged: bool,
    /// GPS passes the EKF2_REQ_* quality checks and its samples are being fused.
    pub gps_ok: bool,
    /// The barometer is being fused (its samples fresh and accepted).
    pub baro_ok: bool,
    /// The magnetometer is being fused (its samples fresh and accepted).
    pub mag_ok: bool,
    /// Innovations of the last fusion of each sensor.
    pub innovations: Innovations,
}

impl Innovations {
    /// No fusion yet: every innovation and variance 0 (a `const`: `Ekf::new`).
    pub const NEW: Self = Self {
        gps_vel_ned_m_s: crate::const_zeros(),
        gps_vel_var_ned: crate::const_zeros(),
        gps_pos_ned_m: crate::const_zeros(),
        gps_pos_var_ned: crate::const_zeros(),
        baro_hgt_m: 0.0,
        baro_hgt_var: 0.0,
        heading_rad: 0.0,
        heading_var: 0.0,
        rng_hgt_m: 0.0,
        rng_hgt_var: 0.0,
    };
}

impl Default for Innovations {
    fn default() -> Self {
        Self::NEW
    }
}

impl Default for EstimatorStatus {
    fn default() -> Self {
        Self::NEW
    }
}

impl EstimatorStatus {
    /// Nothing aligned or fused, every flag clear and every ratio 0 (a `const`: `Ekf::new`).
    pub const NEW: Self = Self {
        test_ratio_vel: 0.0,
        test_ratio_pos: 0.0,
        test_ratio_hgt: 0.0,
        test_ratio_mag: 0.0,
        test_ratio_rng: 0.0,
        flags: 0,
        pos_horiz_accuracy_m: 0.0,
        pos_vert_accuracy_m: 0.0,
        converged: false,
        gps_ok: false,
        baro_ok: false,
        mag_ok: false,
        innovations: Innovations::NEW,
    };

    /// The status reported while the estimator is off (EKF2_EN = 0): the true state is flown, so
    /// everything is good and every test ratio 0.
    pub const fn ideal() -> Self {
        Self {
            flags: flags::ATTITUDE
                | flags::VELOCITY_HORIZ
                | flags::VELOCITY_VERT
                | flags::POS_HORIZ_REL
                | flags::POS_HORIZ_ABS
                | flags::POS_VERT_ABS
                | flags::PRED_POS_HORIZ_REL
                | flags::PRED_POS_HORIZ_ABS,
            converged: true,
            gps_ok: true,
            baro_ok: true,
            mag_ok: true,
            ..Self::NEW
        }
    }
}
