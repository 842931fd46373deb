//! The onboard state estimator: an error-state extended Kalman filter (Solà 2017, PX4 EKF2's
//! states and gating) that builds the [`VehicleState`] the flight software flies on from the raw
//! samples of [`crate::sensors::SensorFrame`]. `docs/estimation.md` has the formulation.
//!
//! With EKF2_EN = 0 the vehicle flies on the true state the caller passes, and [`Estimation`]
//! only reports it back ([`EstimatorStatus::ideal`]).

mod status;

pub use status::{flags, EstimatorStatus, Innovations};

use crate::state::VehicleState;
use crate::Vec3;

/// The estimate the vehicle flies on and its health.
#[derive(Clone, Debug)]
pub struct Estimation {
    estimate: VehicleState,
    status: EstimatorStatus,
}

impl Default for Estimation {
    fn default() -> Self {
        Self::new()
    }
}

impl Estimation {
    /// At rest at home, ideal status.
    pub fn new() -> Self {
        Self {
            estimate: VehicleState::at_rest(Vec3::zeros()),
            status: EstimatorStatus::ideal(),
        }
    }

    /// EKF off: the estimate is the true state passed in.
    pub fn pass_through(&mut self, truth: &VehicleState) {
        self.estimate = *truth;
        self.status = EstimatorStatus::ideal();
    }

    /// The state estimate (NED relative to home, FRD body).
    pub fn estimate(&self) -> &VehicleState {
        &self.estimate
    }

    /// Health of the estimate.
    pub fn status(&self) -> &EstimatorStatus {
        &self.status
    }
}
