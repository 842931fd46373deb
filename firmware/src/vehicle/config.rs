//! Parameters -> control stack: the controller kind (OCT_CTRL), the estimator (OCT_EST_EN,
//! OCT_EST_ORDER, OCT_EST_POLE) and its compensation (OCT_EST_COMP), the measured control period,
//! and the estimator's sample each step. Decisions in `docs/control.md`:
//! - the estimator samples every step while the vehicle is armed and airborne, on the wrench of
//!   the *measured* rotor speeds when the board reports them (`Sensors::rotor_speed_rad_s`, ESC
//!   telemetry), else on the wrench of the *commanded* speeds after allocation; on the ground
//!   (landed, or the land detector's ground contact) it is held at zero (the ground's reaction is no disturbance to fly against) and restarts from the
//!   momentum at lift-off;
//! - the compensation share ramps between 0 and 1 over [`COMP_RAMP_S`] (OCT_EST_COMP switched in
//!   flight, or OCT_EST_EN turned off with compensation on: the estimator is dropped once the share
//!   is 0), so no switch steps the command;
//! - a change of order or pole restarts the estimator cleanly (`control::stack::reconfigure`).

use super::Vehicle;
use crate::control::{ControllerKind, EstimatorConfig};
use crate::params::Params;
use crate::Real;

/// Control period assumed before two steps were seen, s (1 kHz, the SITL's default rate).
pub(super) const DEFAULT_DT_S: Real = 1e-3;
/// Longest step accepted as the estimator's sample time, s; a longer gap holds the estimator.
pub(super) const MAX_DT_S: Real = 0.02;
/// Time for the compensation share to go from 0 to 1 (or back), s.
pub const COMP_RAMP_S: Real = 1.0;

/// OCT_CTRL -> controller kind (0 geometric, 1 hierarchical, 2 passivity).
pub(super) fn controller_kind(p: &Params) -> ControllerKind {
    match p.oct_ctrl() {
        1 => ControllerKind::Hierarchical,
        2 => ControllerKind::Passivity,
        _ => ControllerKind::Geometric,
    }
}

impl Vehicle {
    /// Bring the estimator in line with OCT_EST_*: on, off (after the compensation ramped out),
    /// new order or pole (clean restart).
    pub(super) fn sync_estimator(&mut self) {
        sync_estimator(&mut self.control, &self.params, self.dt_s);
    }

    /// The control period from the step times (the estimator's T_s).
    pub(super) fn measure_period(&mut self, now_s: Real) {
        if !now_s.is_finite() {
            return;
        }
        if let Some(t) = self.last_step_s {
            let dt = now_s - t;
            if dt > 0.0 && dt <= MAX_DT_S {
                self.dt_s = dt;
            }
        }
        self.last_step_s = Some(now_s);
    }

    /// One estimator sample (see the module documentation) and the compensation ramp.
    pub(super) fn estimator_sample(
        &mut self,
        state: &crate::state::VehicleState,
        sensors: &super::Sensors,
    ) {
        if !self.control.has_estimator() {
            return;
        }
        // PX4 resets its velocity integrators on "maybe landed" (mc_pos_control
        // `limit_thrust_during_landing`): on ground contact the ground's reaction is no
        // disturbance to compensate, or the compensation holds the thrust up and the landing is
        // never detected (issue 18, the EKF flight of the QEMU example).
        let airborne =
            self.commander.armed() && !self.commander.landed() && !self.commander.ground_contact();
        if !airborne || self.control.set_sample_time_s(self.dt_s).is_err() {
            self.control.reset_estimator_at_rest();
            self.control.set_compensation_scale(0.0);
        } else {
            if let Some(measured) = sensors.rotor_speed_rad_s.as_ref() {
                let produced = self.allocator.wrench_of_reported(measured);
                self.control.set_produced(produced);
            }
            self.control.observe(state);
            let target = if self.control.compensation_requested() {
                1.0
            } else {
                0.0
            };
            let k = self.control.compensation_scale();
            let step = self.dt_s / COMP_RAMP_S;
            let next = if target > k {
                crate::fastmath::min(k + step, target)
            } else {
                crate::fastmath::max(k - step, target)
            };
            self.control.set_compensation_scale(next);
        }
        if !self.params.oct_est_en() && self.control.compensation_scale() == 0.0 {
            let _ = self.control.set_estimator(None, self.dt_s);
        }
    }
}

/// [`Vehicle::sync_estimator`] on a control stack, parameters and control period (s).
pub(super) fn sync_estimator<const N: usize>(
    control: &mut crate::control::ControlStack<N>,
    p: &Params,
    dt_s: Real,
) {
    let want = if p.oct_est_en() {
        Some(EstimatorConfig {
            order: p.oct_est_order(),
            pole_rad_s: p.oct_est_pole_rad_s(),
            compensate: p.oct_est_comp(),
        })
    } else if control.compensation_scale() > 0.0 {
        // Ramp the compensation out first, then drop the estimator (`estimator_sample`).
        control.estimator_config().map(|c| EstimatorConfig {
            compensate: false,
            ..c
        })
    } else {
        None
    };
    // The table bounds order (1..=8) and pole (p T_s < 2 for T_s <= MAX_DT_S), so this cannot
    // fail; if it ever did, the stack would keep its previous estimator.
    let _ = control.set_estimator(want, dt_s);
}
