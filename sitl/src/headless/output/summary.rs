//! `summary.json`: [`Summary`] (its keys are a contract, see `docs/architecture.md`: never rename or
//! drop one), [`EnvironmentSummary`], what the caller adds ([`RunInfo`]), and
//! [`Recorder::summary`] that combines them with the recorder's statistics.
//!
//! May use the siblings [`super::recorder`], [`super::row`] and [`super::OutputError`], `serde`
//! and `firmware` (the rotor count) only.

use std::path::Path;

use firmware::airframe::MAX_ROTORS;
use serde::{Deserialize, Serialize};

use super::recorder::Recorder;
use super::row::{norm, Row};
use super::OutputError;

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnvironmentSummary {
    /// Per-rotor effect gain, mean over the last 2 s (the `hover_thrust_n` window).
    pub mean_rotor_thrust_gain: Vec<f64>,
    /// Per-rotor effect gain at the last sample.
    pub final_rotor_thrust_gain: Vec<f64>,
    /// Thrust the effect adds, mean over the last 2 s, N.
    pub mean_effect_thrust_n: f64,
    /// Moment of the effect, body FRD, mean over the last 2 s, N m.
    pub mean_effect_torque_frd_nm: [f64; 3],
    /// max_t ||moment of the effect||, N m.
    pub max_effect_torque_nm: f64,
    /// Gear height above the surface below at the last sample, m (null: no surface below).
    pub final_gear_height_m: Option<f64>,
    /// Resting on a surface at the last sample.
    pub final_on_ground: bool,
}

/// The onboard estimator of a `[sensors] ekf = true` run (issue 18): its estimate against the
/// plant's truth over the run (every controller step after the pre-flight).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EstimationSummary {
    /// `sensors.model`: "ideal" or "px4-default".
    pub sensor_model: String,
    /// `sensors.seed`.
    pub seed: u64,
    /// Simulated pre-flight at the initial pose before t = 0 (filter alignment, GPS checks), s.
    pub preflight_s: f64,
    /// The estimator was ready to arm (converged, no pre-flight failure) when the run started.
    pub converged_at_start: bool,
    /// sqrt(mean_t (dp_n^2 + dp_e^2)) of the estimate minus the truth, m.
    pub rms_horizontal_error_m: f64,
    /// sqrt(mean_t dp_d^2), m.
    pub rms_vertical_error_m: f64,
    /// max_t ||estimate - truth|| of the position, m.
    pub max_position_error_m: f64,
    /// sqrt of the sum of the three below, deg.
    pub rms_attitude_error_deg: f64,
    /// RMS of the ZYX Euler angle errors (roll, pitch, yaw; yaw wrapped), deg.
    pub rms_roll_pitch_yaw_error_deg: [f64; 3],
    /// `sensors.calibrated`: the accelerometer flew calibrated (CAL_ACC0_* of the start-up
    /// six-point calibration). Absent in summaries written before it existed, which flew
    /// uncalibrated (read as false).
    #[serde(default)]
    pub accel_calibrated: bool,
}

/// What the caller knows that the rows do not: passed to [`Recorder::summary`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunInfo {
    /// Scenario name for `summary.json`.
    pub scenario: String,
    /// Wall-clock duration of the run, s.
    pub wall_time_s: f64,
    /// The runner stopped the run because it diverged (forces `stable = false`).
    pub diverged: bool,
    /// Final estimated external force, world NED, N (`None` = no estimator -> JSON null).
    pub estimated_force_n: Option<[f64; 3]>,
    /// Final estimated external torque, generalized RPY coordinates (seed eq. 17), N m.
    pub estimated_torque_nm: Option<[f64; 3]>,
    /// Mass implied by the estimate, kg.
    pub estimated_mass_kg: Option<f64>,
    /// Time after which the estimate stays in its settling band, s
    /// (see [`Recorder::estimator_settling_time_s`]).
    pub estimator_settling_time_s: Option<f64>,
    /// Why the run is unstable (`crate::headless::stability`); `None` = stable so far.
    pub unstable_reason: Option<String>,
    /// Share of ticks whose allocation fell short of the request, [0, 1].
    pub saturated_fraction: f64,
    /// The plant's true mass at the end (mass plus payload), kg.
    pub true_mass_kg: f64,
    /// Load-time warnings (e.g. the torque check), printed and kept in `summary.json`.
    pub warnings: Vec<String>,
    /// The onboard estimator's figures (`[sensors] ekf = true`); `None` otherwise.
    pub estimation: Option<EstimationSummary>,
}

/// The `summary.json` keys of the docs/architecture.md contract, in order (never rename or drop one).
pub const CONTRACT_KEYS: [&str; 14] = [
    "max_position_error_m",
    "rms_position_error_m",
    "final_position_error_m",
    "max_attitude_error",
    "max_velocity_error_m_s",
    "estimated_force_n",
    "estimated_torque_nm",
    "estimated_mass_kg",
    "estimator_settling_time_s",
    "sim_time_s",
    "wall_time_s",
    "real_time_factor",
    "hover_thrust_n",
    "stable",
];

/// `summary.json`. The fields up to `stable` are the docs/architecture.md contract; the rest are extras.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// max_t ||e_p||, m.
    pub max_position_error_m: f64,
    /// sqrt(mean_t ||e_p||^2), m.
    pub rms_position_error_m: f64,
    /// ||e_p|| at the last sample, m.
    pub final_position_error_m: f64,
    /// max_t ||e_R|| (seed eq. 57), dimensionless.
    pub max_attitude_error: f64,
    /// max_t ||e_v||, m/s.
    pub max_velocity_error_m_s: f64,
    /// Final estimated external force, world NED, N; null without estimator.
    pub estimated_force_n: Option<[f64; 3]>,
    /// Final estimated external torque, generalized RPY coordinates (seed eq. 17, 38), N m; null
    /// without estimator.
    pub estimated_torque_nm: Option<[f64; 3]>,
    /// Mass implied by the estimate, kg; null when not computed.
    pub estimated_mass_kg: Option<f64>,
    /// Estimator settling time, s; null when not computed or never settled.
    pub estimator_settling_time_s: Option<f64>,
    /// Simulated time covered (time of the last sample), s.
    pub sim_time_s: f64,
    /// Wall-clock time of the run, s.
    pub wall_time_s: f64,
    /// sim_time_s / wall_time_s; null when the wall time is 0.
    pub real_time_factor: Option<f64>,
    /// Mean commanded u_T over the last 2 s of the run, N.
    pub hover_thrust_n: f64,
    /// false when the run diverged: a stability bound broke (`crate::headless::stability`,
    /// `docs/scenarios.md`; the reason in `unstable_reason`), or a non-finite value was recorded.
    pub stable: bool,
    /// max_t ||e_w||, rad/s.
    pub max_angular_velocity_error_rad_s: f64,
    /// Position at the last sample, world NED, m.
    pub final_position_ned_m: [f64; 3],
    /// Commanded u_T at the last sample, N.
    pub final_thrust_n: f64,
    /// Rows pushed (controller steps recorded).
    pub samples: usize,
    /// Ground/ceiling effect and contact (runs with an `[environment]` surface); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub environment: Option<EnvironmentSummary>,
    /// Why `stable` is false (the bound broken and when, `docs/scenarios.md`); null when stable.
    #[serde(default)]
    pub unstable_reason: Option<String>,
    /// Share of controller ticks whose allocation could not give the requested wrench, [0, 1];
    /// 0 with ideal actuators.
    #[serde(default)]
    pub saturated_fraction: f64,
    /// True mass at the end of the run (plant mass plus payload), kg: compare
    /// `estimated_mass_kg` with it.
    #[serde(default)]
    pub true_mass_kg: f64,
    /// Load-time warnings (the torque check of `crate::headless::stability`); absent when none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// The onboard estimator against the truth (`[sensors] ekf = true`); absent otherwise. The
    /// tracking figures above are then the truth's (what the vehicle did), not the controller's
    /// view through its estimate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimation: Option<EstimationSummary>,
}

impl Summary {
    /// Pretty JSON (the form written to `summary.json` and printed by `octolink run`).
    pub fn to_json_pretty(&self) -> String {
        // Plain numbers, strings, bools and options: serialization cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Write pretty JSON plus a newline to `path`.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), OutputError> {
        let path = path.as_ref();
        std::fs::write(path, self.to_json_pretty() + "\n").map_err(|e| OutputError::io(path, e))
    }
}

impl Recorder {
    /// Statistics of all pushed rows combined with what the caller knows.
    /// `stable` = not `info.diverged`, at least one row, and no non-finite value recorded.
    pub fn summary(&self, info: &RunInfo) -> Summary {
        let last = self.last.unwrap_or_default();
        let n = self.pushed;
        let rms = if n > 0 {
            (self.sum_sq_pos_err / n as f64).sqrt()
        } else {
            0.0
        };
        let hover = if self.thrust_window.is_empty() {
            0.0
        } else {
            self.thrust_window.iter().map(|(_, u)| u).sum::<f64>() / self.thrust_window.len() as f64
        };
        let sim_time_s = last.time_s;
        let real_time_factor = (info.wall_time_s > 0.0).then(|| sim_time_s / info.wall_time_s);
        Summary {
            scenario: info.scenario.clone(),
            max_position_error_m: self.max_pos_err,
            rms_position_error_m: rms,
            final_position_error_m: norm(&last.pos_err_m),
            max_attitude_error: self.max_sq_att_err.sqrt(),
            max_velocity_error_m_s: self.max_sq_vel_err.sqrt(),
            estimated_force_n: info.estimated_force_n,
            estimated_torque_nm: info.estimated_torque_nm,
            estimated_mass_kg: info.estimated_mass_kg,
            estimator_settling_time_s: info.estimator_settling_time_s,
            sim_time_s,
            wall_time_s: info.wall_time_s,
            real_time_factor,
            hover_thrust_n: hover,
            stable: !info.diverged && self.all_finite && n > 0,
            max_angular_velocity_error_rad_s: self.max_sq_rate_err.sqrt(),
            final_position_ned_m: last.pos_ned_m,
            final_thrust_n: last.thrust_n,
            samples: n,
            environment: self.environment_summary(&last),
            unstable_reason: info.unstable_reason.clone().or_else(|| {
                (!self.all_finite).then(|| "a non-finite value was recorded".to_string())
            }),
            saturated_fraction: info.saturated_fraction,
            true_mass_kg: info.true_mass_kg,
            warnings: info.warnings.clone(),
            estimation: info.estimation.clone(),
        }
    }

    fn environment_summary(&self, last: &Row) -> Option<EnvironmentSummary> {
        let fin = last.env?;
        let rotors = last.rotor_count.min(MAX_ROTORS);
        let k = self.env_window.len().max(1) as f64;
        let mut gain = vec![0.0; rotors];
        let mut thrust = 0.0;
        let mut torque = [0.0; 3];
        for (_, e) in &self.env_window {
            for (g, v) in gain.iter_mut().zip(&e.rotor_gain[..rotors]) {
                *g += v / k;
            }
            thrust += e.effect_thrust_n / k;
            for (t, v) in torque.iter_mut().zip(e.effect_torque_frd_nm) {
                *t += v / k;
            }
        }
        Some(EnvironmentSummary {
            mean_rotor_thrust_gain: gain,
            final_rotor_thrust_gain: fin.rotor_gain[..rotors].to_vec(),
            mean_effect_thrust_n: thrust,
            mean_effect_torque_frd_nm: torque,
            max_effect_torque_nm: self.max_effect_torque,
            final_gear_height_m: fin.gear_height_m,
            final_on_ground: fin.on_ground,
        })
    }
}
