//! Raw sensor samples the board's glue (or the SITL's sensor models) hands the flight software
//! each step, in [`crate::commander::Sensors::raw`]. The onboard estimator
//! ([`crate::estimation`]) builds the state estimate from them when EKF2_EN = 1.
//!
//! Frames and units as everywhere: body FRD, world NED relative to home, SI units (the magnetic
//! field in gauss, as PX4's `sensor_mag`). Every type is `Copy + Default`; a sample whose values
//! are not finite is rejected by the estimator (its gating), never trusted.

use crate::{Real, Vec3};

/// One IMU sample: the average angular rate and specific force over `dt_s`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImuSample {
    /// Integration interval of this sample, s, > 0 (the control period at 1 kHz: 0.001).
    pub dt_s: Real,
    /// Angular rate of the body relative to the world, body axes FRD, rad/s (bias included).
    pub gyro_frd_rad_s: Vec3,
    /// Specific force (acceleration minus gravity), body axes FRD, m/s^2: level at rest it reads
    /// (0, 0, -g).
    pub accel_frd_m_s2: Vec3,
}

/// One barometer sample, already converted to altitude.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BaroSample {
    /// Altitude above the home/reference altitude, m, up positive (the sensor's offset and drift
    /// included: the estimator's baro-offset state takes them).
    pub alt_m: Real,
}

/// One magnetometer sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MagSample {
    /// Magnetic field, body axes FRD, gauss (Earth field ~0.2-0.65 G; hard iron included).
    pub field_frd_gauss: Vec3,
}

/// One GPS solution (PX4 `sensor_gps`, already in the local frame of home).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GpsSample {
    /// Antenna position relative to home, NED, m.
    pub pos_ned_m: Vec3,
    /// Velocity, NED, m/s.
    pub vel_ned_m_s: Vec3,
    /// Horizontal position accuracy (1 sigma), m, >= 0.
    pub eph_m: Real,
    /// Vertical position accuracy (1 sigma), m, >= 0.
    pub epv_m: Real,
    /// MAVLink GPS_FIX_TYPE: 0/1 no fix, 2 2D, 3 3D, 4 DGPS, 5 RTK float, 6 RTK fixed.
    pub fix_type: u8,
    /// Satellites used.
    pub satellites: u8,
    /// Time since the measurement was valid (receiver latency), s, >= 0: the estimator fuses the
    /// sample against its state of `age_s` ago (its delayed-state buffer, `docs/estimation.md`).
    pub age_s: Real,
}

/// One rangefinder (distance sensor) sample, pointing down along body z.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RangeSample {
    /// Distance along body +z (down), m, >= 0.
    pub dist_m: Real,
}

/// The new sensor samples of one step; `None` = no new sample this step (a sensor at a lower
/// rate than the control loop, or a failed one).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorFrame {
    /// IMU (gyro and accelerometer), every step when present.
    pub imu: Option<ImuSample>,
    /// Barometer.
    pub baro: Option<BaroSample>,
    /// Magnetometer.
    pub mag: Option<MagSample>,
    /// GPS.
    pub gps: Option<GpsSample>,
    /// Rangefinder.
    pub range: Option<RangeSample>,
    /// The Earth's magnetic field at the vehicle, NED, gauss: what PX4 looks up in its World
    /// Magnetic Model table at the GPS position (`geo_lookup`). The estimator latches the last one
    /// given and takes the declination from it (atan2(east, north)); until one is given it uses
    /// EKF2_MAG_DECL. The glue may send it once or with every GPS sample.
    pub mag_ref_ned_gauss: Option<Vec3>,
}
