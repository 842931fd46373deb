//! The preset vehicles: each airframe preset of [`firmware::airframe::Airframe::preset`] with a
//! consistent mass, inertia, motor lag and landing gear, so an octocopter does not fly with quad
//! numbers. May use `firmware` only.
//!
//! # Where the numbers come from (`docs/physics.md`)
//! - `quad-x`: PX4's Gazebo Iris (`iris.sdf`): 1.5 kg, inertia diag(0.029125, 0.029125,
//!   0.055225) kg m^2, arms at (+-0.13, +-0.22) m (0.2555 m from the centre).
//! - `hexa-x`: the mass of PX4's Gazebo Typhoon H480 (`typhoon_h480.sdf`, 2.02 kg). Its SDF inertia
//!   (diag(0.011, 0.015, 0.021)) is the body alone, smaller than the Iris's with arms and motors,
//!   so it is not used; instead the Iris inertia is scaled as a body with arms and motors,
//!   `I = I_iris (m / m_iris) (l / l_iris)^2` (inertia goes as mass times arm length squared).
//! - `octo-x`: no PX4 Gazebo octo; the Iris (4 arms, 1.5 kg) and the Typhoon (6 arms, 2.02 kg)
//!   give 0.26 kg per arm with motor and a 0.46 kg core, so 8 arms: 0.46 + 8 x 0.26 = 2.54 kg;
//!   inertia by the same scaling.
//! - `quad-plus`: the Iris mass, inertia scaled to its 0.25 m arms.
//! - Motor time constant 0.02 s for all (the same motors; PX4's Gazebo motor model uses 0.0125 s
//!   spinning up and 0.025 s down), landing gear 0.1 m (the default SITL vehicle).
//!
//! Hover thrust over the rotors' maximum (7.07 N each, [`Airframe::max_thrust_n`]): quad 52 %,
//! hexa 47 %, octo 44 %.

use firmware::airframe::Airframe;
use firmware::{Mat3, Vec3};

use super::disturbance::DEFAULT_DRAG_AREA_M2;
use super::params::PlantParams;

/// Iris mass, kg (PX4 Gazebo `iris.sdf`).
const IRIS_MASS_KG: f64 = 1.5;
/// Iris inertia diagonal, FRD, kg m^2 (PX4 Gazebo `iris.sdf`).
const IRIS_INERTIA_KGM2: [f64; 3] = [0.029125, 0.029125, 0.055225];
/// Iris arm length, m: |(0.13, 0.22)|.
const IRIS_ARM_M: f64 = 0.255_538_646_3;
/// Arm length of the quad-plus, hexa-x and octo-x presets, m (`firmware::airframe`).
const PRESET_ARM_M: f64 = 0.25;
/// Typhoon H480 mass, kg (PX4 Gazebo `typhoon_h480.sdf`).
const TYPHOON_MASS_KG: f64 = 2.02;
/// Octo mass, kg: 0.46 kg core + 8 x 0.26 kg arms (see the module doc).
const OCTO_MASS_KG: f64 = 2.54;
/// Motor time constant of every preset, s.
const MOTOR_TIME_CONSTANT_S: f64 = 0.02;
/// Landing gear height of every preset, m.
const LANDING_GEAR_HEIGHT_M: f64 = 0.1;

/// A preset vehicle: the true (and nominal) model of one airframe preset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PresetVehicle {
    /// Rotor geometry, coefficients and speed limits ([`Airframe::preset`]).
    pub airframe: Airframe,
    /// Mass, kg, > 0.
    pub mass_kg: f64,
    /// Inertia about the centre of mass, body FRD, kg m^2 (diagonal, positive).
    pub inertia_frd_kgm2: Mat3,
    /// Motor time constant, s, > 0.
    pub motor_time_constant_s: f64,
    /// Centre of mass above the landing gear, m, >= 0.
    pub landing_gear_height_m: f64,
}

impl PresetVehicle {
    /// Plant parameters for this vehicle: its mass, inertia, motor lag, landing gear and the body
    /// drag area [`DEFAULT_DRAG_AREA_M2`]; no surfaces, no constant wrench.
    pub fn plant_params(&self) -> PlantParams {
        let mut p = PlantParams::new(self.airframe, self.mass_kg, self.inertia_frd_kgm2);
        p.motor_time_constant_s = self.motor_time_constant_s;
        p.landing_gear_height_m = self.landing_gear_height_m;
        p.drag_area_m2 = DEFAULT_DRAG_AREA_M2;
        p
    }
}

/// Iris inertia scaled to mass `m_kg` and arm `l_m`: `I_iris (m / m_iris) (l / l_iris)^2`.
fn scaled_inertia(m_kg: f64, l_m: f64) -> Mat3 {
    let k = (m_kg / IRIS_MASS_KG) * (l_m / IRIS_ARM_M).powi(2);
    Mat3::from_diagonal(&(Vec3::from(IRIS_INERTIA_KGM2) * k))
}

/// The preset `name` (`quad-x`, `quad-plus`, `hexa-x`, `octo-x`; see
/// [`firmware::airframe::PRESET_NAMES`]), `None` for any other name.
pub fn preset(name: &str) -> Option<PresetVehicle> {
    let airframe = Airframe::preset(name)?;
    let (mass_kg, inertia_frd_kgm2) = match name {
        "quad-x" => (
            IRIS_MASS_KG,
            Mat3::from_diagonal(&Vec3::from(IRIS_INERTIA_KGM2)),
        ),
        "quad-plus" => (IRIS_MASS_KG, scaled_inertia(IRIS_MASS_KG, PRESET_ARM_M)),
        "hexa-x" => (
            TYPHOON_MASS_KG,
            scaled_inertia(TYPHOON_MASS_KG, PRESET_ARM_M),
        ),
        "octo-x" => (OCTO_MASS_KG, scaled_inertia(OCTO_MASS_KG, PRESET_ARM_M)),
        _ => return None,
    };
    Some(PresetVehicle {
        airframe,
        mass_kg,
        inertia_frd_kgm2,
        motor_time_constant_s: MOTOR_TIME_CONSTANT_S,
        landing_gear_height_m: LANDING_GEAR_HEIGHT_M,
    })
}
