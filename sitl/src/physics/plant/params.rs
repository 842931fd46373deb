//! Plant parameters ([`PlantParams`]): the true vehicle and world, their validation and the
//! errors ([`PlantError`]) the plant reports for bad parameters or states.
//!
//! May use `firmware` (airframe, math types) and [`crate::physics::environment`]; nothing else.

use crate::physics::environment::{Environment, EnvironmentError};
use firmware::airframe::Airframe;
use firmware::{Mat3, Vec3, GRAVITY_M_S2};

use super::rigid_body::all_finite;

/// The true vehicle and world. (Not `Copy`: the environment holds a list of boxes.)
#[derive(Clone, Debug, PartialEq)]
pub struct PlantParams {
    /// True rotor geometry, coefficients and speed limits.
    pub airframe: Airframe,
    /// True mass, kg, > 0.
    pub mass_kg: f64,
    /// True inertia about the centre of mass in body axes FRD, kg m^2, symmetric positive definite.
    pub inertia_frd_kgm2: Mat3,
    /// Motor time constant tau of `w_dot = (w_cmd - w) / tau`, s, >= 0; 0 = ideal motors.
    pub motor_time_constant_s: f64,
    /// Constant external force in the world frame NED, N.
    pub force_ned_n: Vec3,
    /// Constant external torque in the body frame FRD, N m.
    pub torque_frd_nm: Vec3,
    /// Gravity, m/s^2 (9.81), along world +z (down).
    pub gravity_m_s2: f64,
    /// Height of the centre of mass above the lowest point of the landing gear with the vehicle
    /// level, m, >= 0 (0 = contact at the centre of mass). Default 0.
    pub landing_gear_height_m: f64,
    /// Height of the vehicle's highest point (propeller tips) above the centre of mass, m, >= 0:
    /// what touches a ceiling. Default 0.
    pub top_height_m: f64,
    /// Ground, ceiling and boxes (contact, ground and ceiling effect). Default: empty space.
    pub environment: Environment,
    /// Body drag area `Cd A`, m^2, >= 0: drag `-1/2 rho CdA |v_rel| v_rel` against the air
    /// (`super::disturbance`). Default 0 (no air); the presets use
    /// [`super::disturbance::DEFAULT_DRAG_AREA_M2`].
    pub drag_area_m2: f64,
}

impl PlantParams {
    /// An undisturbed plant with ideal motors and standard gravity.
    pub fn new(airframe: Airframe, mass_kg: f64, inertia_frd_kgm2: Mat3) -> Self {
        Self {
            airframe,
            mass_kg,
            inertia_frd_kgm2,
            motor_time_constant_s: 0.0,
            force_ned_n: Vec3::zeros(),
            torque_frd_nm: Vec3::zeros(),
            gravity_m_s2: GRAVITY_M_S2,
            landing_gear_height_m: 0.0,
            top_height_m: 0.0,
            environment: Environment::default(),
            drag_area_m2: 0.0,
        }
    }

    /// Checks every value; `Ok` means the plant can integrate these parameters.
    pub fn validate(&self) -> Result<(), PlantError> {
        self.inertia_inverse().map(|_| ())
    }

    /// Validates and returns the inverse inertia (symmetric).
    pub(super) fn inertia_inverse(&self) -> Result<Mat3, PlantError> {
        if !(self.mass_kg.is_finite() && self.mass_kg > 0.0) {
            return Err(PlantError::Mass);
        }
        let tau = self.motor_time_constant_s;
        if !(tau.is_finite() && tau >= 0.0) {
            return Err(PlantError::MotorTimeConstant);
        }
        if !all_finite(&self.force_ned_n) {
            return Err(PlantError::ExternalForce);
        }
        if !all_finite(&self.torque_frd_nm) {
            return Err(PlantError::ExternalTorque);
        }
        if !(self.drag_area_m2.is_finite() && self.drag_area_m2 >= 0.0) {
            return Err(PlantError::DragArea);
        }
        if !self.gravity_m_s2.is_finite() {
            return Err(PlantError::Gravity);
        }
        let gear = self.landing_gear_height_m;
        if !(gear.is_finite() && gear >= 0.0) {
            return Err(PlantError::LandingGear);
        }
        let top = self.top_height_m;
        if !(top.is_finite() && top >= 0.0) {
            return Err(PlantError::LandingGear);
        }
        self.environment
            .validate()
            .map_err(PlantError::Environment)?;
        let (lo, hi) = (self.airframe.omega_min_rad_s, self.airframe.omega_max_rad_s);
        if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
            return Err(PlantError::SpeedLimits);
        }
        let i = self.inertia_frd_kgm2;
        if !i.iter().all(|v| v.is_finite()) {
            return Err(PlantError::Inertia);
        }
        let scale = i.amax();
        if (i - i.transpose()).amax() > 1e-9 * scale {
            return Err(PlantError::Inertia);
        }
        let chol = nalgebra::Cholesky::new(i).ok_or(PlantError::Inertia)?;
        let inv = chol.inverse();
        if !inv.iter().all(|v| v.is_finite()) {
            return Err(PlantError::Inertia);
        }
        Ok((inv + inv.transpose()) * 0.5)
    }
}

/// Why the plant refused parameters or a state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantError {
    /// Mass not finite or <= 0.
    Mass,
    /// Inertia not finite, not symmetric, or not positive definite.
    Inertia,
    /// Motor time constant not finite or < 0.
    MotorTimeConstant,
    /// External force not finite.
    ExternalForce,
    /// External torque not finite.
    ExternalTorque,
    /// Gravity not finite.
    Gravity,
    /// Airframe speed limits not finite, omega_min < 0 or omega_max <= omega_min.
    SpeedLimits,
    /// Vehicle state not finite, or its attitude not a rotation matrix (to 1e-6).
    State,
    /// Landing gear height or top height not finite or < 0.
    LandingGear,
    /// An invalid environment (surface or effect parameter).
    Environment(EnvironmentError),
    /// Drag area not finite or < 0.
    DragArea,
    /// Wind not finite or faster than `disturbance::MAX_WIND_M_S`.
    Wind,
    /// Gust amplitude not finite, < 0 or above `disturbance::MAX_GUST_M_S`.
    Gust,
    /// Payload not finite, < 0, or not below `disturbance::MAX_PAYLOAD_MASS_RATIO` x the mass.
    Payload,
    /// Rotor index at or beyond the rotor count.
    RotorIndex,
}

impl core::fmt::Display for PlantError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let s = match self {
            Self::Mass => "plant mass must be finite and > 0",
            Self::Inertia => "plant inertia must be finite, symmetric and positive definite",
            Self::MotorTimeConstant => "motor time constant must be finite and >= 0",
            Self::ExternalForce => "external force must be finite (and at most 1000 N)",
            Self::ExternalTorque => "external torque must be finite (and at most 100 N m)",
            Self::Gravity => "gravity must be finite",
            Self::SpeedLimits => "rotor speed limits must be finite with 0 <= omega_min < omega_max",
            Self::State => {
                "vehicle state must be finite with a rotation matrix as attitude (R^T R = I, det +1)"
            }
            Self::LandingGear => "landing gear and top heights must be finite and >= 0",
            Self::Environment(e) => return write!(f, "environment: {e}"),
            Self::DragArea => "drag area must be finite and >= 0",
            Self::Wind => "wind must be finite and at most 50 m/s",
            Self::Gust => "gust amplitude must be finite and in [0, 20] m/s",
            Self::Payload => "payload must be finite, >= 0 and below 10 times the vehicle mass",
            Self::RotorIndex => "rotor index must be below the rotor count",
        };
        f.write_str(s)
    }
}

impl std::error::Error for PlantError {}
