//! Injected sensor failures (MAV_CMD_INJECT_FAILURE on a sensor unit) and what each does to the
//! samples a model delivers: OFF (no samples), STUCK (the last delivered value again, at the
//! sensor's rate), GARBAGE (alternately NaN and uniform values over the sensor's range), WRONG
//! (a fixed offset, [`wrong_offset`]), SLOW (half the sample rate), OK (healthy again). The
//! decisions are written in `docs/estimation.md`. May use `firmware` math types and
//! [`super::noise`].

use super::noise::Noise;
use firmware::Vec3;

/// What an injected failure makes a sensor do.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SensorFault {
    /// Healthy.
    #[default]
    Ok,
    /// No samples.
    Off,
    /// The last delivered value, repeated.
    Stuck,
    /// NaN or random values.
    Garbage,
    /// A fixed offset.
    Wrong,
    /// Half the sample rate.
    Slow,
}

impl SensorFault {
    /// The sample-rate factor of this fault (0.5 for SLOW, 1 otherwise).
    pub fn rate_factor(self) -> f64 {
        if self == SensorFault::Slow {
            0.5
        } else {
            1.0
        }
    }
}

/// A simulated sensor unit (PX4's `FAILURE_UNIT_SENSOR_*` that exist here).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SensorUnit {
    /// FAILURE_UNIT_SENSOR_GYRO (0).
    Gyro,
    /// FAILURE_UNIT_SENSOR_ACCEL (1).
    Accel,
    /// FAILURE_UNIT_SENSOR_MAG (2).
    Mag,
    /// FAILURE_UNIT_SENSOR_BARO (3).
    Baro,
    /// FAILURE_UNIT_SENSOR_GPS (4).
    Gps,
    /// FAILURE_UNIT_SENSOR_DISTANCE_SENSOR (7).
    Range,
}

impl SensorUnit {
    /// The unit of PX4's `FAILURE_UNIT` number, if it is simulated.
    pub fn from_failure_unit(u: u8) -> Option<Self> {
        Some(match u {
            0 => Self::Gyro,
            1 => Self::Accel,
            2 => Self::Mag,
            3 => Self::Baro,
            4 => Self::Gps,
            7 => Self::Range,
            _ => return None,
        })
    }
}

/// The fault of every unit; `Default` is all healthy.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SensorFaults {
    /// Gyroscope.
    pub gyro: SensorFault,
    /// Accelerometer.
    pub accel: SensorFault,
    /// Magnetometer.
    pub mag: SensorFault,
    /// Barometer.
    pub baro: SensorFault,
    /// GPS.
    pub gps: SensorFault,
    /// Rangefinder.
    pub range: SensorFault,
}

impl SensorFaults {
    /// Sets the fault of `unit`.
    pub fn set(&mut self, unit: SensorUnit, f: SensorFault) {
        *self.get_mut(unit) = f;
    }

    /// The fault of `unit`.
    pub fn get(&self, unit: SensorUnit) -> SensorFault {
        let mut c = *self;
        *c.get_mut(unit)
    }

    fn get_mut(&mut self, unit: SensorUnit) -> &mut SensorFault {
        match unit {
            SensorUnit::Gyro => &mut self.gyro,
            SensorUnit::Accel => &mut self.accel,
            SensorUnit::Mag => &mut self.mag,
            SensorUnit::Baro => &mut self.baro,
            SensorUnit::Gps => &mut self.gps,
            SensorUnit::Range => &mut self.range,
        }
    }
}

/// The WRONG offset of `unit`, in its unit, applied to x (and to the scalar sensors' value):
/// gyro 0.2 rad/s, accel 2 m/s^2, mag 0.3 gauss, baro 20 m, GPS 50 m north (position) and
/// 0 m/s (velocity), rangefinder 3 m.
pub fn wrong_offset(unit: SensorUnit) -> f64 {
    match unit {
        SensorUnit::Gyro => 0.2,
        SensorUnit::Accel => 2.0,
        SensorUnit::Mag => 0.3,
        SensorUnit::Baro => 20.0,
        SensorUnit::Gps => 50.0,
        SensorUnit::Range => 3.0,
    }
}

/// A GARBAGE value for a sensor of range `+-range`: NaN on even `count`, else uniform in the range.
pub fn garbage(noise: &mut Noise, count: u64, range: f64) -> f64 {
    if count.is_multiple_of(2) {
        f64::NAN
    } else {
        (2.0 * noise.uniform() - 1.0) * range
    }
}

/// [`garbage`] on the three axes.
pub fn garbage_vec3(noise: &mut Noise, count: u64, range: f64) -> Vec3 {
    Vec3::new(
        garbage(noise, count, range),
        garbage(noise, count, range),
        garbage(noise, count, range),
    )
}
