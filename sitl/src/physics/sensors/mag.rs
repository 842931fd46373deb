//! Magnetometer: the Earth's field at home in body axes, plus a hard-iron offset and noise.
//!
//! # Field model
//! The IGRF-13 (epoch 2020) centred tilted dipole: the degree-1 Gauss coefficients
//! `g10 = -29404.8 nT`, `g11 = -1450.9 nT`, `h11 = 4652.5 nT`. With `k = (g11, h11, g10)` in
//! ECEF and `r` the unit position on the sphere of radius `a`, the potential
//! `V = a (k . r) (a/r)^2` gives `B = 3 (k . r) r - k` at the surface (the altitude of a multirotor
//! changes it by less than 0.1 %, ignored). Rotated into NED at home it gives the field of a
//! dipole Earth: at Zurich (47.40 N, 8.55 E) N 0.194, E -0.048, D 0.443 gauss (WMM 2020: 0.216,
//! 0.012, 0.425): strength within 2 %, inclination 66.4 deg (WMM 63.0), declination -14 deg
//! (WMM +3): the non-dipole part of the real field, which a dipole cannot have. The flight
//! software is given this same field as its reference (so the heading is right); a user
//! comparing with WMM should expect that declination error. Constant over the flight area.
//!
//! # Measurement
//! `y = R^T B_ned + hard_iron + sigma n`, body FRD, gauss (`SIM_MAG_OFFSET_X/Y/Z` in PX4 is the
//! hard-iron offset). May use `firmware` math types and [`super::noise`].

use super::noise::{Noise, Schedule};
use firmware::{Mat3, Vec3};

/// IGRF-13 degree-1 Gauss coefficients (g10, g11, h11), epoch 2020, nT.
pub const IGRF_DIPOLE_NT: (f64, f64, f64) = (-29_404.8, -1_450.9, 4_652.5);

/// The dipole field at geodetic `lat_deg`, `lon_deg` (treated as geocentric), NED, gauss.
pub fn earth_field_ned_gauss(lat_deg: f64, lon_deg: f64) -> Vec3 {
    let (g10, g11, h11) = IGRF_DIPOLE_NT;
    let k = Vec3::new(g11, h11, g10);
    let (sp, cp) = lat_deg.to_radians().sin_cos();
    let (sl, cl) = lon_deg.to_radians().sin_cos();
    let r = Vec3::new(cp * cl, cp * sl, sp);
    let b_ecef_nt = r * (3.0 * k.dot(&r)) - k;
    // Rows: the north, east and down unit vectors in ECEF.
    let ecef_to_ned = Mat3::new(
        -sp * cl,
        -sp * sl,
        cp,
        -sl,
        cl,
        0.0,
        -cp * cl,
        -cp * sl,
        -sp,
    );
    ecef_to_ned * b_ecef_nt * 1e-5
}

/// Magnetometer parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MagParams {
    /// White noise per axis, gauss (1 sigma), >= 0.
    pub noise_gauss: f64,
    /// Hard-iron offset, body FRD, gauss.
    pub hard_iron_frd_gauss: Vec3,
    /// Sample rate, Hz, > 0.
    pub rate_hz: f64,
}

impl MagParams {
    /// No noise, no offset, 50 Hz.
    pub fn ideal() -> Self {
        Self {
            noise_gauss: 0.0,
            hard_iron_frd_gauss: Vec3::zeros(),
            rate_hz: 50.0,
        }
    }

    /// PX4-like: 0.005 gauss noise (the Gazebo-classic magnetometer plugin's 4e-4 gauss/sqrt(Hz)
    /// at 50-100 Hz), no hard iron (PX4's `SIM_MAG_OFFSET_*` default 0), 50 Hz.
    pub fn px4_default() -> Self {
        Self {
            noise_gauss: 0.005,
            ..Self::ideal()
        }
    }
}

/// The magnetometer model.
#[derive(Clone, Debug)]
pub struct Mag {
    p: MagParams,
    field_ned_gauss: Vec3,
    /// Sample clock.
    pub schedule: Schedule,
    noise: Noise,
}

impl Mag {
    /// The model of `p` at home `lat_deg`, `lon_deg`, drawing from `noise`.
    pub fn new(p: &MagParams, lat_deg: f64, lon_deg: f64, noise: Noise) -> Self {
        Self {
            p: *p,
            field_ned_gauss: earth_field_ned_gauss(lat_deg, lon_deg),
            schedule: Schedule::new(p.rate_hz),
            noise,
        }
    }

    /// The reference field at home, NED, gauss.
    pub fn field_ned_gauss(&self) -> Vec3 {
        self.field_ned_gauss
    }

    /// A sample with the attitude `rot_frd_to_ned`, body FRD, gauss.
    pub fn measure(&mut self, rot_frd_to_ned: &Mat3) -> Vec3 {
        rot_frd_to_ned.transpose() * self.field_ned_gauss
            + self.p.hard_iron_frd_gauss
            + self.noise.vec3(&Vec3::repeat(self.p.noise_gauss))
    }
}
