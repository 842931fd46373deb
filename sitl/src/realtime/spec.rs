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

use crate::headless::scenario::{
    load_airframe, Scenario, ScenarioError, ScenarioErrorKind, TrajectoryKind,
};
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
    /// Tables of a `--vehicle` file the SITL does not use (`controller`, `estimator`,
    /// `trajectory`, `output`, `disturbance`), for a warning.
    pub ignored_tables: Vec<String>,
}

/// Scenario tables `--vehicle` parses and checks but does not use.
pub const IGNORED_TABLES: [&str; 5] = [
    "controller",
    "estimator",
    "trajectory",
    "output",
    "disturbance",
];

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
    /// `octolink sitl`'s vehicle: the `--vehicle` file when given, else the `--airframe` spec.
    pub fn load(vehicle_file: Option<&Path>, airframe: &str) -> Result<Self, ScenarioError> {
        match vehicle_file {
            Some(path) => Self::from_file(path),
            None => Self::from_airframe(airframe),
        }
    }

    /// One warning line per ignored table of a `--vehicle` file.
    pub fn warnings(&self) -> impl Iterator<Item = String> + '_ {
        self.ignored_tables.iter().map(move |t| {
            format!(
                "{}: [{t}] is not used by `octolink sitl` (set OCT_*/SIM_* parameters)",
                self.name
            )
        })
    }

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
            ignored_tables: Vec::new(),
        })
    }

    /// `--vehicle FILE`: the `[vehicle]`, `[plant]` and `[environment]` tables of a scenario
    /// file (see the module docs). Errors name the file and the key.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let at = |e: ScenarioError| ScenarioError {
            path: Some(path.to_path_buf()),
            ..e
        };
        let text = std::fs::read_to_string(path).map_err(|e| {
            at(ScenarioError {
                path: None,
                kind: ScenarioErrorKind::Read(e),
            })
        })?;
        // Parse (unknown keys, wrong types); validation follows once the SITL defaults are in.
        let mut sc = Scenario::parse_toml_str(&text).map_err(at)?;
        sc.base_dir = Some(
            path.parent()
                .map(Path::to_path_buf)
                .unwrap_or_else(|| ".".into()),
        );
        // Which keys the file sets (it parsed, so it is valid TOML).
        let raw: toml::Table = text.parse().unwrap_or_default();
        let has = |table: &str, key: &str| {
            raw.get(table)
                .and_then(|t| t.as_table())
                .is_some_and(|t| t.contains_key(key))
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
        if !raw.contains_key("trajectory") {
            // Ignored by the SITL; validated as a hover at the spawn point (on the ground).
            let spawn = [0.0, 0.0, -sc.plant.landing_gear_height_m];
            sc.trajectory.kind = TrajectoryKind::Hover;
            sc.trajectory.start_ned_m = spawn;
            sc.trajectory.end_ned_m = spawn;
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
            ignored_tables: IGNORED_TABLES
                .iter()
                .filter(|t| raw.contains_key(**t))
                .map(|t| t.to_string())
                .collect(),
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
                params
                    .set_id(id, (now * scale).clamp(d.min(), d.max()))
                    .ok();
            }
        }
        params
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("octolink-spec-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn presets_fly_their_own_numbers_not_the_quads() {
        let quad = VehicleDescription::from_airframe("quad-x").unwrap();
        let octo = VehicleDescription::from_airframe("octo-x").unwrap();
        let hexa = VehicleDescription::from_airframe("hexa-x").unwrap();
        assert_eq!(quad.model.mass_kg, 1.5);
        assert!(octo.model.mass_kg > hexa.model.mass_kg && hexa.model.mass_kg > 1.5);
        let p = preset("octo-x").unwrap();
        assert_eq!(octo.plant.mass_kg, p.mass_kg);
        assert_eq!(octo.model.inertia_frd_kgm2, p.inertia_frd_kgm2);
        assert_eq!(octo.plant.inertia_frd_kgm2, p.inertia_frd_kgm2);
        assert!(octo.plant.environment.ground);
        assert_eq!(
            (quad.mav_type(), hexa.mav_type(), octo.mav_type()),
            (2, 13, 14)
        );
        // Gains scale with the vehicle: the octo's attitude gains are larger than the quad's.
        let q = quad.tune(Params::new());
        let o = octo.tune(Params::new());
        assert_eq!(
            q,
            Params::new(),
            "the quad is what the defaults are tuned for"
        );
        assert!(o.oct_kp().x > q.oct_kp().x && o.oct_kr().x > q.oct_kr().x);
        // A gain the user set is left alone.
        let mut set = Params::new();
        set.set_id(ParamId::OctKrXy, 4.0).unwrap();
        assert_eq!(octo.tune(set).get_id(ParamId::OctKrXy), 4.0_f32 as f64);
    }

    #[test]
    fn a_vehicle_file_gives_nominal_and_true_models_with_preset_defaults() {
        let p = write(
            "err.toml",
            "[vehicle]\nairframe = \"hexa-x\"\n[plant]\nmass_kg = 2.4\nmotor_time_constant_s = 0.03\n\
             [environment]\nceiling_ned_m = -3.0\n",
        );
        let d = VehicleDescription::from_file(&p).unwrap();
        let hexa = preset("hexa-x").unwrap();
        assert_eq!(d.model.mass_kg, hexa.mass_kg, "nominal from the preset");
        assert_eq!(d.model.inertia_frd_kgm2, hexa.inertia_frd_kgm2);
        assert_eq!(d.plant.mass_kg, 2.4, "true mass from [plant]");
        assert_eq!(d.plant.motor_time_constant_s, 0.03);
        assert_eq!(d.plant.landing_gear_height_m, hexa.landing_gear_height_m);
        assert!(d.plant.environment.ground);
        assert_eq!(d.plant.environment.ceiling_ned_m, Some(-3.0));
        assert_eq!(d.plant.drag_area_m2, DEFAULT_DRAG_AREA_M2);
        assert_eq!(d.mav_type(), 13);
        assert!(d.ignored_tables.is_empty());
        let p = write(
            "more.toml",
            "[controller]\nkind = \"passivity\"\n[disturbance]\npayload_kg = 0.1\n",
        );
        let d = VehicleDescription::from_file(&p).unwrap();
        assert_eq!(d.ignored_tables, ["controller", "disturbance"]);
    }

    #[test]
    fn a_bad_vehicle_file_names_the_key() {
        for (text, key) in [
            ("[vehicle]\nmas_kg = 1.0\n", "mas_kg"),
            ("[plant]\nmass_kg = -1.0\n", "plant.mass_kg"),
            ("[environment]\nground = false\n", "environment.ground"),
            ("[vehicle]\nairframe = \"tri-y\"\n", "tri-y"),
        ] {
            let p = write("bad.toml", text);
            let e = VehicleDescription::from_file(&p).unwrap_err().to_string();
            assert!(e.contains(key), "{text:?}: {e}");
            assert!(e.contains("bad.toml"), "{e}");
        }
    }
}
