//! Hierarchical controller on the RPY model (seed Ex. 2, eq. 13, 14, 16, 18; the hierarchical
//! scheme of the aerial-robotics chapter of Siciliano et al., "Springer Handbook of Robotics", and
//! of Ruggiero's FSR lectures), plus the position loop it shares with the passivity-based
//! controller ([`crate::control::passivity`]) and lives in [`crate::control::position_loop`]
//! (seed eq. 16, 18).
//!
//! NED world, FRD body, eta = [roll, pitch, yaw] ZYX ([`crate::control::rpy`]).
//!
//! # Inner loop, seed eq. 14
//! Feedback linearisation of `M eta_ddot = -C eta_dot + Q^T tau_b + tau_e`:
//!
//! ```text
//!   tau_tilde = eta_ddot_d - K_d (eta_dot - eta_dot_d) - K_o (eta - eta_d)          (rad/s^2)
//!   tau_b     = I_b Q tau_tilde + Q^-T C eta_dot - Q^-T tau_e_hat                   (N m, FRD)
//! ```
//!
//! so that `eta_ddot = tau_tilde` when the model is exact (`I_b Q = Q^-T M`). The error dynamics
//! `e_ddot + K_d e_dot + K_o e = 0` are linear (seed eq. 23: A_e Hurwitz for K_o, K_d > 0).
//!
//! Everything that needs `Q^-1` returns [`RpyError`] at the singularity theta = +-pi/2 instead of a
//! NaN.

use super::position_loop::{position_loop, PositionLoopOutput, PositionLoopParams, RpyReference};
use crate::control::eta_trig::EtaTrig;
use crate::control::rpy::{body_torque_from_generalized_trig, RpyError, RpyState};
use crate::so3::{attitude_error, wrap_pi};
use crate::state::{VehicleState, Wrench};
use crate::trajectory::FlatOutput;
use crate::{Mat3, Vec3};
use nalgebra::ComplexField;

/// Everything one step of an RPY controller computed (for logging and comparison with the
/// geometric controller: `att_err` and `rate_err_frd_rad_s` use the seed's eq. 57-58 with
/// R_d = R(eta_d)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RpyOutput {
    /// Commanded wrench: u_T (N, >= 0) and tau_b (N m, FRD).
    pub wrench: Wrench,
    /// Desired attitude R(eta_d), FRD -> NED.
    pub rot_desired: Mat3,
    /// Desired eta_d with derivatives.
    pub attitude_desired: RpyReference,
    /// e_eta = eta - eta_d (yaw wrapped into (-pi, pi]), rad.
    pub eta_err_rad: Vec3,
    /// eta_dot - eta_dot_d, rad/s.
    pub eta_dot_err_rad_s: Vec3,
    /// e_p = p - p_d, world NED, m.
    pub pos_err_ned_m: Vec3,
    /// e_v, world NED, m/s.
    pub vel_err_ned_m_s: Vec3,
    /// e_R = 1/2 vee(R_d^T R - R^T R_d) with R_d = R(eta_d) (seed eq. 57), dimensionless.
    pub att_err: Vec3,
    /// e_w = w - R^T R_d w_d (seed eq. 58), FRD, rad/s; w_d = Q(eta_d) eta_dot_d.
    pub rate_err_frd_rad_s: Vec3,
    /// w_d = Q(eta_d) eta_dot_d in the desired body frame, rad/s.
    pub rate_desired_rad_s: Vec3,
}

/// Attitude errors shared by both RPY controllers.
pub(crate) struct InnerErrors {
    pub rpy: RpyState,
    pub e: Vec3,
    pub e_dot: Vec3,
}

pub(crate) fn inner_errors(
    state: &VehicleState,
    desired: &RpyReference,
) -> Result<InnerErrors, RpyError> {
    let rpy = RpyState::from_state(state)?;
    let mut e = rpy.eta_rad - desired.eta_rad;
    e.z = wrap_pi(e.z);
    let e_dot = rpy.eta_dot_rad_s - desired.eta_dot_rad_s;
    Ok(InnerErrors { rpy, e, e_dot })
}

pub(crate) fn finish(
    state: &VehicleState,
    outer: &PositionLoopOutput,
    errors: &InnerErrors,
    torque_frd_nm: Vec3,
) -> Result<RpyOutput, RpyError> {
    if !(torque_frd_nm.iter().all(|x| x.is_finite()) && outer.thrust_n.is_finite()) {
        return Err(RpyError::NonFinite);
    }
    let d = &outer.attitude;
    // R(eta_d) and Q(eta_d) from one set of sines and cosines.
    let trig_d = EtaTrig::of_angles(&d.eta_rad);
    let rot_d = trig_d.rotation();
    let w_d = trig_d.q() * d.eta_dot_rad_s;
    let r = state.rot_frd_to_ned;
    Ok(RpyOutput {
        wrench: Wrench {
            thrust_n: outer.thrust_n,
            torque_frd_nm,
        },
        rot_desired: rot_d,
        attitude_desired: *d,
        eta_err_rad: errors.e,
        eta_dot_err_rad_s: errors.e_dot,
        pos_err_ned_m: outer.pos_err_ned_m,
        vel_err_ned_m_s: outer.vel_err_ned_m_s,
        att_err: attitude_error(&rot_d, &r),
        rate_err_frd_rad_s: state.rate_frd_rad_s - r.tr_mul(&(rot_d * w_d)),
        rate_desired_rad_s: w_d,
    })
}

/// Attitude gains of the hierarchical controller (acceleration level).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HierarchicalGains {
    /// K_o, 1/s^2 (rad/s^2 per rad), > 0, per RPY angle.
    pub ko: Vec3,
    /// K_d, 1/s, > 0, per RPY angle.
    pub kd: Vec3,
}

impl HierarchicalGains {
    /// From torque-level gains K_R (N m/rad) and K_w (N m s/rad), as the geometric controller
    /// takes them, divided by the principal inertias: near hover (Q = I) all controllers then have
    /// the same linearised attitude loop `I e_ddot + K_w e_dot + K_R e = 0`.
    pub fn from_torque_gains(kr: &Vec3, kw: &Vec3, inertia_diag_kgm2: &Vec3) -> Self {
        Self {
            ko: kr.component_div(inertia_diag_kgm2),
            kd: kw.component_div(inertia_diag_kgm2),
        }
    }
}

/// Nominal model and gains of the hierarchical controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HierarchicalParams {
    /// The position loop (mass, K_p, K_v, tilt limit).
    pub position: PositionLoopParams,
    /// Nominal inertia I_b, body FRD, kg m^2.
    pub inertia_frd_kgm2: Mat3,
    /// Attitude gains.
    pub gains: HierarchicalGains,
}

/// The hierarchical controller (stateless).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HierarchicalController {
    /// Nominal model and gains.
    pub params: HierarchicalParams,
}

impl HierarchicalController {
    /// A controller with the given model and gains.
    pub fn new(params: HierarchicalParams) -> Self {
        Self { params }
    }

    /// One step. `ext_force_ned_n` (N, NED) and `ext_torque_rpy_nm` (generalized torque conjugate
    /// to eta, N m, as [`crate::control::estimator::WrenchEstimate::torque_rpy_nm`]) are the estimates to
    /// compensate, zero without estimator feedback. An error at the RPY singularity (of the
    /// vehicle's attitude).
    pub fn update(
        &self,
        state: &VehicleState,
        reference: &FlatOutput,
        ext_force_ned_n: &Vec3,
        ext_torque_rpy_nm: &Vec3,
    ) -> Result<RpyOutput, RpyError> {
        let p = &self.params;
        let outer = position_loop(&p.position, state, reference, ext_force_ned_n);
        let err = inner_errors(state, &outer.attitude)?;
        let eta_dot = &err.rpy.eta_dot_rad_s;
        let tau_tilde = outer.attitude.eta_ddot_rad_s2
            - p.gains.kd.component_mul(&err.e_dot)
            - p.gains.ko.component_mul(&err.e);
        // C eta_dot, Q tau_tilde and Q^-T from the state's own sines and cosines (no matrix
        // products, no trigonometry).
        let trig = &err.rpy.trig;
        let c_eta_dot = trig.coriolis_times(eta_dot, &p.inertia_frd_kgm2, eta_dot);
        let tau = p.inertia_frd_kgm2 * (trig.q() * tau_tilde)
            + body_torque_from_generalized_trig(trig, &(c_eta_dot - ext_torque_rpy_nm))?;
        finish(state, &outer, &err, tau)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::position_loop::state_on_reference;
    use crate::control::rpy::{coriolis_matrix, q_matrix};
    use crate::so3::rot_from_euler_zyx;
    use crate::trajectory::{LineTrajectory, TimeLaw};
    use crate::{Real, GRAVITY_M_S2};

    fn params() -> HierarchicalParams {
        let inertia = Vec3::new(1.2416, 1.2416, 2.4832);
        HierarchicalParams {
            position: PositionLoopParams {
                mass_kg: 1.5,
                kp: Vec3::new(100.0, 100.0, 200.0),
                kv: Vec3::new(1.0, 1.0, 20.0),
                max_tilt_rad: None,
            },
            inertia_frd_kgm2: Mat3::from_diagonal(&inertia),
            gains: HierarchicalGains::from_torque_gains(
                &Vec3::new(100.0, 100.0, 100.0),
                &Vec3::new(10.0, 10.0, 10.0),
                &inertia,
            ),
        }
    }

    #[test]
    fn hover_gives_weight_and_no_torque() {
        let c = HierarchicalController::new(params());
        let s = VehicleState::at_rest(Vec3::new(0.0, 0.0, 1.0));
        let out = c
            .update(
                &s,
                &FlatOutput::hover(s.pos_ned_m, 0.0),
                &Vec3::zeros(),
                &Vec3::zeros(),
            )
            .unwrap();
        assert!((out.wrench.thrust_n - 1.5 * GRAVITY_M_S2).abs() < 1e-12);
        assert!(out.wrench.torque_frd_nm.norm() < 1e-12);
        // South of the setpoint: pitch nose down to go north (negative pitch torque).
        let s2 = VehicleState::at_rest(Vec3::new(-0.1, 0.0, 1.0));
        let out2 = c
            .update(
                &s2,
                &FlatOutput::hover(Vec3::new(0.0, 0.0, 1.0), 0.0),
                &Vec3::zeros(),
                &Vec3::zeros(),
            )
            .unwrap();
        assert!(out2.wrench.torque_frd_nm.y < 0.0);
        assert!(out2.attitude_desired.eta_rad.y < 0.0);
    }

    /// On a flat trajectory, a vehicle exactly on the reference with the reference attitude and
    /// rates gets exactly the feed-forward: the tracking errors stay zero (inverse dynamics).
    ///
    /// f32 bounds (f64: the old figures): eta from R and back (R entries ~11 eps, atan2 / asin
    /// within 1 ulp, 1 / cos(theta) ~1.1): ~16 eps, bound 32 eps; eta_dot through Q and Q^-1
    /// (3 + 4 roundings, cond(Q) ~2) with |eta_dot_d| = 0.81: ~12 eps, bound 32 eps; eta_ddot back
    /// through M^-1 (cond(M) <= cond(J) cond(Q)^2 ~8) of ~6 roundings of the terms, which scale
    /// as |eta_ddot_d| + |eta_dot_d|^2: 48 eps of that, bound 64 eps.
    #[test]
    fn on_reference_the_torque_is_the_inverse_dynamics() {
        let line = LineTrajectory {
            start_ned_m: Vec3::new(0.0, 0.0, 1.0),
            end_ned_m: Vec3::new(3.0, -2.0, 0.0),
            start_yaw_rad: 0.0,
            end_yaw_rad: 1.0,
            duration_s: 3.0,
            law: TimeLaw::Septic,
        };
        let c = HierarchicalController::new(params());
        let r = line.sample(1.2);
        // The ideal attitude from the open-loop outer loop at the reference.
        let (s, d) = state_on_reference(&c.params.position, &r);
        let out = c.update(&s, &r, &Vec3::zeros(), &Vec3::zeros()).unwrap();
        let f32 = Real::EPSILON > 1e-10;
        let (tol_eta, tol_eta_dot) = if f32 {
            (32.0 * Real::EPSILON, 32.0 * Real::EPSILON)
        } else {
            (1e-12, 1e-9)
        };
        assert!(out.eta_err_rad.norm() < tol_eta, "{}", out.eta_err_rad);
        assert!(
            out.eta_dot_err_rad_s.norm() < tol_eta_dot,
            "{}",
            out.eta_dot_err_rad_s
        );
        assert!(out.att_err.norm() < tol_eta, "{}", out.att_err);
        // The torque makes eta_ddot = eta_ddot_d through the RPY model.
        let j = c.params.inertia_frd_kgm2;
        let eta = d.eta_rad;
        let m = crate::control::rpy::inertia_matrix(&eta, &j);
        let cc = coriolis_matrix(&eta, &d.eta_dot_rad_s, &j);
        let eta_ddot = m.try_inverse().unwrap()
            * (q_matrix(&eta).transpose() * out.wrench.torque_frd_nm - cc * d.eta_dot_rad_s);
        let tol_eta_ddot = if f32 {
            let scale = d.eta_ddot_rad_s2.norm() + d.eta_dot_rad_s.norm_squared();
            64.0 * Real::EPSILON * scale
        } else {
            1e-9
        };
        let e = (eta_ddot - out.attitude_desired.eta_ddot_rad_s2).norm();
        assert!(e < tol_eta_ddot, "{e}");
    }

    #[test]
    fn singular_attitude_is_an_error() {
        let c = HierarchicalController::new(params());
        let mut s = VehicleState::at_rest(Vec3::new(0.0, 0.0, 1.0));
        s.rot_frd_to_ned = rot_from_euler_zyx(0.2, crate::so3::PI / 2.0, 0.0);
        s.rate_frd_rad_s = Vec3::new(0.0, 1.0, 0.0);
        let r = c.update(
            &s,
            &FlatOutput::hover(Vec3::new(0.0, 0.0, 1.0), 0.0),
            &Vec3::zeros(),
            &Vec3::zeros(),
        );
        assert!(matches!(r, Err(RpyError::Singular { .. })), "{r:?}");
    }
}
