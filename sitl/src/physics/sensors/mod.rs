//! Sensor models of the plant: IMU ([`imu`]), barometer ([`baro`]), magnetometer ([`mag`]), GPS
//! ([`gps`]) and an optional downward rangefinder ([`range`]), seeded and deterministic, and the
//! injected sensor failures ([`faults`]).
//!
//! [`SensorSuite::step`] is called once per tick with the true state ([`Truth`]) and returns the
//! samples that are due (a `firmware::sensors::SensorFrame`: `None` = no new sample; the reference field
//! `mag_ref_ned_gauss` comes with every GPS sample, as PX4 looks up its WMM at the GPS position); the flight software gets them as
//! `Sensors.raw`. Every model draws from its own ChaCha8 stream of [`SensorConfig::seed`]
//! ([`noise`]), so the same seed and the same tick times give bit-identical samples, and an ideal
//! sensor (all noise 0) draws nothing. [`SensorConfig::ideal`] (no noise, bias, offset or
//! latency) is the headless default, so seed reproductions are unchanged;
//! [`SensorConfig::px4_default`] is the realtime SITL's. Models, defaults and the parameters that
//! set them: `docs/estimation.md`. May use `firmware` only (math and state types). Frames: world
//! NED relative to home, body FRD. Units SI; the magnetic field in gauss.

pub mod baro;
pub mod calibration;
pub mod faults;
pub mod gps;
pub mod imu;
pub mod mag;
pub mod noise;
pub mod range;
#[cfg(test)]
mod tests;

use baro::{Baro, BaroParams};
use calibration::AccelCalibration;
use faults::{garbage, garbage_vec3, wrong_offset, SensorFault, SensorFaults, SensorUnit};
use firmware::sensors::{BaroSample, GpsSample, ImuSample, MagSample, RangeSample, SensorFrame};
use firmware::state::VehicleState;
use firmware::Vec3;
use gps::{Gps, GpsParams};
use imu::{Imu, ImuParams};
use mag::{Mag, MagParams};
use noise::Noise;
use range::{Range, RangeParams};

/// Every parameter of the sensor models.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorConfig {
    /// IMU.
    pub imu: ImuParams,
    /// Barometer.
    pub baro: BaroParams,
    /// Magnetometer.
    pub mag: MagParams,
    /// GPS.
    pub gps: GpsParams,
    /// Rangefinder; None = not fitted.
    pub range: Option<RangeParams>,
    /// Seed of every noise stream.
    pub seed: u64,
    /// Home latitude / longitude, deg (the magnetic field is computed there).
    pub home_lat_deg: f64,
    /// See `home_lat_deg`.
    pub home_lon_deg: f64,
}

/// Which set of defaults (the scenario key `sensors.model`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SensorModel {
    /// Perfect sensors ([`SensorConfig::ideal`]).
    Ideal,
    /// PX4-like noise ([`SensorConfig::px4_default`]).
    Px4Default,
}

impl SensorModel {
    /// The model named `name` ("ideal" or "px4-default").
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "ideal" => Some(Self::Ideal),
            "px4-default" => Some(Self::Px4Default),
            _ => None,
        }
    }

    /// Its configuration with `seed` at home `lat_deg`, `lon_deg`.
    pub fn config(self, seed: u64, lat_deg: f64, lon_deg: f64) -> SensorConfig {
        let mut c = match self {
            Self::Ideal => SensorConfig::ideal(),
            Self::Px4Default => SensorConfig::px4_default(),
        };
        c.seed = seed;
        c.home_lat_deg = lat_deg;
        c.home_lon_deg = lon_deg;
        c
    }
}

/// PX4's default SITL home (Zurich), deg.
pub const PX4_HOME_LAT_LON_DEG: (f64, f64) = (47.397_742, 8.545_594);

impl SensorConfig {
    /// Perfect sensors at PX4's default home, no rangefinder, seed 0.
    pub fn ideal() -> Self {
        Self {
            imu: ImuParams::ideal(),
            baro: BaroParams::ideal(),
            mag: MagParams::ideal(),
            gps: GpsParams::ideal(),
            range: None,
            seed: 0,
            home_lat_deg: PX4_HOME_LAT_LON_DEG.0,
            home_lon_deg: PX4_HOME_LAT_LON_DEG.1,
        }
    }

    /// PX4-like noise on every sensor (see each model's `px4_default`), no rangefinder.
    pub fn px4_default() -> Self {
        Self {
            imu: ImuParams::px4_default(),
            baro: BaroParams::px4_default(),
            mag: MagParams::px4_default(),
            gps: GpsParams::px4_default(),
            ..Self::ideal()
        }
    }
}

/// The truth a tick's samples are taken of.
#[derive(Clone, Copy, Debug)]
pub struct Truth {
    /// True state; position relative to home (NED, m; z = 0 at rest on the spawn point).
    pub state: VehicleState,
    /// True acceleration of the centre of mass, world NED, m/s^2 (contact reaction included).
    pub accel_ned_m_s2: Vec3,
    /// Gravity, m/s^2.
    pub gravity_m_s2: f64,
    /// Landing-gear height above the surface below, m (None: no surface).
    pub gear_height_m: Option<f64>,
}

/// The sensor models of one vehicle, their injected faults and their last delivered samples.
#[derive(Clone, Debug)]
pub struct SensorSuite {
    cfg: SensorConfig,
    imu: Imu,
    baro: Baro,
    mag: Mag,
    gps: Gps,
    range: Option<Range>,
    faults: SensorFaults,
    garbage: Noise,
    garbage_count: u64,
    /// The last sample each sensor delivered (held for STUCK and for telemetry).
    last: SensorFrame,
    /// The six-point accelerometer calibration done at start-up ([`calibration`]).
    accel_cal: AccelCalibration,
}

impl SensorSuite {
    /// The models of `cfg` (turn-on biases and scale errors are drawn now).
    pub fn new(cfg: &SensorConfig) -> Self {
        let s = cfg.seed;
        let imu = Imu::new(&cfg.imu, Noise::new(s, 1));
        let accel_cal = AccelCalibration::six_point(
            &cfg.imu.accel,
            cfg.imu.rate_hz,
            &imu.biases().1,
            &imu.scale_errors().1,
            firmware::GRAVITY_M_S2,
            &mut Noise::new(s, 7),
        );
        Self {
            cfg: *cfg,
            imu,
            baro: Baro::new(&cfg.baro, Noise::new(s, 2)),
            mag: Mag::new(
                &cfg.mag,
                cfg.home_lat_deg,
                cfg.home_lon_deg,
                Noise::new(s, 3),
            ),
            gps: Gps::new(&cfg.gps, Noise::new(s, 4)),
            range: cfg.range.map(|p| Range::new(&p, Noise::new(s, 5))),
            faults: SensorFaults::default(),
            garbage: Noise::new(s, 6),
            garbage_count: 0,
            last: SensorFrame::default(),
            accel_cal,
        }
    }

    /// The accelerometer calibration done at start-up (the CAL_ACC0_* values a calibrated
    /// vehicle boots with; [`calibration`]).
    pub fn accel_calibration(&self) -> &AccelCalibration {
        &self.accel_cal
    }

    /// The configuration.
    pub fn config(&self) -> &SensorConfig {
        &self.cfg
    }

    /// The injected faults.
    pub fn faults(&self) -> SensorFaults {
        self.faults
    }

    /// Replaces the injected faults (OFF on the GPS drops the fixes in flight).
    pub fn set_faults(&mut self, f: SensorFaults) {
        if f.gps == SensorFault::Off {
            self.gps.clear();
        }
        self.faults = f;
    }

    /// The magnetic reference field at home, NED, gauss.
    pub fn mag_field_ned_gauss(&self) -> Vec3 {
        self.mag.field_ned_gauss()
    }

    /// The true IMU biases (gyro rad/s, accel m/s^2), body FRD.
    pub fn imu_biases(&self) -> (Vec3, Vec3) {
        self.imu.biases()
    }

    /// The last sample each sensor delivered (any age).
    pub fn last(&self) -> &SensorFrame {
        &self.last
    }

    /// The samples due at `now_s` (s, increasing) of the truth `t`, with the injected faults.
    pub fn step(&mut self, now_s: f64, t: &Truth) -> SensorFrame {
        let f = self.faults;
        let mut out = SensorFrame {
            imu: self.step_imu(now_s, t),
            ..SensorFrame::default()
        };
        if let Some(h) = self.baro.schedule.due(now_s, f.baro.rate_factor()) {
            let alt = -t.state.pos_ned_m.z;
            let y = self.baro.measure(alt, t.gear_height_m, h);
            let last = self.last.baro.map(|b| b.alt_m);
            out.baro = self
                .scalar(SensorUnit::Baro, y, last, 1e4)
                .map(|alt_m| BaroSample { alt_m });
        }
        if let Some(_h) = self.mag.schedule.due(now_s, f.mag.rate_factor()) {
            let y = self.mag.measure(&t.state.rot_frd_to_ned);
            let last = self.last.mag.map(|m| m.field_frd_gauss);
            out.mag = self
                .vector(SensorUnit::Mag, y, last, 2.0)
                .map(|field_frd_gauss| MagSample { field_frd_gauss });
        }
        out.gps = self.step_gps(now_s, t);
        out.mag_ref_ned_gauss = out.gps.map(|_| self.mag.field_ned_gauss());
        if let Some(r) = self.range.as_mut() {
            if let Some(_h) = r.schedule.due(now_s, f.range.rate_factor()) {
                if let Some(y) = r.measure(t.gear_height_m, &t.state.rot_frd_to_ned) {
                    let last = self.last.range.map(|r| r.dist_m);
                    out.range = self
                        .scalar(SensorUnit::Range, y, last, 100.0)
                        .map(|dist_m| RangeSample { dist_m });
                }
            }
        }
        self.remember(&out);
        out
    }

    fn step_imu(&mut self, now_s: f64, t: &Truth) -> Option<ImuSample> {
        let f = self.faults;
        let slow = f.gyro.rate_factor().min(f.accel.rate_factor());
        let h = self.imu.schedule.due(now_s, slow)?;
        let mut y = self
            .imu
            .measure(&t.state, &t.accel_ned_m_s2, t.gravity_m_s2, h);
        let last = self.last.imu;
        y.gyro_frd_rad_s = self.vector(
            SensorUnit::Gyro,
            y.gyro_frd_rad_s,
            last.map(|l| l.gyro_frd_rad_s),
            imu::GYRO_RANGE_RAD_S,
        )?;
        y.accel_frd_m_s2 = self.vector(
            SensorUnit::Accel,
            y.accel_frd_m_s2,
            last.map(|l| l.accel_frd_m_s2),
            imu::ACCEL_RANGE_M_S2,
        )?;
        Some(y)
    }

    fn step_gps(&mut self, now_s: f64, t: &Truth) -> Option<GpsSample> {
        let f = self.faults.gps;
        if let Some(h) = self.gps.schedule.due(now_s, f.rate_factor()) {
            if f != SensorFault::Off {
                self.gps.take(now_s, &t.state, h);
            }
        }
        let mut r = self.gps.release(now_s)?;
        match f {
            SensorFault::Stuck => {
                if let Some(l) = self.last.gps {
                    r = GpsSample {
                        age_s: r.age_s,
                        ..l
                    };
                }
            }
            SensorFault::Garbage => {
                let c = self.next_garbage();
                let n = &mut self.garbage;
                r.pos_ned_m = garbage_vec3(n, c, 1e4);
                r.vel_ned_m_s = garbage_vec3(n, c, 100.0);
            }
            SensorFault::Wrong => r.pos_ned_m.x += wrong_offset(SensorUnit::Gps),
            _ => {}
        }
        Some(r)
    }

    /// A scalar sample `y` of `unit` through its fault; `last` its last delivered value, `range`
    /// the span of its garbage.
    fn scalar(&mut self, unit: SensorUnit, y: f64, last: Option<f64>, range: f64) -> Option<f64> {
        match self.faults.get(unit) {
            SensorFault::Off => None,
            SensorFault::Stuck => Some(last.unwrap_or(y)),
            SensorFault::Garbage => {
                let c = self.next_garbage();
                Some(garbage(&mut self.garbage, c, range))
            }
            SensorFault::Wrong => Some(y + wrong_offset(unit)),
            SensorFault::Ok | SensorFault::Slow => Some(y),
        }
    }

    /// [`Self::scalar`] for a three-axis sample (WRONG offsets x).
    fn vector(
        &mut self,
        unit: SensorUnit,
        y: Vec3,
        last: Option<Vec3>,
        range: f64,
    ) -> Option<Vec3> {
        match self.faults.get(unit) {
            SensorFault::Off => None,
            SensorFault::Stuck => Some(last.unwrap_or(y)),
            SensorFault::Garbage => {
                let c = self.next_garbage();
                Some(garbage_vec3(&mut self.garbage, c, range))
            }
            SensorFault::Wrong => Some(y + Vec3::new(wrong_offset(unit), 0.0, 0.0)),
            SensorFault::Ok | SensorFault::Slow => Some(y),
        }
    }

    /// Counts GARBAGE samples (even: NaN, odd: random).
    fn next_garbage(&mut self) -> u64 {
        self.garbage_count = self.garbage_count.wrapping_add(1);
        self.garbage_count
    }

    fn remember(&mut self, r: &SensorFrame) {
        let l = &mut self.last;
        l.imu = r.imu.or(l.imu);
        l.baro = r.baro.or(l.baro);
        l.mag = r.mag.or(l.mag);
        l.gps = r.gps.or(l.gps);
        l.range = r.range.or(l.range);
        l.mag_ref_ned_gauss = r.mag_ref_ned_gauss.or(l.mag_ref_ned_gauss);
    }
}
