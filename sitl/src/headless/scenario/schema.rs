//! Scenario schema: the serde structs of a scenario file, one per TOML table, with their
//! defaults (`#[serde(deny_unknown_fields, default)]`: a misspelt key is an error, every key may be
//! left out). Values are checked by [`super::validate`], turned into plant, environment and
//! airframe by [`super::convert`].
//!
//! May use `serde` and `std` only. Frames in the key names: world NED, body FRD; SI units.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// Seed vehicle inertia diag(Ixx, Iyy, Izz), kg m^2 (docs/architecture.md, "Conventions").
pub const SEED_INERTIA_KGM2: [f64; 3] = [1.2416, 1.2416, 2.4832];

/// A whole scenario file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Name used in `summary.json`; [`Scenario::from_file`] fills in the file stem when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Free text, ignored by the runner.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Simulated time, s, > 0. Default 25.
    pub duration_s: f64,
    /// The nominal model the controller knows.
    pub vehicle: VehicleConfig,
    /// The true vehicle and the external wrench; differences from `vehicle` are model errors.
    pub plant: PlantConfig,
    /// Ground and ceiling planes.
    pub environment: EnvironmentConfig,
    /// Which controller and its gains.
    pub controller: ControllerConfig,
    /// Momentum-based external wrench estimator.
    pub estimator: EstimatorConfig,
    /// Reference trajectory.
    pub trajectory: TrajectoryConfig,
    /// What the recorder keeps.
    pub output: OutputConfig,
    /// Wind, gust, payload, timed external wrench, rotor failures (extension; default none).
    pub disturbance: super::disturbance::DisturbanceConfig,
    /// Sensor models and the onboard EKF in the loop (extension, issue 18; default: the true state).
    pub sensors: super::sensors::SensorsConfig,
    /// Directory relative airframe paths are resolved against (the scenario file's directory);
    /// `None` = the current directory. Not part of the file format.
    #[serde(skip)]
    pub base_dir: Option<PathBuf>,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            name: None,
            description: None,
            duration_s: 25.0,
            vehicle: VehicleConfig::default(),
            plant: PlantConfig::default(),
            environment: EnvironmentConfig::default(),
            controller: ControllerConfig::default(),
            estimator: EstimatorConfig::default(),
            trajectory: TrajectoryConfig::default(),
            output: OutputConfig::default(),
            disturbance: Default::default(),
            sensors: Default::default(),
            base_dir: None,
        }
    }
}

/// `[vehicle]`: the nominal model the controller (and allocation) uses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleConfig {
    /// Preset name or airframe TOML path. Default "quad-x".
    pub airframe: String,
    /// Nominal mass, kg, > 0. Default 1.5 (seed).
    pub mass_kg: f64,
    /// Nominal principal inertia diag(Ixx, Iyy, Izz) in body FRD axes, kg m^2, each > 0.
    /// Default [1.2416, 1.2416, 2.4832] (seed vehicle).
    pub inertia_kgm2: [f64; 3],
}

impl Default for VehicleConfig {
    fn default() -> Self {
        Self {
            airframe: "quad-x".to_string(),
            mass_kg: 1.5,
            inertia_kgm2: SEED_INERTIA_KGM2,
        }
    }
}

/// `[plant]`: the true vehicle, the external wrench, actuators, physics rate, initial condition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantConfig {
    /// True airframe; `None` = `vehicle.airframe`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub airframe: Option<String>,
    /// True mass, kg, > 0; `None` = `vehicle.mass_kg`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// True principal inertia, kg m^2; `None` = `vehicle.inertia_kgm2`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inertia_kgm2: Option<[f64; 3]>,
    /// Constant external force in the world frame NED, N. Default zeros.
    pub force_ned_n: [f64; 3],
    /// Constant external torque in the body frame FRD, N m. Default zeros.
    pub torque_frd_nm: [f64; 3],
    /// First-order motor time constant, s, >= 0; 0 = ideal motors (speed follows the command).
    pub motor_time_constant_s: f64,
    /// Rigid-body integration rate, Hz; an integer multiple of `controller.rate_hz`. Default 1000.
    pub physics_rate_hz: u32,
    /// true: the controller's wrench [u_T, tau] is applied to the body directly, without
    /// allocation, rotor limits or motor lag (as the seed's Simulink model does). Default false.
    pub ideal_actuators: bool,
    /// Initial position minus the trajectory start, world NED, m. Default zeros.
    pub initial_position_error_ned_m: [f64; 3],
    /// Axis (body FRD, need not be unit) of the initial attitude error. Default [1, 0, 0].
    pub initial_attitude_error_axis: [f64; 3],
    /// Angle of the initial attitude error about that axis, deg. Default 0.
    pub initial_attitude_error_deg: f64,
    /// Height of the centre of mass above the landing gear's lowest point, m, >= 0 (ground
    /// contact, see `sitl::physics::plant`). Default 0.
    pub landing_gear_height_m: f64,
    /// Height of the vehicle's top (propeller tips) above the centre of mass, m, >= 0: what
    /// touches a ceiling. Default 0.
    pub top_height_m: f64,
    /// Body drag area `Cd A`, m^2, >= 0 (`sitl::physics::plant`: drag `-1/2 rho CdA |v_rel|
    /// v_rel`); `None` = 0.05 when `[disturbance]` sets wind or gust, else 0 (no air, as the seed).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub drag_area_m2: Option<f64>,
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            airframe: None,
            mass_kg: None,
            inertia_kgm2: None,
            force_ned_n: [0.0; 3],
            torque_frd_nm: [0.0; 3],
            motor_time_constant_s: 0.0,
            physics_rate_hz: 1000,
            ideal_actuators: false,
            initial_position_error_ned_m: [0.0; 3],
            initial_attitude_error_axis: [1.0, 0.0, 0.0],
            initial_attitude_error_deg: 0.0,
            landing_gear_height_m: 0.0,
            top_height_m: 0.0,
            drag_area_m2: None,
        }
    }
}

/// `[environment]`: contact planes and boxes, and the ground/ceiling effect on rotors near them
/// (`sitl::physics::environment`). Boxes are `[[environment.box]]` tables.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvironmentConfig {
    /// Ground plane at z = 0 (NED). Default false.
    pub ground: bool,
    /// z (NED, m) of an optional ceiling plane; `None` = no ceiling. With `ground`, must be < 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ceiling_ned_m: Option<f64>,
    /// Axis-aligned boxes (`[[environment.box]]`): top faces act as ground and support, bottom
    /// faces as ceiling. Default none.
    #[serde(rename = "box", skip_serializing_if = "Vec::is_empty")]
    pub boxes: Vec<BoxConfig>,
    /// Apply the ground and ceiling effect to the rotors (seed eq. 26-27). Default true.
    pub rotor_effects: bool,
    /// Rotor radius rho for both effects, m, > 0; `None` = each rotor's airframe radius.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotor_radius_m: Option<f64>,
    /// k1 of the ceiling effect (eq. 27), > 0. Default 12.
    pub ceiling_k1: f64,
    /// k2 of the ceiling effect (eq. 27), m, >= 0; `None` = half the rotor radius.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ceiling_k2_m: Option<f64>,
    /// Coulomb friction coefficient of the landing gear on surfaces, >= 0. Default 0.6.
    pub friction_coefficient: f64,
}

impl Default for EnvironmentConfig {
    fn default() -> Self {
        Self {
            ground: false,
            ceiling_ned_m: None,
            boxes: Vec::new(),
            rotor_effects: true,
            rotor_radius_m: None,
            ceiling_k1: crate::physics::environment::DEFAULT_CEILING_K1,
            ceiling_k2_m: None,
            friction_coefficient: crate::physics::environment::DEFAULT_FRICTION_COEFFICIENT,
        }
    }
}

/// One `[[environment.box]]`: an axis-aligned box, world NED, m (`min_ned_m[2]` is the top face,
/// NED z being down).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxConfig {
    /// Smallest corner [north, east, down], m.
    pub min_ned_m: [f64; 3],
    /// Largest corner, m; each component > the one of `min_ned_m`.
    pub max_ned_m: [f64; 3],
}

/// Which controller runs (seed sections on the three controllers).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// Geometric SE(3) tracking controller (Lee, Leok, McClamroch 2010; seed eq. 49-60).
    #[default]
    Geometric,
    /// Hierarchical (RPY) controller: outer position loop, inner attitude loop.
    Hierarchical,
    /// Passivity-based controller.
    Passivity,
}

/// Scalar type of the controller core (`controller.scalar`, docs/scalar.md): "f64" or "f32"; any
/// other value is refused with a message that names the key.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ScalarKind {
    /// The f64 core (`firmware`).
    #[default]
    F64,
    /// The f32 core (`firmware-f32`): the arithmetic of a single-precision FPU, driven by the f64
    /// plant with conversion at the boundary.
    F32,
}

impl<'de> Deserialize<'de> for ScalarKind {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        match s.as_str() {
            "f64" => Ok(ScalarKind::F64),
            "f32" => Ok(ScalarKind::F32),
            _ => Err(serde::de::Error::custom(format!(
                "controller.scalar must be \"f64\" or \"f32\", not {s:?}"
            ))),
        }
    }
}

/// `[controller]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// Default geometric.
    pub kind: ControllerKind,
    /// Scalar type of the core that flies: "f64" (default) or "f32".
    pub scalar: ScalarKind,
    /// Controller rate, Hz, > 0. Default 1000 (seed Ts = 1 ms).
    pub rate_hz: u32,
    /// Position gain diag, N/m, >= 0. Default [100, 100, 200].
    pub kp: [f64; 3],
    /// Velocity gain diag, N s/m, >= 0. Default [1, 1, 20].
    pub kv: [f64; 3],
    /// Attitude gain diag, N m, >= 0. Default [100, 100, 100].
    pub kr: [f64; 3],
    /// Angular-velocity gain diag, N m s/rad, >= 0. Default [10, 10, 10].
    pub kw: [f64; 3],
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            kind: ControllerKind::Geometric,
            scalar: ScalarKind::F64,
            rate_hz: 1000,
            kp: [100.0, 100.0, 200.0],
            kv: [1.0, 1.0, 20.0],
            kr: [100.0, 100.0, 100.0],
            kw: [10.0, 10.0, 10.0],
        }
    }
}

/// `[estimator]`: r-th order momentum-based wrench estimator, all r poles at -p (seed Ex. 4;
/// `firmware::control::estimator`). It runs when `enabled` or `compensate` is true; otherwise the
/// summary's `estimated_*` fields are null.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EstimatorConfig {
    /// Run the estimator (and report its estimate) even without feeding it back. Default false.
    pub enabled: bool,
    /// Order r, 1..=150. Default 1.
    pub order: u32,
    /// Pole magnitude p, rad/s, > 0, below 2 controller.rate_hz. Default 50.
    pub pole: f64,
    /// Feed the estimated wrench back into the controller (implies `enabled`). Default false.
    pub compensate: bool,
}

impl EstimatorConfig {
    /// The estimator runs (`enabled` or `compensate`).
    pub fn active(&self) -> bool {
        self.enabled || self.compensate
    }
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            order: 1,
            pole: 50.0,
            compensate: false,
        }
    }
}

/// Shape of the reference.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TrajectoryKind {
    /// Straight line from `start_ned_m` to `end_ned_m`, yaw from start to end, along `time_law`.
    #[default]
    LineQuintic,
    /// Hold `start_ned_m` and `start_yaw_deg`.
    Hover,
}

/// Time law s(t) in [0, 1] along the line.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TimeLaw {
    /// 5th-order polynomial: zero velocity and acceleration at both ends.
    #[default]
    Quintic,
    /// 7th-order polynomial: zero velocity, acceleration and jerk at both ends.
    Septic,
}

/// `[trajectory]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrajectoryConfig {
    /// Default line-quintic.
    pub kind: TrajectoryKind,
    /// Start position, world NED, m. Default [0, 0, 1].
    pub start_ned_m: [f64; 3],
    /// End position, world NED, m. Default [1, 1, 4].
    pub end_ned_m: [f64; 3],
    /// Start yaw, deg (0 = north, positive clockwise seen from above). Default 0.
    pub start_yaw_deg: f64,
    /// End yaw, deg. Default 20.
    pub end_yaw_deg: f64,
    /// Time to go from start to end, s, > 0. Default 20.
    pub duration_s: f64,
    /// Default quintic.
    pub time_law: TimeLaw,
}

impl Default for TrajectoryConfig {
    fn default() -> Self {
        Self {
            kind: TrajectoryKind::LineQuintic,
            start_ned_m: [0.0, 0.0, 1.0],
            end_ned_m: [1.0, 1.0, 4.0],
            start_yaw_deg: 0.0,
            end_yaw_deg: 20.0,
            duration_s: 20.0,
            time_law: TimeLaw::Quintic,
        }
    }
}

/// `[output]` (extension): recording.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputConfig {
    /// Rows kept in the CSV and plots per simulated second, Hz; must divide `controller.rate_hz`.
    /// Statistics in `summary.json` use every controller step regardless. Default 100.
    pub record_rate_hz: u32,
}

impl Default for OutputConfig {
    fn default() -> Self {
        Self {
            record_rate_hz: 100,
        }
    }
}
