//! Live reconfiguration of a [`ControlStack`] in flight (the flight vehicle's parameters
//! OCT_CTRL, OCT_EST_*): controller kind, estimator on/off, order and pole, sample time, the
//! compensation share, and the reset at rest on the ground.
//!
//! "Clean" restart on a change of order or pole: the new estimator starts with every gamma_i at
//! the old estimate (the steady state of the recursion for a constant wrench, seed eq. 36) and
//! re-synchronises its momentum q(k) with the next measurement, so the estimate is continuous
//! (no jump, no transient from a zero start) and the new dynamics apply from there on.

use super::{ControlStack, Controller, ControllerKind, EstimatorConfig};
use crate::control::estimator::{
    EstimatorError, EstimatorParams, MomentumEstimator, WrenchEstimate,
};
use crate::{Real, Vec3};

impl<const N: usize> ControlStack<N> {
    /// Switch the controller (same parameters). The caller decides when this is allowed (the
    /// vehicle only on the ground).
    pub fn set_kind(&mut self, kind: ControllerKind) {
        if self.controller.kind() != kind {
            self.controller = Controller::new(kind, &self.params);
        }
    }

    /// The estimator configuration now (`None` without estimator).
    pub fn estimator_config(&self) -> Option<EstimatorConfig> {
        self.estimator.as_ref().map(|e| EstimatorConfig {
            order: e.params().order,
            pole_rad_s: e.params().pole_rad_s,
            compensate: self.compensate,
        })
    }

    /// Turn the estimator on or off or change its order or pole at the sample time `dt_s`
    /// (s, > 0). A change of order or pole restarts it cleanly (module documentation); `None`
    /// drops it with its estimate. `compensate` here is the target only: the share fed back is
    /// [`Self::set_compensation_scale`]'s. On error nothing changes.
    pub fn set_estimator(
        &mut self,
        config: Option<EstimatorConfig>,
        dt_s: Real,
    ) -> Result<(), EstimatorError> {
        let Some(cfg) = config else {
            self.estimator = None;
            self.compensate = false;
            self.comp_scale = 0.0;
            self.estimate = WrenchEstimate::default();
            self.torque_body_frd_nm = Vec3::zeros();
            return Ok(());
        };
        let same = self.estimator.as_ref().is_some_and(|e| {
            e.params().order == cfg.order && e.params().pole_rad_s == cfg.pole_rad_s
        });
        if !same {
            let est = MomentumEstimator::new(EstimatorParams {
                mass_kg: self.params.mass_kg,
                inertia_frd_kgm2: self.params.inertia_frd_kgm2,
                order: cfg.order,
                pole_rad_s: cfg.pole_rad_s,
                dt_s,
            })?;
            // Preloaded in its place (not on the stack, then copied in: ~1 kB of unrolled
            // stores at opt-level 3, docs/embedded.md "Flash (H14j)").
            let had_estimator = self.estimator.is_some();
            let est = self.estimator.insert(est);
            if had_estimator {
                est.preload(&self.estimate);
            } else {
                self.estimate = WrenchEstimate::default();
                est.hold();
            }
        }
        self.compensate = cfg.compensate;
        Ok(())
    }

    /// The estimator's sample time, s (refused, unchanged, when not positive or p T_s >= 2).
    pub fn set_sample_time_s(&mut self, dt_s: Real) -> Result<(), EstimatorError> {
        match self.estimator.as_mut() {
            Some(e) => e.set_dt_s(dt_s),
            None => Ok(()),
        }
    }

    /// Share of the estimate fed back, clamped to 0..=1 (0 without estimator).
    pub fn set_compensation_scale(&mut self, scale: Real) {
        self.comp_scale = if self.estimator.is_some() && scale.is_finite() {
            scale.clamp(0.0, 1.0)
        } else {
            0.0
        };
    }

    /// Share of the estimate fed back now, 0..=1.
    pub fn compensation_scale(&self) -> Real {
        self.comp_scale
    }

    /// Compensation is asked for (the target of the share).
    pub fn compensation_requested(&self) -> bool {
        self.compensate
    }

    /// On the ground: estimate back to zero (the ground's reaction is not a disturbance to fly
    /// against), and the next sample re-synchronises the momentum (so it may be called every
    /// tick while landed, and the estimator starts in flight from the momentum at lift-off).
    pub fn reset_estimator_at_rest(&mut self) {
        if let Some(e) = self.estimator.as_mut() {
            e.reset();
            e.hold();
            self.estimate = WrenchEstimate::default();
            self.torque_body_frd_nm = Vec3::zeros();
        }
    }
}
