//! The onboard state estimator: an error-state extended Kalman filter (Solà 2017, PX4 EKF2's
//! states, gating and failure logic) that builds the [`VehicleState`] the flight software flies
//! on from the raw samples of [`crate::sensors::SensorFrame`]. `docs/estimation.md` has the
//! formulation, the parameters and the failsafes.
//!
//! Files: `ekf` (state, covariance, the step, alignment), `predict` (IMU prediction), `fuse`
//! (scalar fusion, gating, injection, resets), `fuse_gps` (GPS checks and delayed fusion),
//! `fuse_aux` (height, heading, rangefinder, constant position), `buffer` (delayed states),
//! `checks` (status, pre-flight checks, position validity), `status` (the reported types),
//! `calibration` (CAL_ACC0_*, CAL_GYRO0_*, CAL_MAG0_* applied to the raw samples first, as PX4's
//! sensors module does before EKF2).
//!
//! [`Estimation`] is what the vehicle holds: the filter runs whenever the board gives IMU
//! samples; with EKF2_EN = 0 the vehicle still flies on the true state the caller passes, and
//! [`Estimation::estimate`] / [`Estimation::status`] report that state and
//! [`EstimatorStatus::ideal`].

mod buffer;
mod calibration;
mod checks;
mod ekf;
mod fail;
mod fuse;
mod fuse_aux;
mod fuse_gps;
mod fuse_mag;
mod predict;
mod status;

pub use buffer::DELAY_BUFFER_LEN;
pub use calibration::Calibration;
pub use checks::{PositionValidity, POS_FS_EPH_M};
pub use ekf::{
    Cov, Ekf, Nominal, StateVec, GPS_CHECK_PASS_S, I_BA, I_BB, I_BG, I_P, I_TH, I_V,
    NOAID_TIMEOUT_S, N_STATES, PREDICT_PERIOD_S, RESET_TIMEOUT_S,
};
pub use fail::EstimatorFail;
pub use status::{flags, EstimatorStatus, Innovations};

use crate::params::Params;
use crate::sensors::SensorFrame;
use crate::state::VehicleState;

/// The estimate the vehicle flies on, its health, and the filter behind it.
#[derive(Clone, Debug)]
pub struct Estimation {
    ekf: Ekf,
    enabled: bool,
    estimate: VehicleState,
    status: EstimatorStatus,
    validity: PositionValidity,
    /// GPS fused at the last step, and the transition of this step (true = started).
    gps_fused: bool,
    gnss_transition: Option<bool>,
}

impl Default for Estimation {
    fn default() -> Self {
        Self::new()
    }
}

impl Estimation {
    /// At rest at home, filter not aligned, EKF2_EN off (a `const fn`: `Vehicle::empty`).
    pub const fn new() -> Self {
        Self {
            ekf: Ekf::new(),
            enabled: false,
            estimate: VehicleState::at_rest(crate::const_zeros()),
            status: EstimatorStatus::ideal(),
            validity: PositionValidity::NEW,
            gps_fused: false,
            gnss_transition: None,
        }
    }

    /// One step: run the filter on `raw` (when it has an IMU sample) corrected by the CAL_*
    /// parameters ([`Calibration`]), then take the estimate from it (EKF2_EN = 1) or from
    /// `truth` (EKF2_EN = 0). `landed`: the land detector's view.
    pub fn step(&mut self, truth: &VehicleState, raw: &SensorFrame, p: &Params, landed: bool) {
        let was_enabled = self.enabled;
        self.enabled = p.ekf2_en();
        if raw.imu.is_some() || self.enabled {
            match Calibration::of(p) {
                Some(c) if raw.imu.is_some() || raw.mag.is_some() => {
                    update_calibrated(&mut self.ekf, &c, raw, p, landed)
                }
                _ => self.ekf.update(raw, p, landed),
            }
        }
        if self.enabled {
            self.estimate = self.ekf.state();
            self.status = *self.ekf.status();
            let xy_valid = self.ekf.tilt_aligned() && self.ekf.horizontal_aided();
            let valid = self.validity.update(
                self.ekf.time_s(),
                xy_valid,
                self.status.pos_horiz_accuracy_m,
            );
            self.status.converged = self.ekf.tilt_aligned() && self.ekf.yaw_aligned() && valid;
        } else {
            self.estimate = *truth;
            // Written when the filter hands over (or never ran): `status` stays ideal while off,
            // so the per-step copy of the status (~130 bytes) is skipped (same values).
            if was_enabled {
                self.status = EstimatorStatus::ideal();
            }
        }
        let fused = self.enabled && self.status.gps_ok;
        self.gnss_transition = (fused != self.gps_fused).then_some(fused);
        self.gps_fused = fused;
    }

    /// The GPS fusion started (`Some(true)`) or stopped (`Some(false)`) at the last step (PX4
    /// reports "GNSS data fusion started/stopped" while armed).
    pub fn gnss_transition(&self) -> Option<bool> {
        self.gnss_transition
    }

    /// The state estimate (NED relative to home, FRD body).
    pub fn estimate(&self) -> &VehicleState {
        &self.estimate
    }

    /// Health of the estimate.
    pub fn status(&self) -> &EstimatorStatus {
        &self.status
    }

    /// The filter (running in the background while EKF2_EN = 0 if the board gives samples).
    pub fn ekf(&self) -> &Ekf {
        &self.ekf
    }

    /// EKF2_EN was on at the last step.
    pub fn enabled(&self) -> bool {
        self.enabled
    }

    /// The local position is valid (`Context::position_valid`): always with EKF2_EN = 0, else
    /// GPS aided within EKF2_NOAID_TOUT and eph within COM_POS_FS_EPH (PX4 hysteresis).
    pub fn position_valid(&self) -> bool {
        !self.enabled || self.validity.valid()
    }

    /// The first pre-flight failure (`None` = ready, and always with EKF2_EN = 0).
    pub fn preflight_fail(&self) -> Option<EstimatorFail> {
        if self.enabled {
            self.ekf.preflight_fail()
        } else {
            None
        }
    }
}

/// The filter's step on `raw` corrected by `c`. Out of line so that the corrected copy of the
/// frame takes stack only when a calibration is set (the embedded loop-stack figure,
/// docs/embedded.md).
#[inline(never)]
fn update_calibrated(ekf: &mut Ekf, c: &Calibration, raw: &SensorFrame, p: &Params, landed: bool) {
    ekf.update(&c.correct(raw), p, landed);
}
