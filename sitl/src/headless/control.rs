//! The controller side of a headless run: whichever of the three controllers `controller.kind`
//! selects (geometric, hierarchical, passivity-based; seed Ex. 2 and 5) and the momentum-based
//! wrench estimator (seed Ex. 4), with the estimate fed back when `estimator.compensate` is set.
//!
//! Per controller period the runner calls [`ControlStack::step`] with the measured state and the
//! reference, allocates the wrench, and then tells the stack what the rotors really produced over
//! the period ([`ControlStack::set_produced`]): the estimator needs the produced u_T and tau_b
//! (after saturation), not the commanded ones.
//!
//! Compensation: the geometric controller subtracts `f_e_hat` (NED) from its force and
//! `Q^-T tau_e_hat` (the generalized torque as a body torque) from its torque; the RPY controllers
//! take `f_e_hat` in eq. 18 and `tau_e_hat` in generalized coordinates (eq. 14 via `Q^-T`, eq. 15).

use firmware::estimator::{
    EstimatorParams, MomentumEstimator, MomentumMeasurement, WrenchEstimate, MAX_ORDER,
};
use firmware::geometric::{GeometricController, GeometricGains, GeometricParams};
use firmware::hierarchical::{
    HierarchicalController, HierarchicalGains, HierarchicalParams, PositionLoopParams,
};
use firmware::passivity::{PassivityController, PassivityGains, PassivityParams};
use firmware::rpy::RpyError;
use firmware::state::{VehicleState, Wrench};
use firmware::trajectory::FlatOutput;
use firmware::{Mat3, Vec3};

use crate::headless::scenario::{ControllerKind, Scenario};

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
    /// From the scenario's `[vehicle]` (nominal model) and `[controller]` (kind and gains).
    ///
    /// All three take K_p, K_v for the position loop. K_R, K_w are the geometric attitude gains;
    /// the passivity-based controller uses them as K_o, D_o (N m/rad, N m s/rad) with
    /// nu = [`PassivityGains::DEFAULT_NU`]; the hierarchical one divides them by the principal
    /// inertias (rad/s^2 per rad, 1/s), so that near hover all three attitude loops are alike.
    pub fn from_scenario(sc: &Scenario) -> Self {
        let c = &sc.controller;
        let inertia_diag = Vec3::from(sc.vehicle.inertia_kgm2);
        let inertia = Mat3::from_diagonal(&inertia_diag);
        let (kp, kv, kr, kw) = (
            Vec3::from(c.kp),
            Vec3::from(c.kv),
            Vec3::from(c.kr),
            Vec3::from(c.kw),
        );
        let position = PositionLoopParams {
            mass_kg: sc.vehicle.mass_kg,
            kp,
            kv,
            max_tilt_rad: None,
        };
        match c.kind {
            ControllerKind::Geometric => {
                Controller::Geometric(GeometricController::new(GeometricParams {
                    mass_kg: sc.vehicle.mass_kg,
                    inertia_frd_kgm2: inertia,
                    gains: GeometricGains { kp, kv, kr, kw },
                    max_tilt_rad: None,
                }))
            }
            ControllerKind::Hierarchical => {
                Controller::Hierarchical(HierarchicalController::new(HierarchicalParams {
                    position,
                    inertia_frd_kgm2: inertia,
                    gains: HierarchicalGains::from_torque_gains(&kr, &kw, &inertia_diag),
                }))
            }
            ControllerKind::Passivity => {
                Controller::Passivity(PassivityController::new(PassivityParams {
                    position,
                    inertia_frd_kgm2: inertia,
                    gains: PassivityGains {
                        ko: kr,
                        d_o: kw,
                        nu: PassivityGains::DEFAULT_NU,
                    },
                }))
            }
        }
    }
}

/// One controller step, in the shape the runner records.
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
}

/// Why a controller step failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlError {
    /// The RPY model cannot be evaluated (the singularity theta = +-pi/2, or non-finite input).
    pub rpy: RpyError,
}

impl std::fmt::Display for ControlError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "the RPY controller stopped: {}", self.rpy)
    }
}

/// Controller plus optional estimator (see the module documentation).
#[derive(Clone, Debug)]
pub struct ControlStack {
    /// The controller.
    pub controller: Controller,
    estimator: Option<Box<MomentumEstimator<MAX_ORDER>>>,
    compensate: bool,
    produced: Wrench,
    estimate: WrenchEstimate,
    /// The last body-frame torque estimate that could be formed (for the geometric controller).
    torque_body_frd_nm: Vec3,
    nominal_mass_kg: f64,
}

impl ControlStack {
    /// From a validated scenario; the estimator runs when `estimator.enabled` or `compensate`.
    pub fn from_scenario(sc: &Scenario) -> Result<Self, String> {
        let e = &sc.estimator;
        let estimator = if e.active() {
            let params = EstimatorParams {
                mass_kg: sc.vehicle.mass_kg,
                inertia_frd_kgm2: Mat3::from_diagonal(&Vec3::from(sc.vehicle.inertia_kgm2)),
                order: e.order as usize,
                pole_rad_s: e.pole,
                dt_s: sc.controller_dt_s(),
            };
            Some(Box::new(
                MomentumEstimator::new(params).map_err(|err| format!("estimator: {err}"))?,
            ))
        } else {
            None
        };
        Ok(Self {
            controller: Controller::from_scenario(sc),
            estimator,
            compensate: e.compensate,
            produced: Wrench::default(),
            estimate: WrenchEstimate::default(),
            torque_body_frd_nm: Vec3::zeros(),
            nominal_mass_kg: sc.vehicle.mass_kg,
        })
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
    pub fn estimated_mass_kg(&self) -> Option<f64> {
        self.has_estimator()
            .then(|| self.estimate.mass_kg(self.nominal_mass_kg))
    }

    /// The wrench the rotors produced over the period that follows the last [`Self::step`].
    pub fn set_produced(&mut self, produced: Wrench) {
        self.produced = produced;
    }

    /// Estimator update on the measured `state` (using the produced wrench of the previous
    /// period), then the controller, compensating the estimate when asked to.
    pub fn step(
        &mut self,
        state: &VehicleState,
        reference: &FlatOutput,
    ) -> Result<ControlOutput, ControlError> {
        let mut eta_now = None;
        if let Some(est) = self.estimator.as_mut() {
            match MomentumMeasurement::from_state(state) {
                Ok(meas) => {
                    if let Ok(w) = est.update(&meas, &self.produced) {
                        self.estimate = w;
                    }
                    eta_now = Some(meas.eta_rad);
                }
                Err(_) => est.hold(),
            }
        }
        let (force, torque_rpy) = if self.compensate {
            (self.estimate.force_ned_n, self.estimate.torque_rpy_nm)
        } else {
            (Vec3::zeros(), Vec3::zeros())
        };
        let estimate = self.has_estimator().then_some(self.estimate);
        match &self.controller {
            Controller::Geometric(c) => {
                if self.compensate {
                    if let Some(eta) = eta_now {
                        if let Ok(t) = self.estimate.torque_frd_nm(&eta) {
                            self.torque_body_frd_nm = t;
                        }
                    }
                }
                let torque_body = if self.compensate {
                    self.torque_body_frd_nm
                } else {
                    Vec3::zeros()
                };
                let o = c.update(state, reference, &force, &torque_body);
                Ok(ControlOutput {
                    wrench: o.wrench,
                    pos_err_ned_m: o.pos_err_ned_m,
                    vel_err_ned_m_s: o.vel_err_ned_m_s,
                    att_err: o.att_err,
                    rate_err_frd_rad_s: o.rate_err_frd_rad_s,
                    estimate,
                })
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
}

fn rpy_output(
    o: &firmware::hierarchical::RpyOutput,
    estimate: Option<WrenchEstimate>,
) -> ControlOutput {
    ControlOutput {
        wrench: o.wrench,
        pos_err_ned_m: o.pos_err_ned_m,
        vel_err_ned_m_s: o.vel_err_ned_m_s,
        att_err: o.att_err,
        rate_err_frd_rad_s: o.rate_err_frd_rad_s,
        estimate,
    }
}

/// Settling band of `estimator_settling_time_s` in `summary.json`: 2 % of each component's final
/// value, at least 10 mN for forces and 1 mN m for torques.
pub const SETTLING_BAND: (f64, f64, f64) = (0.02, 0.01, 0.001);
