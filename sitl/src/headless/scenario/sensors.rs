//! The `[sensors]` table of a scenario (issue 18): fly the controller on the onboard estimator
//! (`firmware::estimation`, PX4 EKF2_EN = 1) fed by the plant's seeded sensor models
//! (`crate::physics::sensors`), instead of on the true state. Absent, or `ekf = false`, the run
//! is what it was before the table existed (bit for bit: no sensor is even built).
//!
//! May use the siblings [`super::schema`], [`super::error`] and [`crate::physics::sensors`] only.
//! Semantics in `docs/scenarios.md` ("Sensors and the onboard EKF").

use serde::{Deserialize, Serialize};

use crate::physics::sensors::SensorModel;

use super::error::ScenarioError;
use super::schema::Scenario;

/// Slowest controller rate the EKF accepts, Hz: one IMU sample per tick at most, and the filter
/// predicts its covariance every 10 ms (PX4 EKF2_PREDICT_US).
pub const MIN_EKF_RATE_HZ: u32 = 100;

/// `sensors.model`: which set of sensor-model defaults (docs/estimation.md, "SITL sensor models").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SensorModelName {
    /// Perfect sensors: no noise, bias, offset or latency.
    #[default]
    Ideal,
    /// PX4-like noise (the realtime SITL's `SIM_SENS_MODEL` 1).
    Px4Default,
}

impl SensorModelName {
    /// The physics model.
    pub fn model(self) -> SensorModel {
        match self {
            Self::Ideal => SensorModel::Ideal,
            Self::Px4Default => SensorModel::Px4Default,
        }
    }

    /// The name as written in a scenario file.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ideal => "ideal",
            Self::Px4Default => "px4-default",
        }
    }
}

/// `[sensors]`: every key optional; the default flies on the true state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorsConfig {
    /// `"ideal"` | `"px4-default"`. Default "ideal".
    pub model: SensorModelName,
    /// Seed of every sensor noise stream (integer >= 0). Default 0. The same seed gives
    /// bit-identical samples and estimates.
    pub seed: u64,
    /// Fly the controller (and the momentum estimator) on the onboard EKF's estimate. Default
    /// false: the sensors are not simulated at all.
    pub ekf: bool,
    /// The vehicle's accelerometer is calibrated (CAL_ACC0_* from PX4's six-point calibration of
    /// the simulated IMU, `physics::sensors::calibration`), as the realtime SITL boots. Default
    /// true; false flies the raw turn-on bias and scale error.
    pub calibrated: bool,
}

impl Default for SensorsConfig {
    fn default() -> Self {
        Self {
            model: SensorModelName::default(),
            seed: 0,
            ekf: false,
            calibrated: true,
        }
    }
}

impl Scenario {
    /// `[sensors]`: the EKF needs a controller step of at most 10 ms.
    pub(super) fn validate_sensors(&self) -> Result<(), ScenarioError> {
        let rate = self.controller.rate_hz;
        if self.sensors.ekf && rate < MIN_EKF_RATE_HZ {
            return Err(ScenarioError::invalid(
                "sensors.ekf",
                format!(
                    "needs controller.rate_hz >= {MIN_EKF_RATE_HZ} (one IMU sample per step, \
                     covariance predicted every 10 ms), got {rate}"
                ),
            ));
        }
        Ok(())
    }
}
