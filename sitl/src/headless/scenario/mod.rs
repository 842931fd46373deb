//! Headless scenario files (TOML): the nominal vehicle the controller knows, the true plant and
//! world, the controller, the wrench estimator and the reference trajectory.
//!
//! The format is the contract of `docs/architecture.md` ("Scenario files"). Every table carries
//! `#[serde(deny_unknown_fields, default)]`: a misspelt key is an error that names the key and its
//! line, and every key may be left out. Loading ([`Scenario::from_file`], [`Scenario::from_toml_str`])
//! parses *and* validates, so a [`Scenario`] obtained from a file is always runnable; a scenario
//! built in code should be checked with [`Scenario::validate`].
//!
//! Airframes (`vehicle.airframe`, `plant.airframe`) are a preset name
//! ([`firmware::airframe::PRESET_NAMES`]) or the path of an airframe TOML file
//! (see [`AirframeFile`]); a relative path is taken relative to the scenario file's directory.
//!
//! Extensions over the design sketch (all optional): top-level `name` and `description`, an
//! `[output]` table with `record_rate_hz`, `plant.drag_area_m2`, and a `[disturbance]` table
//! ([`disturbance`]: wind, gust, payload, timed wrench, rotor failures) and a `[sensors]` table
//! ([`sensors`]: the sensor models and the onboard EKF in the loop).
//!
//! Submodules: [`schema`] (serde structs with defaults), [`validate`] (the checks),
//! [`error`] (typed errors naming the key), [`airframe_file`] (custom airframe files),
//! [`convert`] (to plant parameters, environment, airframes). This module owns loading (parse and
//! validate). May use [`crate::physics`], `serde`, `toml` and `firmware` only.

pub mod airframe_file;
pub mod convert;
pub mod disturbance;
pub mod error;
pub mod schema;
pub mod sensors;
#[cfg(test)]
mod tests;
pub mod validate;

pub use airframe_file::{load_airframe, AirframeFile, RotorFile};
pub use disturbance::{
    DisturbanceConfig, DisturbanceSchedule, RotorFailureConfig, RotorFailureKind,
};
pub use error::{ScenarioError, ScenarioErrorKind};
pub use schema::{
    BoxConfig, ControllerConfig, ControllerKind, EnvironmentConfig, EstimatorConfig, OutputConfig,
    PlantConfig, ScalarKind, Scenario, TimeLaw, TrajectoryConfig, TrajectoryKind, VehicleConfig,
    SEED_INERTIA_KGM2,
};
pub use sensors::{SensorModelName, SensorsConfig};

use std::path::{Path, PathBuf};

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
}
