//! [`ControlStack`]: whichever of the three controllers [`ControllerKind`] selects (geometric,
//! hierarchical, passivity-based; seed Ex. 2 and 5) and, optionally, the momentum-based wrench
//! estimator (seed Ex. 4), with the estimate fed back when [`EstimatorConfig::compensate`] is set.
//!
//! Per controller period the caller runs [`ControlStack::step`] with the measured state and the
//! reference, allocates the wrench, and then tells the stack what the rotors really produced over
//! the period ([`ControlStack::set_produced`]): the estimator needs the produced u_T and tau_b
//! (after saturation), not the commanded ones.
//!
//! Compensation: the geometric controller subtracts `f_e_hat` (NED) from its force and
//! `Q^-T tau_e_hat` (the generalized torque as a body torque) from its torque; the RPY controllers
//! take `f_e_hat` in eq. 18 and `tau_e_hat` in generalized coordinates (eq. 14 via `Q^-T`, eq. 15).
//!
//! No heap: the estimator lives inline (`MomentumEstimator<N>`, N = [`MAX_ORDER`] by default).

use super::estimator::{
    EstimatorError, EstimatorParams, MomentumEstimator, MomentumMeasurement, WrenchEstimate,
    MAX_ORDER,
};
use super::geometric::{GeometricController, GeometricGains, GeometricOutput, GeometricParams};
use super::hierarchical::{
    HierarchicalController, HierarchicalGains, HierarchicalParams, RpyOutput,
};
use super::passivity::{PassivityController, PassivityGains, PassivityParams};
use super::position_loop::PositionLoopParams;
use super::rpy::RpyError;
use crate::state::{VehicleState, Wrench};
use crate::trajectory::FlatOutput;
use crate::{Mat3, Real, Vec3};

/// Which controller flies the position modes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ControllerKind {
    /// Geometric SE(3), seed Ex. 5 eq. (49)-(59) (the SITL's and the vehicle's default).
    #[default]
    Geometric,
    /// Hierarchical RPY, seed eq. (14), (16), (18).
    Hierarchical,
    /// Passivity-based RPY, seed eq. (15), (16), (18).
    Passivity,
}

/// The nominal model and the gains common to the three controllers.
///
/// All three take K_p, K_v for the position loop. K_R, K_w are the geometric attitude gains;
/// the passivity-based controller uses them as K_o, D_o (N m/rad, N m s/rad) with
/// nu = [`PassivityGains::DEFAULT_NU`]; the hierarchical one divides them by the principal
/// inertias (rad/s^2 per rad, 1/s), so that near hover all three attitude loops are alike.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerParams {
    /// Nominal mass, kg, > 0.
    pub mass_kg: Real,
    /// Nominal inertia, FRD, kg m^2 (the RPY controllers use its diagonal for their gains).
    pub inertia_frd_kgm2: Mat3,
    /// K_p, N/m, > 0, per NED axis.
    pub kp: Vec3,
    /// K_v, N s/m, > 0, per NED axis.
    pub kv: Vec3,
    /// K_R, N m (per unit of e_R), > 0, per FRD axis.
    pub kr: Vec3,
    /// K_w, N m s/rad, > 0, per FRD axis.
    pub kw: Vec3,
    /// Tilt limit of the commanded thrust vector, rad, in (0, pi/2) (`None` = unlimited).
    pub max_tilt_rad: Option<Real>,
}

impl ControllerParams {
    /// The geometric controller's parameters (seed eq. 50, 60).
    #[cfg_attr(octolink_size, inline(never))]
    pub fn geometric(&self) -> GeometricParams {
        GeometricParams {
            mass_kg: self.mass_kg,
            inertia_frd_kgm2: self.inertia_frd_kgm2,
            gains: GeometricGains {
                kp: self.kp,
                kv: self.kv,
                kr: self.kr,
                kw: self.kw,
            },
            max_tilt_rad: self.max_tilt_rad,
        }
    }

    fn position_loop(&self) -> PositionLoopParams {
        PositionLoopParams {
            mass_kg: self.mass_kg,
            kp: self.kp,
            kv: self.kv,
            max_tilt_rad: self.max_tilt_rad,
        }
    }
}

/// The selected controller.
#[derive(Clone, Copy, Debug)]
pub enum Controller {
    /// Geometric SE(3) (seed eq. 49-59).
    Geometric(GeometricController),
    /// Hierarchical RPY (seed eq. 14, 16, 18).
    Hierarchical(HierarchicalController),
    /// Passivity-based RPY (seed eq. 15, 16, 18).
    Passivity(PassivityController),
}

impl Controller {
    /// The controller of `kind` with the common parameters `p` (see [`ControllerParams`]).
    /// Out of line (cold: configuration and OCT_CTRL changes; two callers).
    #[inline(never)]
    pub fn new(kind: ControllerKind, p: &ControllerParams) -> Self {
        match kind {
            ControllerKind::Geometric => {
                Controller::Geometric(GeometricController::new(p.geometric()))
            }
            ControllerKind::Hierarchical => {
                let inertia_diag = p.inertia_frd_kgm2.diagonal();
                Controller::Hierarchical(HierarchicalController::new(HierarchicalParams {
                    position: p.position_loop(),
                    inertia_frd_kgm2: p.inertia_frd_kgm2,
                    gains: HierarchicalGains::from_torque_gains(&p.kr, &p.kw, &inertia_diag),
                }))
            }
            ControllerKind::Passivity => {
                Controller::Passivity(PassivityController::new(PassivityParams {
                    position: p.position_loop(),
                    inertia_frd_kgm2: p.inertia_frd_kgm2,
                    gains: PassivityGains {
                        ko: p.kr,
                        d_o: p.kw,
                        nu: PassivityGains::DEFAULT_NU,
                    },
                }))
            }
        }
    }

    /// Which kind this is.
    pub fn kind(&self) -> ControllerKind {
        match self {
            Controller::Geometric(_) => ControllerKind::Geometric,
            Controller::Hierarchical(_) => ControllerKind::Hierarchical,
            Controller::Passivity(_) => ControllerKind::Passivity,
        }
    }
}

/// The estimator of a [`ControlStack`] (seed Ex. 4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorConfig {
    /// Order r, 1..=N (the stack's capacity, [`MAX_ORDER`] by default).
    pub order: usize,
    /// All r poles at -`pole_rad_s`, rad/s, > 0.
    pub pole_rad_s: Real,
    /// Feed the estimate back into the controller (see the module documentation).
    pub compensate: bool,
}

/// One controller step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlOutput {
    /// Commanded wrench: u_T (N) and tau_b (N m, FRD).
    pub wrench: Wrench,
    /// e_p = p - p_d, world NED, m.
    pub pos_err_ned_m: Vec3,
    /// e_v, world NED, m/s.
    pub vel_err_ned_m_s: Vec3,
    /// e_R (seed eq. 57) against the controller's desired attitude, dimensionless.
    pub att_err: Vec3,
    /// e_w (seed eq. 58), FRD, rad/s.
    pub rate_err_frd_rad_s: Vec3,
    /// The estimate at this step (`None` without estimator).
    pub estimate: Option<WrenchEstimate>,
    /// Desired attitude R_d (FRD -> NED, seed eq. 53-55) and desired body rate w_d (FRD, rad/s)
    /// of the geometric controller, for the logs; `None` for the RPY controllers.
    pub attitude_desired: Option<(Mat3, Vec3)>,
}

/// Why a controller step failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlError {
    /// The RPY model cannot be evaluated (the singularity theta = +-pi/2, or non-finite input).
    pub rpy: RpyError,
}

impl core::fmt::Display for ControlError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "the RPY controller stopped: {}", self.rpy)
    }
}

/// Controller plus optional estimator (see the module documentation).
#[derive(Clone, Debug)]
pub struct ControlStack<const N: usize = MAX_ORDER> {
    /// The controller.
    pub controller: Controller,
    params: ControllerParams,
    estimator: Option<MomentumEstimator<N>>,
    compensate: bool,
    /// Share of the estimate fed back, 0..=1 (1 or 0 with `compensate`; the flight vehicle ramps
    /// it, see [`Self::set_compensation_scale`]).
    comp_scale: Real,
    produced: Wrench,
    estimate: WrenchEstimate,
    /// The last body-frame torque estimate that could be formed (for the geometric controller).
    torque_body_frd_nm: Vec3,
    /// The last estimator sample (`None` if none could be formed): its eta and their sines
    /// and cosines.
    eta_now: Option<MomentumMeasurement>,
}

/// The controller parameters of an unconfigured stack: 1 kg, unit inertia, zero gains, no tilt
/// limit (a placeholder until the vehicle is configured; it commands nothing).
const UNCONFIGURED_PARAMS: ControllerParams = ControllerParams {
    mass_kg: 1.0,
    inertia_frd_kgm2: crate::MAT3_IDENTITY,
    kp: crate::const_zeros(),
    kv: crate::const_zeros(),
    kr: crate::const_zeros(),
    kw: crate::const_zeros(),
    max_tilt_rad: None,
};

impl<const N: usize> ControlStack<N> {
    /// A geometric controller on [`UNCONFIGURED_PARAMS`], no estimator: the control stack of
    /// `Vehicle::empty` (a `const`, so a `static` vehicle needs no run-time construction).
    pub const UNCONFIGURED: Self = Self {
        controller: Controller::Geometric(GeometricController::inner_loop(GeometricParams {
            mass_kg: UNCONFIGURED_PARAMS.mass_kg,
            inertia_frd_kgm2: UNCONFIGURED_PARAMS.inertia_frd_kgm2,
            gains: GeometricGains {
                kp: UNCONFIGURED_PARAMS.kp,
                kv: UNCONFIGURED_PARAMS.kv,
                kr: UNCONFIGURED_PARAMS.kr,
                kw: UNCONFIGURED_PARAMS.kw,
            },
            max_tilt_rad: None,
        })),
        params: UNCONFIGURED_PARAMS,
        estimator: None,
        compensate: false,
        comp_scale: 0.0,
        produced: Wrench::ZERO,
        estimate: WrenchEstimate::ZERO,
        torque_body_frd_nm: crate::const_zeros(),
        eta_now: None,
    };

    /// The controller of `kind` with `params`, and the estimator when `estimator` is `Some`
    /// (running at the controller period `dt_s`, s, > 0, on the same nominal model).
    pub fn new(
        kind: ControllerKind,
        params: ControllerParams,
        estimator: Option<EstimatorConfig>,
        dt_s: Real,
    ) -> Result<Self, EstimatorError> {
        let (estimator, compensate) = match estimator {
            Some(e) => (
                Some(MomentumEstimator::new(EstimatorParams {
                    mass_kg: params.mass_kg,
                    inertia_frd_kgm2: params.inertia_frd_kgm2,
                    order: e.order,
                    pole_rad_s: e.pole_rad_s,
                    dt_s,
                })?),
                e.compensate,
            ),
            None => (None, false),
        };
        Ok(Self {
            controller: Controller::new(kind, &params),
            params,
            estimator,
            compensate,
            comp_scale: if compensate { 1.0 } else { 0.0 },
            produced: Wrench::default(),
            estimate: WrenchEstimate::default(),
            torque_body_frd_nm: Vec3::zeros(),
            eta_now: None,
        })
    }

    /// The controller alone (no estimator), as `firmware::vehicle::Vehicle` flies.
    pub fn without_estimator(kind: ControllerKind, params: ControllerParams) -> Self {
        Self {
            controller: Controller::new(kind, &params),
            params,
            estimator: None,
            compensate: false,
            comp_scale: 0.0,
            produced: Wrench::default(),
            estimate: WrenchEstimate::default(),
            torque_body_frd_nm: Vec3::zeros(),
            eta_now: None,
        }
    }

    /// The common controller parameters.
    pub fn params(&self) -> &ControllerParams {
        &self.params
    }

    /// New gains or model, same controller kind; takes effect at the next step.
    pub fn set_params(&mut self, params: ControllerParams) {
        self.controller = Controller::new(self.controller.kind(), &params);
        self.params = params;
    }

    /// Is there an estimator?
    pub fn has_estimator(&self) -> bool {
        self.estimator.is_some()
    }

    /// The last estimate (zero before the first step or without estimator).
    pub fn estimate(&self) -> WrenchEstimate {
        self.estimate
    }

    /// Mass implied by the last estimate, kg (seed eq. 39-41); `None` without estimator.
    pub fn estimated_mass_kg(&self) -> Option<Real> {
        self.has_estimator()
            .then(|| self.estimate.mass_kg(self.params.mass_kg))
    }

    /// The wrench the rotors produced over the period that follows the last [`Self::step`].
    pub fn set_produced(&mut self, produced: Wrench) {
        self.produced = produced;
    }

    /// Estimator update on the measured `state` (using the produced wrench of the previous
    /// period), then the controller, compensating the estimate when asked to: [`Self::observe`]
    /// then [`Self::control`].
    pub fn step(
        &mut self,
        state: &VehicleState,
        reference: &FlatOutput,
    ) -> Result<ControlOutput, ControlError> {
        self.observe(state);
        self.control(state, reference)
    }

    /// The estimator part of [`Self::step`] alone: one estimator sample on `state` with the
    /// produced wrench of the previous period (no-op without estimator). The flight vehicle calls
    /// it every tick, whatever the mode.
    pub fn observe(&mut self, state: &VehicleState) {
        self.eta_now = None;
        if let Some(est) = self.estimator.as_mut() {
            match MomentumMeasurement::from_state(state) {
                Ok(meas) => {
                    if let Ok(w) = est.update(&meas, &self.produced) {
                        self.estimate = w;
                    }
                    self.eta_now = Some(meas);
                }
                Err(_) => est.hold(),
            }
        }
    }

    /// The controller part of [`Self::step`] (no estimator sample): the wrench for `reference`,
    /// with the last estimate compensated (scaled by [`Self::compensation_scale`]).
    pub fn control(
        &mut self,
        state: &VehicleState,
        reference: &FlatOutput,
    ) -> Result<ControlOutput, ControlError> {
        let k = self.comp_scale;
        let (force, torque_rpy) = if k > 0.0 {
            (
                self.estimate.force_ned_n * k,
                self.estimate.torque_rpy_nm * k,
            )
        } else {
            (Vec3::zeros(), Vec3::zeros())
        };
        let estimate = self.has_estimator().then_some(self.estimate);
        let torque_body = match self.controller {
            Controller::Geometric(_) => self.body_torque_compensation(k),
            _ => Vec3::zeros(),
        };
        match &self.controller {
            Controller::Geometric(c) => {
                let o = c.update(state, reference, &force, &torque_body);
                Ok(geometric_output(&o, estimate))
            }
            Controller::Hierarchical(c) => c
                .update(state, reference, &force, &torque_rpy)
                .map(|o| rpy_output(&o, estimate))
                .map_err(|rpy| ControlError { rpy }),
            Controller::Passivity(c) => c
                .update(state, reference, &force, &torque_rpy)
                .map(|o| rpy_output(&o, estimate))
                .map_err(|rpy| ControlError { rpy }),
        }
    }

    /// [`Self::control`], but where an RPY controller cannot be evaluated (its singularity at
    /// pitch = +-90 deg, seed eq. 13) the geometric controller with the same gains flies that
    /// step (it has no singularity); `true` in the second field when it did.
    pub fn control_or_geometric(
        &mut self,
        state: &VehicleState,
        reference: &FlatOutput,
    ) -> (ControlOutput, bool) {
        match self.control(state, reference) {
            Ok(o) => (o, false),
            Err(_) => {
                let k = self.comp_scale;
                let force = self.estimate.force_ned_n * k;
                let torque_body = self.body_torque_compensation(k);
                let estimate = self.has_estimator().then_some(self.estimate);
                let o = GeometricController::new(self.params.geometric()).update(
                    state,
                    reference,
                    &force,
                    &torque_body,
                );
                (geometric_output(&o, estimate), true)
            }
        }
    }

    /// `k Q^-T tau_e_hat` at this sample's attitude (the last one that could be formed at the RPY
    /// singularity), N m FRD.
    fn body_torque_compensation(&mut self, k: Real) -> Vec3 {
        if k <= 0.0 {
            return Vec3::zeros();
        }
        if let Some(meas) = self.eta_now.as_ref() {
            if let Ok(t) = self.estimate.torque_frd_nm_at(meas) {
                self.torque_body_frd_nm = t;
            }
        }
        self.torque_body_frd_nm * k
    }

    /// Attitude-setpoint modes (manual STABILIZED, offboard attitude): the geometric inner loop,
    /// seed eq. (57)-(59), with the stack's K_R, K_w whichever controller flies position modes.
    /// `rot_d` maps FRD to NED; `w_d` is the desired rate in the desired body frame, rad/s.
    /// Returns (tau_b N m FRD, e_R).
    pub fn attitude_torque(&self, state: &VehicleState, rot_d: &Mat3, w_d: &Vec3) -> (Vec3, Vec3) {
        let (tau, e_r, _) = GeometricController::inner_loop(self.params.geometric())
            .attitude_control(state, rot_d, w_d, &Vec3::zeros(), &Vec3::zeros());
        (tau, e_r)
    }

    /// Rate-setpoint mode (offboard rates): tau = -K_w (w - w_sp) + w x I w, N m FRD, for the
    /// body rate setpoint `rate_sp_frd_rad_s` (FRD, rad/s).
    pub fn rate_torque(&self, state: &VehicleState, rate_sp_frd_rad_s: &Vec3) -> Vec3 {
        let kw = self.params.kw;
        let inertia = self.params.inertia_frd_kgm2;
        let w = state.rate_frd_rad_s;
        -kw.component_mul(&(w - rate_sp_frd_rad_s)) + w.cross(&(inertia * w))
    }
}

fn geometric_output(o: &GeometricOutput, estimate: Option<WrenchEstimate>) -> ControlOutput {
    ControlOutput {
        wrench: o.wrench,
        pos_err_ned_m: o.pos_err_ned_m,
        vel_err_ned_m_s: o.vel_err_ned_m_s,
        att_err: o.att_err,
        rate_err_frd_rad_s: o.rate_err_frd_rad_s,
        estimate,
        attitude_desired: Some((o.rot_desired, o.rate_desired_rad_s)),
    }
}

fn rpy_output(o: &RpyOutput, estimate: Option<WrenchEstimate>) -> ControlOutput {
    ControlOutput {
        wrench: o.wrench,
        pos_err_ned_m: o.pos_err_ned_m,
        vel_err_ned_m_s: o.vel_err_ned_m_s,
        att_err: o.att_err,
        rate_err_frd_rad_s: o.rate_err_frd_rad_s,
        estimate,
        attitude_desired: None,
    }
}

mod reconfigure;

#[cfg(test)]
mod tests;
