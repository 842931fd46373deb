//! One control step of the [`Vehicle`]: commander -> estimator sample -> failure detector ->
//! wrench -> allocation.

use super::failures::FailureAction;
use super::probe::{NoProbe, Stage, StageProbe};
use super::{context, Sensors, Vehicle, VehicleOutput, IDLE_SPEED_FRACTION};
use crate::airframe::MAX_ROTORS;
use crate::allocation::Allocation;
use crate::commander::{AttitudeSetpoint, Guidance, OffboardSetpoint};
use crate::state::{VehicleState, Wrench};
use crate::trajectory::FlatOutput;
use crate::{Mat3, Real, Vec3};

impl Vehicle {
    /// One control step at `now_s` (s, monotonic).
    pub fn step(&mut self, now_s: Real, state: &VehicleState, sensors: &Sensors) -> VehicleOutput {
        self.step_probed(now_s, state, sensors, &mut NoProbe)
    }

    /// [`Self::step`] with `probe` told as each [`Stage`] starts and ends (board profiling,
    /// `docs/embedded.md`); the same result as [`Self::step`].
    pub fn step_probed(
        &mut self,
        now_s: Real,
        state: &VehicleState,
        sensors: &Sensors,
        probe: &mut impl StageProbe,
    ) -> VehicleOutput {
        probe.enter(Some(Stage::Commander));
        let out = self.step_stages(now_s, state, sensors, probe);
        probe.enter(None);
        out
    }

    fn step_stages(
        &mut self,
        now_s: Real,
        state: &VehicleState,
        sensors: &Sensors,
        probe: &mut impl StageProbe,
    ) -> VehicleOutput {
        self.measure_period(now_s);
        // The onboard EKF (feature `ekf`). With EKF2_EN = 1 everything below flies on the
        // estimate (`docs/estimation.md`); with EKF2_EN = 0, or without the EKF, on `state`
        // itself, flown without a copy.
        #[cfg(feature = "ekf")]
        let estimate;
        #[cfg(feature = "ekf")]
        let state = {
            let landed = !self.in_air();
            probe.enter(Some(Stage::Ekf));
            self.estimation
                .step(state, &sensors.raw, &self.params, landed);
            probe.enter(Some(Stage::Commander));
            if let (Some(started), true) =
                (self.estimation.gnss_transition(), self.commander.armed())
            {
                self.commander.report(if started {
                    crate::commander::Event::GnssFusionStarted
                } else {
                    crate::commander::Event::GnssFusionStopped
                });
            }
            if self.estimation.enabled() {
                estimate = *self.estimation.estimate();
                &estimate
            } else {
                state
            }
        };
        let mission_valid = self.mission_valid();
        let geofence = self.geofence_status(state);
        // The context borrows the parameters in place (no per-step copy of `Params`); it is
        // built again, identically, where a failure action needs it after `&mut self` calls.
        // Field by field, so that it borrows only `params`, `model`, `estimation` and `rally`.
        macro_rules! ctx_of {
            ($v:expr) => {
                context(
                    &$v.params,
                    &$v.model,
                    $v.last_thrust_cmd_n,
                    state,
                    sensors,
                    mission_valid,
                    #[cfg(feature = "ekf")]
                    &$v.estimation,
                    geofence,
                    &$v.rally,
                )
            };
        }
        if self.commander.is_terminated() {
            return self.motors_off();
        }
        let guidance = {
            let ctx = ctx_of!(self);
            #[cfg(feature = "mission")]
            self.mission.update(now_s, &mut self.commander, &ctx);
            let dt_s = self.commander.update_state(now_s, &ctx);
            probe.enter(Some(Stage::Reference));
            self.commander.update_guidance(now_s, dt_s, &ctx)
        };
        probe.enter(Some(Stage::Estimator));
        self.estimator_sample(state, sensors);
        probe.enter(Some(Stage::Commander));
        let attitude_controlled = !matches!(guidance, Guidance::Idle | Guidance::SpoolIdle);
        if let Some(action) = self.detect_failures(now_s, state, sensors, attitude_controlled) {
            let ctx = ctx_of!(self);
            match action {
                FailureAction::Disarm => self.commander.disarm_by_failure(&ctx),
                FailureAction::Terminate => self.commander.terminate_by_failure(&ctx),
            }
        }
        if self.commander.is_terminated() || !self.commander.armed() {
            return self.motors_off();
        }

        probe.enter(Some(Stage::Controller));
        let mut attitude_desired = (None, None);
        // The reference is borrowed (from `guidance` or `hold`) until the output takes its one
        // copy: on a board each copy of a `FlatOutput` (72 bytes) is a `memcpy` call.
        let hold;
        let (commanded, reference, att_err, idle) = match &guidance {
            Guidance::Idle => (Wrench::default(), None, 0.0, Some(0.0)),
            Guidance::SpoolIdle => (Wrench::default(), None, 0.0, Some(IDLE_SPEED_FRACTION)),
            Guidance::Track(reference) => {
                let (w, e, d) = self.track(state, reference);
                attitude_desired = (d.map(|d| d.0), d.map(|d| d.1));
                (w, Some(reference), e, None)
            }
            Guidance::Attitude(sp) | Guidance::Offboard(OffboardSetpoint::Attitude(sp)) => {
                let (w, e) = self.attitude_wrench(state, sp);
                let w_d = sp.rot_frd_to_ned.transpose() * Vec3::z() * sp.yaw_rate_rad_s;
                attitude_desired = (Some(sp.rot_frd_to_ned), Some(w_d));
                (w, None, e, None)
            }
            Guidance::Offboard(OffboardSetpoint::Rates(sp)) => {
                attitude_desired = (None, Some(sp.rate_frd_rad_s));
                let tau = self.control.rate_torque(state, &sp.rate_frd_rad_s);
                let thrust = sp.thrust.clamp(0.0, 1.0) * self.model.airframe.max_thrust_n();
                (
                    Wrench {
                        thrust_n: thrust,
                        torque_frd_nm: tau,
                    },
                    None,
                    0.0,
                    None,
                )
            }
            Guidance::Offboard(OffboardSetpoint::Local(_)) => {
                // The commander shapes local setpoints into `Track`; hold here if it ever does not.
                hold = FlatOutput::hover(
                    state.pos_ned_m,
                    crate::so3::euler_zyx(&state.rot_frd_to_ned).z,
                );
                let (w, e, d) = self.track(state, &hold);
                attitude_desired = (d.map(|d| d.0), d.map(|d| d.1));
                (w, Some(&hold), e, None)
            }
        };
        probe.enter(Some(Stage::Allocation));
        let allocation = match idle {
            Some(fraction) => self.idle_allocation(fraction),
            None => self.allocator.allocate(&commanded),
        };
        let mut out = self.finish_step(allocation, commanded, reference, att_err);
        out.attitude_desired = attitude_desired;
        out
    }

    /// Every healthy rotor at `fraction` of w_max (at least w_min when spinning).
    fn idle_allocation(&self, fraction: Real) -> Allocation {
        let mut omega = [0.0; MAX_ROTORS];
        let w = fraction * self.model.airframe.omega_max_rad_s;
        let w = if fraction > 0.0 {
            crate::fastmath::max(w, self.model.airframe.omega_min_rad_s)
        } else {
            0.0
        };
        let mask = self.allocator.mask();
        for (i, o) in omega
            .iter_mut()
            .enumerate()
            .take(self.model.airframe.rotor_count())
        {
            if i < 16 && mask & (1 << i) != 0 {
                *o = w;
            }
        }
        let produced = self.allocator.wrench_of(&omega);
        Allocation {
            omega_rad_s: omega,
            produced,
            unallocated: Wrench::default(),
            saturated: false,
        }
    }

    fn finish_step(
        &mut self,
        allocation: Allocation,
        commanded: Wrench,
        reference: Option<&FlatOutput>,
        att_err: Real,
    ) -> VehicleOutput {
        self.last_thrust_n = allocation.produced.thrust_n;
        self.last_thrust_cmd_n = commanded.thrust_n;
        self.last_omega_cmd_rad_s = allocation.omega_rad_s;
        // The estimator's produced wrench until measured rotor speeds replace it next step.
        self.control.set_produced(allocation.produced);
        let mut out = VehicleOutput {
            omega_cmd_rad_s: allocation.omega_rad_s,
            commanded,
            allocation,
            reference: None,
            att_err,
            attitude_desired: (None, None),
        };
        // Copied straight into the output (`reference.copied()` went through a temporary: two
        // `memcpy` calls on a board).
        if let Some(r) = reference {
            out.reference = Some(*r);
        }
        out
    }

    /// Motors off (disarmed by a failure action, or flight termination).
    fn motors_off(&mut self) -> VehicleOutput {
        let omega = [0.0; MAX_ROTORS];
        let allocation = Allocation {
            omega_rad_s: omega,
            produced: self.allocator.wrench_of(&omega),
            unallocated: Wrench::default(),
            saturated: false,
        };
        self.finish_step(allocation, Wrench::default(), None, 0.0)
    }

    /// Track `reference` through the control stack: (wrench, ||e_R||, the geometric controller's
    /// (R_d, w_d) for the logs). Where an RPY controller cannot be evaluated (pitch at +-90 deg)
    /// the geometric controller with the same gains flies that step (`docs/control.md`).
    #[allow(clippy::type_complexity)]
    fn track(
        &mut self,
        state: &VehicleState,
        reference: &FlatOutput,
    ) -> (Wrench, Real, Option<(Mat3, Vec3)>) {
        let limited;
        let reference = if self.allocator.mask()
            == crate::allocation::all_rotors_mask(self.model.airframe.rotor_count())
        {
            reference
        } else {
            limited = super::failures::heading_limited(reference, state);
            &limited
        };
        let (out, _fallback) = self.control.control_or_geometric(state, reference);
        (
            out.wrench,
            crate::fastmath::norm3(&out.att_err),
            out.attitude_desired,
        )
    }

    fn attitude_wrench(&self, state: &VehicleState, sp: &AttitudeSetpoint) -> (Wrench, Real) {
        // Heading-rate feed-forward about world down, expressed in the desired body frame.
        let w_d = sp.rot_frd_to_ned.transpose() * Vec3::z() * sp.yaw_rate_rad_s;
        let (tau, e_r) = self
            .control
            .attitude_torque(state, &sp.rot_frd_to_ned, &w_d);
        let thrust = sp.thrust.clamp(0.0, 1.0) * self.model.airframe.max_thrust_n();
        (
            Wrench {
                thrust_n: thrust,
                torque_frd_nm: tau,
            },
            crate::fastmath::norm3(&e_r),
        )
    }
}
