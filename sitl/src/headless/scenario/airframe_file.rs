//! Airframe files: [`AirframeFile`] (the TOML schema of a custom airframe), its check and
//! conversion to the firmware [`Airframe`], and [`load_airframe`] that resolves a preset name or
//! a file path.
//!
//! May use the siblings [`super::error`] and [`super::validate`] (value checks), `serde`, `toml`
//! and `firmware` only. Rotor positions body FRD, m.

use std::path::Path;

use firmware::airframe::{Airframe, AirframeError, Rotor, MAX_ROTORS};
use serde::{Deserialize, Serialize};

use super::error::{ScenarioError, ScenarioErrorKind};
use super::validate::{each, finite, non_negative, positive};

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

/// Resolve an airframe spec: a preset name ([`firmware::airframe::PRESET_NAMES`]) or the path of an airframe TOML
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
