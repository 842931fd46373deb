//! What vehicle the SITL flies ([`VehicleDescription`]): the nominal model the flight software
//! knows and the true plant, from an airframe preset (`--airframe`) or a vehicle file
//! (`--vehicle FILE.toml`).
//!
//! - A preset (`quad-x`, `quad-plus`, `hexa-x`, `octo-x`) takes its mass, inertia, motor lag and
//!   gear height from `physics::plant::presets` (one home for those numbers); nominal = true.
//! - An airframe TOML file (`--airframe FILE`) has rotors but no mass: it takes the numbers of
//!   the preset with its rotor count (4 quad-x, 6 hexa-x, 8 octo-x, else quad-x).
//! - A vehicle file is a scenario file (same schema, same validation, a bad key or value exits 2
//!   naming it); the SITL reads its `[vehicle]` (nominal model), `[plant]` (the true vehicle: its
//!   mass, inertia, airframe, motor lag, constant wrench and gear/top heights, so model errors
//!   are real) and `[environment]` (ground, ceiling, boxes, rotor ground/ceiling effect). Keys
//!   left out take the airframe preset's values (not the headless seed defaults), and the ground
//!   is on unless the file says otherwise; `ground = false` is refused (the SITL spawns on the
//!   ground). Body drag (wind): the presets' `Cd A` ([`DEFAULT_DRAG_AREA_M2`]). The other tables (`[controller]`, `[estimator]`, `[trajectory]`, `[output]`) are
//!   ignored: in the SITL those are parameters (OCT_*).
//!
//! Gains: the OCT_K* defaults are tuned for the 1.5 kg Iris-like quad ([`firmware::params`]:
//! `k_x = m w^2`, `k_v = 2 z w m`, `k_R = J w^2`, `k_W = 2 z w J`). [`VehicleDescription::tune`]
//! scales them with the nominal mass and inertia so every vehicle gets the same w and z.
//!
//! May use [`crate::headless::scenario`] (parsing, validation), [`crate::physics`] and `firmware`.

use crate::headless::scenario::{load_airframe, Scenario, ScenarioError, ScenarioErrorKind};
use crate::physics::environment::Environment;
use crate::physics::plant::presets::{preset, PresetVehicle};
use crate::physics::plant::{PlantParams, DEFAULT_DRAG_AREA_M2};
use firmware::params::{ParamId, Params};
use firmware::vehicle::VehicleModel;
use firmware::{Mat3, Vec3};
use std::path::Path;

/// Mass the OCT_K* defaults are tuned for, kg.
pub const GAINS_TUNED_MASS_KG: f64 = 1.5;
/// Principal inertia the OCT_K* defaults are tuned for, FRD, kg m^2.
pub const GAINS_TUNED_INERTIA_KGM2: [f64; 3] = [0.029125, 0.029125, 0.055225];

/// One simulated vehicle: what the flight software believes and what the plant is.
#[derive(Clone, Debug)]
pub struct VehicleDescription {
    /// Preset name or file it came from.
    pub name: String,
    /// The nominal model (allocation and controller).
    pub model: VehicleModel,
    /// The true vehicle and world.
    pub plant: PlantParams,
}

/// The preset that gives a rotor geometry its mass and inertia: by name, else by rotor count.
fn preset_for(name: &str, rotor_count: usize) -> Option<PresetVehicle> {
    preset(name).or_else(|| {
        preset(match rotor_count {
            6 => "hexa-x",
            8 => "octo-x",
            _ => "quad-x",
        })
    })
}

fn no_preset(key: &str) -> ScenarioError {
    ScenarioError {
        path: None,
        kind: ScenarioErrorKind::Invalid {
            key: key.to_string(),
            message: "has no preset vehicle".to_string(),
        },
    }
}

impl VehicleDescription {
    /// `--airframe SPEC`: a preset name or an airframe TOML file, flown with preset numbers.
    pub fn from_airframe(spec: &str) -> Result<Self, ScenarioError> {
        let (name, airframe) = load_airframe(spec, None)?;
        let p = preset_for(&name, airframe.rotor_count()).ok_or_else(|| no_preset("airframe"))?;
        let inertia = p.inertia_frd_kgm2;
        let mut plant = PresetVehicle { airframe, ..p }.plant_params();
        plant.environment = Environment::ground();
        Ok(Self {
            name,
            model: VehicleModel {
                airframe,
                mass_kg: p.mass_kg,
                inertia_frd_kgm2: inertia,
            },
            plant,
        })
    }

    /// `--vehicle FILE`: the `[vehicle]`, `[plant]` and `[environment]` tables of a scenario
    /// file (see the module docs). Errors name the file and the key.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let mut sc = Scenario::from_file(path)?;
        // Which keys the file sets (it parsed as a scenario, so it is valid TOML).
        let text = std::fs::read_to_string(path).unwrap_or_default();
        let raw: toml::Table = text.parse().unwrap_or_default();
        let has = |table: &str, key: &str| {
            raw.get(table)
                .and_then(|t| t.as_table())
                .is_some_and(|t| t.contains_key(key))
        };
        let at = |e: ScenarioError| ScenarioError {
            path: Some(path.to_path_buf()),
            ..e
        };
        let nominal = sc.vehicle_airframe().map_err(at)?;
        let p = preset_for(&sc.vehicle.airframe, nominal.rotor_count())
            .ok_or_else(|| at(no_preset("vehicle.airframe")))?;
        if !has("vehicle", "mass_kg") {
            sc.vehicle.mass_kg = p.mass_kg;
        }
        if !has("vehicle", "inertia_kgm2") {
            let d = p.inertia_frd_kgm2.diagonal();
            sc.vehicle.inertia_kgm2 = [d.x, d.y, d.z];
        }
        if !has("plant", "motor_time_constant_s") {
            sc.plant.motor_time_constant_s = p.motor_time_constant_s;
        }
        if !has("plant", "landing_gear_height_m") {
            sc.plant.landing_gear_height_m = p.landing_gear_height_m;
        }
        if !has("environment", "ground") {
            sc.environment.ground = true;
        }
        if !sc.environment.ground {
            return Err(at(ScenarioError {
                path: None,
                kind: ScenarioErrorKind::Invalid {
                    key: "environment.ground".into(),
                    message: "must be true for `octolink sitl` (the vehicle spawns on the ground)"
                        .into(),
                },
            }));
        }
        sc.validate().map_err(at)?;
        let mut plant = sc.plant_params().map_err(at)?;
        if !has("plant", "drag_area_m2") {
            plant.drag_area_m2 = DEFAULT_DRAG_AREA_M2;
        }
        plant.validate().map_err(|e| {
            at(ScenarioError {
                path: None,
                kind: ScenarioErrorKind::Invalid {
                    key: "plant".into(),
                    message: format!("is not a valid plant: {e:?}"),
                },
            })
        })?;
        Ok(Self {
            name: path.display().to_string(),
            model: VehicleModel {
                airframe: nominal,
                mass_kg: sc.vehicle.mass_kg,
                inertia_frd_kgm2: Mat3::from_diagonal(&Vec3::from(sc.vehicle.inertia_kgm2)),
            },
            plant,
        })
    }

    /// MAV_TYPE to report: 13 hexarotor, 14 octorotor, else 2 quadrotor.
    pub fn mav_type(&self) -> u8 {
        match self.model.airframe.rotor_count() {
            6 => 13,
            8 => 14,
            _ => 2,
        }
    }

    /// `params` with the OCT_K* gains that are still at their defaults scaled to this vehicle's
    /// nominal mass (k_x, k_v) and inertia (k_R, k_W), clamped to their ranges.
    pub fn tune(&self, mut params: Params) -> Params {
        let m = self.model.mass_kg / GAINS_TUNED_MASS_KG;
        let j = self.model.inertia_frd_kgm2.diagonal();
        let [jx, _, jz] = GAINS_TUNED_INERTIA_KGM2;
        let jxy = 0.5 * (j.x + j.y) / jx;
        let jz = j.z / jz;
        use ParamId as P;
        for (id, scale) in [
            (P::OctKpXy, m),
            (P::OctKpZ, m),
            (P::OctKvXy, m),
            (P::OctKvZ, m),
            (P::OctKrXy, jxy),
            (P::OctKwXy, jxy),
            (P::OctKrZ, jz),
            (P::OctKwZ, jz),
        ] {
            let d = id.def();
            let now = params.get_id(id);
            if now == d.stored_default() && scale.is_finite() && scale > 0.0 {
                params.set_id(id, (now * scale).clamp(d.min, d.max)).ok();
            }
        }
        params
    }
}
