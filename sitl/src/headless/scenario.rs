//! Headless scenario files (TOML): the nominal vehicle the controller knows, the true plant and
//! world, the controller, the wrench estimator and the reference trajectory.
//!
//! The format is the contract of `docs/design.md` ("Scenario files"). Every table carries
//! `#[serde(deny_unknown_fields, default)]`: a misspelt key is an error that names the key and its
//! line, and every key may be left out. Loading ([`Scenario::from_file`], [`Scenario::from_toml_str`])
//! parses *and* validates, so a [`Scenario`] obtained from a file is always runnable; a scenario
//! built in code should be checked with [`Scenario::validate`].
//!
//! Airframes (`vehicle.airframe`, `plant.airframe`) are a preset name
//! ([`firmware::airframe::PRESET_NAMES`]) or the path of an airframe TOML file
//! (see [`AirframeFile`]); a relative path is taken relative to the scenario file's directory.
//!
//! Extensions over the design sketch (all optional): top-level `name` and `description`, and an
//! `[output]` table with `record_rate_hz`.

use std::fmt;
use std::path::{Path, PathBuf};

use firmware::airframe::{Airframe, AirframeError, Rotor, MAX_ROTORS, PRESET_NAMES};
use serde::{Deserialize, Serialize};

/// Seed vehicle inertia diag(Ixx, Iyy, Izz), kg m^2 (design.md "The seed vehicle").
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

impl EnvironmentConfig {
    /// The plant's [`crate::physics::environment::Environment`] for this table.
    pub fn to_environment(&self) -> crate::physics::environment::Environment {
        use crate::physics::environment::{BoxSurface, Environment, RotorEffects};
        Environment {
            ground: self.ground,
            ceiling_ned_m: self.ceiling_ned_m,
            boxes: self
                .boxes
                .iter()
                .map(|b| BoxSurface {
                    min_ned_m: b.min_ned_m.into(),
                    max_ned_m: b.max_ned_m.into(),
                })
                .collect(),
            friction_coefficient: self.friction_coefficient,
            rotor_effects: RotorEffects {
                enabled: self.rotor_effects,
                ceiling_k1: self.ceiling_k1,
                ceiling_k2_m: self.ceiling_k2_m,
                rotor_radius_m: self.rotor_radius_m,
            },
        }
    }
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

/// `[controller]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// Default geometric.
    pub kind: ControllerKind,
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
            rate_hz: 1000,
            kp: [100.0, 100.0, 200.0],
            kv: [1.0, 1.0, 20.0],
            kr: [100.0, 100.0, 100.0],
            kw: [10.0, 10.0, 10.0],
        }
    }
}

/// `[estimator]`: r-th order momentum-based wrench estimator, all r poles at -p (seed Ex. 4;
/// `firmware::estimator`). It runs when `enabled` or `compensate` is true; otherwise the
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

/// What went wrong with a scenario (or airframe) file.
#[derive(Debug)]
pub enum ScenarioErrorKind {
    /// The file could not be read.
    Read(std::io::Error),
    /// TOML syntax, unknown key or wrong type; the message from `toml` names key and line.
    Parse(String),
    /// An airframe spec that is no preset and no readable file.
    UnknownAirframe {
        /// The spec as written.
        spec: String,
        /// Why it could not be read as a file.
        reason: String,
    },
    /// A value out of range; `key` is the dotted key (`plant.mass_kg`, `controller.kp[2]`).
    Invalid {
        /// Dotted key path.
        key: String,
        /// What is wrong, e.g. "must be > 0, got -1".
        message: String,
    },
}

/// A scenario or airframe file that cannot be used; `Display` gives one clear line (or the
/// multi-line `toml` report), prefixed with the file path when there is one.
#[derive(Debug)]
pub struct ScenarioError {
    /// The file concerned, if the scenario came from a file.
    pub path: Option<PathBuf>,
    /// The problem.
    pub kind: ScenarioErrorKind,
}

impl ScenarioError {
    fn invalid(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            path: None,
            kind: ScenarioErrorKind::Invalid {
                key: key.into(),
                message: message.into(),
            },
        }
    }

    fn with_path(mut self, path: &Path) -> Self {
        if self.path.is_none() {
            self.path = Some(path.to_path_buf());
        }
        self
    }

    /// The dotted key of an out-of-range value, if that is the problem.
    pub fn key(&self) -> Option<&str> {
        match &self.kind {
            ScenarioErrorKind::Invalid { key, .. } => Some(key),
            _ => None,
        }
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(p) = &self.path {
            write!(f, "{}: ", p.display())?;
        }
        match &self.kind {
            ScenarioErrorKind::Read(e) => write!(f, "cannot read file: {e}"),
            ScenarioErrorKind::Parse(m) => write!(f, "{}", m.trim_end()),
            ScenarioErrorKind::Invalid { key, message } => write!(f, "{key} {message}"),
            ScenarioErrorKind::UnknownAirframe { spec, reason } => write!(
                f,
                "\"{spec}\" is neither a preset ({}) nor a readable airframe file: {reason}",
                PRESET_NAMES.join(", ")
            ),
        }
    }
}

impl std::error::Error for ScenarioError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.kind {
            ScenarioErrorKind::Read(e) => Some(e),
            _ => None,
        }
    }
}

type Check = Result<(), ScenarioError>;

fn finite(key: &str, v: f64) -> Check {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ScenarioError::invalid(
            key,
            format!("must be finite, got {v}"),
        ))
    }
}

fn positive(key: &str, v: f64) -> Check {
    finite(key, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::invalid(key, format!("must be > 0, got {v}")))
    }
}

fn non_negative(key: &str, v: f64) -> Check {
    finite(key, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::invalid(
            key,
            format!("must be >= 0, got {v}"),
        ))
    }
}

fn each(key: &str, v: &[f64; 3], check: fn(&str, f64) -> Check) -> Check {
    for (i, x) in v.iter().enumerate() {
        check(&format!("{key}[{i}]"), *x)?;
    }
    Ok(())
}

/// Principal inertias: each > 0 and each no larger than the sum of the other two (any real body).
fn inertia(key: &str, j: &[f64; 3]) -> Check {
    each(key, j, positive)?;
    let sum: f64 = j.iter().sum();
    for (i, x) in j.iter().enumerate() {
        let others = sum - x;
        if *x > others * (1.0 + 1e-9) {
            return Err(ScenarioError::invalid(
                format!("{key}[{i}]"),
                format!(
                    "= {x} exceeds the sum of the other two principal inertias ({others}); \
                     no rigid body has such an inertia"
                ),
            ));
        }
    }
    Ok(())
}

impl Scenario {
    /// Parse and validate a scenario from TOML text. Relative airframe paths resolve against the
    /// current directory (set [`Scenario::base_dir`] and call [`Scenario::validate`] otherwise).
    pub fn from_toml_str(text: &str) -> Result<Self, ScenarioError> {
        let s = Self::parse_toml_str(text)?;
        s.validate()?;
        Ok(s)
    }

    /// Parse without validating (unknown keys and wrong types are still errors).
    pub fn parse_toml_str(text: &str) -> Result<Self, ScenarioError> {
        toml::from_str::<Self>(text).map_err(|e| ScenarioError {
            path: None,
            kind: ScenarioErrorKind::Parse(e.to_string()),
        })
    }

    /// Read, parse and validate a scenario file. Errors are prefixed with the path; `name`
    /// defaults to the file stem and `base_dir` is set to the file's directory.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            path: Some(path.to_path_buf()),
            kind: ScenarioErrorKind::Read(e),
        })?;
        let mut s = Self::parse_toml_str(&text).map_err(|e| e.with_path(path))?;
        if s.name.is_none() {
            s.name = path.file_stem().map(|n| n.to_string_lossy().into_owned());
        }
        s.base_dir = Some(
            path.parent()
                .map(Path::to_path_buf)
                .unwrap_or_else(|| PathBuf::from(".")),
        );
        s.validate().map_err(|e| e.with_path(path))?;
        Ok(s)
    }

    /// The scenario as TOML text (round-trips through [`Scenario::from_toml_str`]).
    pub fn to_toml_string(&self) -> String {
        // Every field is a plain number, string, bool or fixed array: serialization cannot fail.
        toml::to_string(self).unwrap_or_default()
    }

    /// Reject values no run could use, naming the key: non-finite numbers, non-positive mass,
    /// inertia, durations, rates, pole; rates that do not divide; order 0; unknown airframes;
    /// an initial position inside the ground or ceiling.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        positive("duration_s", self.duration_s)?;

        let v = &self.vehicle;
        positive("vehicle.mass_kg", v.mass_kg)?;
        inertia("vehicle.inertia_kgm2", &v.inertia_kgm2)?;
        let nominal = self.vehicle_airframe()?;

        let p = &self.plant;
        if let Some(m) = p.mass_kg {
            positive("plant.mass_kg", m)?;
        }
        if let Some(j) = &p.inertia_kgm2 {
            inertia("plant.inertia_kgm2", j)?;
        }
        let real = self.plant_airframe()?;
        if real.rotor_count() != nominal.rotor_count() && !p.ideal_actuators {
            return Err(ScenarioError::invalid(
                "plant.airframe",
                format!(
                    "has {} rotors but vehicle.airframe has {}; the controller's rotor commands \
                     drive the plant's rotors one to one (or set plant.ideal_actuators = true)",
                    real.rotor_count(),
                    nominal.rotor_count()
                ),
            ));
        }
        each("plant.force_ned_n", &p.force_ned_n, finite)?;
        each("plant.torque_frd_nm", &p.torque_frd_nm, finite)?;
        non_negative("plant.motor_time_constant_s", p.motor_time_constant_s)?;
        each(
            "plant.initial_position_error_ned_m",
            &p.initial_position_error_ned_m,
            finite,
        )?;
        each(
            "plant.initial_attitude_error_axis",
            &p.initial_attitude_error_axis,
            finite,
        )?;
        finite(
            "plant.initial_attitude_error_deg",
            p.initial_attitude_error_deg,
        )?;
        if p.initial_attitude_error_deg != 0.0
            && p.initial_attitude_error_axis.iter().all(|x| *x == 0.0)
        {
            return Err(ScenarioError::invalid(
                "plant.initial_attitude_error_axis",
                "must not be [0, 0, 0] when plant.initial_attitude_error_deg is not 0",
            ));
        }

        let c = &self.controller;
        if c.rate_hz == 0 {
            return Err(ScenarioError::invalid(
                "controller.rate_hz",
                "must be > 0, got 0",
            ));
        }
        if p.physics_rate_hz == 0 || !p.physics_rate_hz.is_multiple_of(c.rate_hz) {
            return Err(ScenarioError::invalid(
                "plant.physics_rate_hz",
                format!(
                    "must be a positive integer multiple of controller.rate_hz ({}), got {}",
                    c.rate_hz, p.physics_rate_hz
                ),
            ));
        }
        each("controller.kp", &c.kp, non_negative)?;
        each("controller.kv", &c.kv, non_negative)?;
        each("controller.kr", &c.kr, non_negative)?;
        each("controller.kw", &c.kw, non_negative)?;

        let e = &self.estimator;
        if e.order == 0 {
            return Err(ScenarioError::invalid(
                "estimator.order",
                "must be >= 1, got 0",
            ));
        }
        positive("estimator.pole", e.pole)?;
        if e.order as usize > firmware::estimator::MAX_ORDER {
            return Err(ScenarioError::invalid(
                "estimator.order",
                format!(
                    "must be <= {}, got {}",
                    firmware::estimator::MAX_ORDER,
                    e.order
                ),
            ));
        }
        if e.pole * self.controller_dt_s() >= 2.0 {
            return Err(ScenarioError::invalid(
                "estimator.pole",
                format!(
                    "must be < 2 controller.rate_hz = {} rad/s (the discrete recursion is \
                     unstable beyond), got {}",
                    2.0 / self.controller_dt_s(),
                    e.pole
                ),
            ));
        }

        let t = &self.trajectory;
        each("trajectory.start_ned_m", &t.start_ned_m, finite)?;
        each("trajectory.end_ned_m", &t.end_ned_m, finite)?;
        finite("trajectory.start_yaw_deg", t.start_yaw_deg)?;
        finite("trajectory.end_yaw_deg", t.end_yaw_deg)?;
        positive("trajectory.duration_s", t.duration_s)?;

        let env = &self.environment;
        let z0 = t.start_ned_m[2] + p.initial_position_error_ned_m[2];
        if let Some(zc) = env.ceiling_ned_m {
            finite("environment.ceiling_ned_m", zc)?;
            if env.ground && zc >= 0.0 {
                return Err(ScenarioError::invalid(
                    "environment.ceiling_ned_m",
                    format!("must be < 0 (above the ground plane z = 0), got {zc}"),
                ));
            }
            if z0 < zc {
                return Err(ScenarioError::invalid(
                    "trajectory.start_ned_m",
                    format!(
                        "puts the vehicle above the ceiling (initial z = {z0} m < \
                         environment.ceiling_ned_m = {zc} m; NED z is down)"
                    ),
                ));
            }
        }
        if env.ground && z0 > 0.0 {
            return Err(ScenarioError::invalid(
                "trajectory.start_ned_m",
                format!(
                    "puts the vehicle below the ground (initial z = {z0} m > 0 with \
                     environment.ground = true; NED z is down, altitude = -z)"
                ),
            ));
        }
        non_negative("plant.landing_gear_height_m", p.landing_gear_height_m)?;
        non_negative("plant.top_height_m", p.top_height_m)?;
        if env.ground && z0 + p.landing_gear_height_m > 1e-9 {
            return Err(ScenarioError::invalid(
                "trajectory.start_ned_m",
                format!(
                    "puts the landing gear below the ground (initial z = {z0} m plus \
                     plant.landing_gear_height_m = {} m > 0; NED z is down)",
                    p.landing_gear_height_m
                ),
            ));
        }
        self.validate_environment_extras(z0)?;

        let o = &self.output;
        if o.record_rate_hz == 0 || !c.rate_hz.is_multiple_of(o.record_rate_hz) {
            return Err(ScenarioError::invalid(
                "output.record_rate_hz",
                format!(
                    "must be a positive divisor of controller.rate_hz ({}), got {}",
                    c.rate_hz, o.record_rate_hz
                ),
            ));
        }
        Ok(())
    }

    /// Boxes, rotor-effect parameters, friction; the start inside a box; ideal actuators with
    /// rotor effects.
    fn validate_environment_extras(&self, z0: f64) -> Check {
        let env = &self.environment;
        for (i, b) in env.boxes.iter().enumerate() {
            let key = format!("environment.box[{i}]");
            each(&format!("{key}.min_ned_m"), &b.min_ned_m, finite)?;
            each(&format!("{key}.max_ned_m"), &b.max_ned_m, finite)?;
            for k in 0..3 {
                if b.max_ned_m[k] <= b.min_ned_m[k] {
                    return Err(ScenarioError::invalid(
                        format!("{key}.max_ned_m[{k}]"),
                        format!(
                            "must be > {key}.min_ned_m[{k}] ({}), got {}",
                            b.min_ned_m[k], b.max_ned_m[k]
                        ),
                    ));
                }
            }
            let t = &self.trajectory;
            let p = &self.plant;
            let start = [
                t.start_ned_m[0] + p.initial_position_error_ned_m[0],
                t.start_ned_m[1] + p.initial_position_error_ned_m[1],
                z0,
            ];
            if (0..3).all(|k| start[k] > b.min_ned_m[k] && start[k] < b.max_ned_m[k]) {
                return Err(ScenarioError::invalid(
                    "trajectory.start_ned_m",
                    format!("puts the vehicle inside {key} (initial position {start:?})"),
                ));
            }
        }
        if let Some(r) = env.rotor_radius_m {
            positive("environment.rotor_radius_m", r)?;
        }
        positive("environment.ceiling_k1", env.ceiling_k1)?;
        if let Some(k2) = env.ceiling_k2_m {
            non_negative("environment.ceiling_k2_m", k2)?;
        }
        non_negative("environment.friction_coefficient", env.friction_coefficient)?;
        let surfaces = env.ground || env.ceiling_ned_m.is_some() || !env.boxes.is_empty();
        if self.plant.ideal_actuators && env.rotor_effects && surfaces {
            return Err(ScenarioError::invalid(
                "plant.ideal_actuators",
                "= true bypasses the rotors, so the ground and ceiling effect of [environment] \
                 cannot act; set environment.rotor_effects = false (contact only) or use rotors",
            ));
        }
        Ok(())
    }

    /// The nominal airframe (`vehicle.airframe`).
    pub fn vehicle_airframe(&self) -> Result<Airframe, ScenarioError> {
        load_airframe(&self.vehicle.airframe, self.base_dir.as_deref())
            .map(|(_, a)| a)
            .map_err(|e| e.in_key("vehicle.airframe"))
    }

    /// The true airframe (`plant.airframe`, else `vehicle.airframe`).
    pub fn plant_airframe(&self) -> Result<Airframe, ScenarioError> {
        match &self.plant.airframe {
            Some(spec) => load_airframe(spec, self.base_dir.as_deref())
                .map(|(_, a)| a)
                .map_err(|e| e.in_key("plant.airframe")),
            None => self.vehicle_airframe(),
        }
    }

    /// True mass, kg (`plant.mass_kg`, else `vehicle.mass_kg`).
    pub fn plant_mass_kg(&self) -> f64 {
        self.plant.mass_kg.unwrap_or(self.vehicle.mass_kg)
    }

    /// True principal inertia, kg m^2 (`plant.inertia_kgm2`, else `vehicle.inertia_kgm2`).
    pub fn plant_inertia_kgm2(&self) -> [f64; 3] {
        self.plant.inertia_kgm2.unwrap_or(self.vehicle.inertia_kgm2)
    }

    /// Physics steps per controller step (`plant.physics_rate_hz / controller.rate_hz`, >= 1).
    pub fn physics_substeps(&self) -> u32 {
        (self.plant.physics_rate_hz / self.controller.rate_hz.max(1)).max(1)
    }

    /// Controller steps per recorded row (`controller.rate_hz / output.record_rate_hz`, >= 1).
    pub fn record_decimation(&self) -> usize {
        (self.controller.rate_hz / self.output.record_rate_hz.max(1)).max(1) as usize
    }

    /// Controller period, s.
    pub fn controller_dt_s(&self) -> f64 {
        1.0 / f64::from(self.controller.rate_hz.max(1))
    }

    /// Physics period, s.
    pub fn physics_dt_s(&self) -> f64 {
        1.0 / f64::from(self.plant.physics_rate_hz.max(1))
    }

    /// `name`, or "scenario" when there is none.
    pub fn display_name(&self) -> &str {
        self.name.as_deref().unwrap_or("scenario")
    }
}

/// Airframe TOML file: speed limits and one `[[rotor]]` table per rotor, in motor order.
///
/// ```toml
/// name = "my-quad"            # optional; default = file stem
/// omega_min_rad_s = 0.0       # optional; default 0
/// omega_max_rad_s = 1100.0
/// [[rotor]]
/// position_frd_m = [0.13, 0.22, 0.0]   # hub relative to the centre of mass, body FRD, m
/// spin = 1                             # +1 counterclockwise seen from above, -1 clockwise
/// c_t = 5.84e-6                        # N/(rad/s)^2
/// c_q = 3.504e-7                       # N m/(rad/s)^2
/// radius_m = 0.12                      # optional; default 0.12
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AirframeFile {
    /// Display name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Lowest armed rotor speed, rad/s, >= 0.
    #[serde(default)]
    pub omega_min_rad_s: f64,
    /// Highest rotor speed, rad/s, > omega_min_rad_s.
    pub omega_max_rad_s: f64,
    /// The rotors, 4..=MAX_ROTORS of them.
    pub rotor: Vec<RotorFile>,
}

/// One `[[rotor]]` of an [`AirframeFile`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorFile {
    /// Hub position, body FRD, m.
    pub position_frd_m: [f64; 3],
    /// +1 counterclockwise seen from above, -1 clockwise.
    pub spin: i8,
    /// Thrust coefficient, N/(rad/s)^2, > 0.
    pub c_t: f64,
    /// Drag-torque coefficient, N m/(rad/s)^2, >= 0.
    pub c_q: f64,
    /// Propeller radius, m, > 0.
    #[serde(default = "default_radius_m")]
    pub radius_m: f64,
}

fn default_radius_m() -> f64 {
    0.12
}

impl AirframeFile {
    /// Check every value (naming `rotor[i].key`) and build the firmware [`Airframe`].
    pub fn to_airframe(&self) -> Result<Airframe, ScenarioError> {
        let n = self.rotor.len();
        if !(4..=MAX_ROTORS).contains(&n) {
            return Err(ScenarioError::invalid(
                "rotor",
                format!("must list 4 to {MAX_ROTORS} [[rotor]] tables, got {n}"),
            ));
        }
        non_negative("omega_min_rad_s", self.omega_min_rad_s)?;
        positive("omega_max_rad_s", self.omega_max_rad_s)?;
        if self.omega_max_rad_s <= self.omega_min_rad_s {
            return Err(ScenarioError::invalid(
                "omega_max_rad_s",
                format!(
                    "must be > omega_min_rad_s ({}), got {}",
                    self.omega_min_rad_s, self.omega_max_rad_s
                ),
            ));
        }
        let mut rotors = Vec::with_capacity(n);
        for (i, r) in self.rotor.iter().enumerate() {
            let k = |field: &str| format!("rotor[{i}].{field}");
            each(&k("position_frd_m"), &r.position_frd_m, finite)?;
            if r.spin != 1 && r.spin != -1 {
                return Err(ScenarioError::invalid(
                    k("spin"),
                    format!("must be +1 or -1, got {}", r.spin),
                ));
            }
            positive(&k("c_t"), r.c_t)?;
            non_negative(&k("c_q"), r.c_q)?;
            positive(&k("radius_m"), r.radius_m)?;
            rotors.push(Rotor {
                position_frd_m: r.position_frd_m,
                spin: r.spin,
                c_t: r.c_t,
                c_q: r.c_q,
                radius_m: r.radius_m,
            });
        }
        Airframe::new(&rotors, self.omega_min_rad_s, self.omega_max_rad_s).map_err(|e| match e {
            AirframeError::RankDeficient => ScenarioError::invalid(
                "rotor",
                "layout cannot command thrust, roll, pitch and yaw independently \
                 (effectiveness matrix rank < 4)",
            ),
            AirframeError::RotorCount => {
                ScenarioError::invalid("rotor", format!("must list 4 to {MAX_ROTORS} rotors"))
            }
            AirframeError::BadRotor(i) => {
                ScenarioError::invalid(format!("rotor[{i}]"), "has an invalid value")
            }
            AirframeError::SpeedLimits => {
                ScenarioError::invalid("omega_max_rad_s", "invalid rotor speed limits")
            }
        })
    }
}

impl ScenarioError {
    /// Re-home an airframe-file error under the scenario key that named the airframe.
    fn in_key(self, key: &str) -> Self {
        let path = self.path.as_ref().map(|p| p.display().to_string());
        let kind = match self.kind {
            ScenarioErrorKind::Invalid {
                key: inner,
                message,
            } => ScenarioErrorKind::Invalid {
                key: key.to_string(),
                message: match path {
                    Some(p) => format!("(airframe file {p}): {inner} {message}"),
                    None => format!("{inner} {message}"),
                },
            },
            ScenarioErrorKind::Parse(m) => ScenarioErrorKind::Invalid {
                key: key.to_string(),
                message: match path {
                    Some(p) => format!("(airframe file {p}): {}", m.trim_end()),
                    None => m,
                },
            },
            ScenarioErrorKind::Read(e) => ScenarioErrorKind::Invalid {
                key: key.to_string(),
                message: format!(
                    "cannot read airframe file{}: {e}",
                    path.map(|p| format!(" {p}")).unwrap_or_default()
                ),
            },
            ScenarioErrorKind::UnknownAirframe { spec, reason } => ScenarioErrorKind::Invalid {
                key: key.to_string(),
                message: format!(
                    "= \"{spec}\" is neither a preset ({}) nor a readable airframe file: {reason}",
                    PRESET_NAMES.join(", ")
                ),
            },
        };
        Self { path: None, kind }
    }
}

/// Resolve an airframe spec: a preset name ([`PRESET_NAMES`]) or the path of an airframe TOML
/// file ([`AirframeFile`]); relative paths are joined to `base_dir` when given. Returns the
/// display name (preset name, file `name`, or file stem) and the airframe. Errors carry the
/// file path.
pub fn load_airframe(
    spec: &str,
    base_dir: Option<&Path>,
) -> Result<(String, Airframe), ScenarioError> {
    if let Some(a) = Airframe::preset(spec) {
        return Ok((spec.to_string(), a));
    }
    let raw = Path::new(spec);
    let path = match base_dir {
        Some(dir) if raw.is_relative() => dir.join(raw),
        _ => raw.to_path_buf(),
    };
    let text = std::fs::read_to_string(&path).map_err(|e| ScenarioError {
        path: None,
        kind: ScenarioErrorKind::UnknownAirframe {
            spec: spec.to_string(),
            reason: if path.as_path() == raw {
                e.to_string()
            } else {
                format!("{}: {e}", path.display())
            },
        },
    })?;
    let file: AirframeFile = toml::from_str(&text).map_err(|e| ScenarioError {
        path: Some(path.clone()),
        kind: ScenarioErrorKind::Parse(e.to_string()),
    })?;
    let airframe = file.to_airframe().map_err(|e| e.with_path(&path))?;
    let name = file.name.clone().unwrap_or_else(|| {
        path.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| spec.to_string())
    });
    Ok((name, airframe))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_round_trip() {
        let s = Scenario::default();
        s.validate().unwrap();
        let text = s.to_toml_string();
        assert_eq!(Scenario::from_toml_str(&text).unwrap(), s);
        assert_eq!(Scenario::from_toml_str("").unwrap(), s);
    }

    #[test]
    fn derived_values() {
        let mut s = Scenario::default();
        s.plant.physics_rate_hz = 4000;
        s.controller.rate_hz = 500;
        s.output.record_rate_hz = 50;
        s.validate().unwrap();
        assert_eq!(s.physics_substeps(), 8);
        assert_eq!(s.record_decimation(), 10);
        assert_eq!(s.plant_mass_kg(), 1.5);
        s.plant.mass_kg = Some(1.25);
        assert_eq!(s.plant_mass_kg(), 1.25);
        assert_eq!(s.plant_inertia_kgm2(), SEED_INERTIA_KGM2);
    }

    #[test]
    fn impossible_inertia_named() {
        let mut s = Scenario::default();
        s.vehicle.inertia_kgm2 = [0.01, 0.01, 1.0];
        let e = s.validate().unwrap_err();
        assert_eq!(e.key(), Some("vehicle.inertia_kgm2[2]"));
    }
}
