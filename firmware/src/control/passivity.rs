//! Passivity-based controller on the RPY model (seed Ex. 2, eq. 15, 16, 18 and 25; the
//! passivity-based scheme of Ruggiero's FSR lectures, after the Slotine-Li robot controller).
//!
//! The position loop and the flat-output conversion to u_T and (phi_d, theta_d) are the ones of
//! the hierarchical controller ([`crate::control::position_loop::position_loop`], seed eq. 16, 18). The
//! attitude part does not cancel the dynamics; it shapes them with a reference velocity:
//!
//! ```text
//!   e_eta       = eta - eta_d                        (yaw wrapped into (-pi, pi])
//!   eta_dot_r   = eta_dot_d - nu e_eta,   eta_ddot_r = eta_ddot_d - nu e_eta_dot
//!   v_eta       = eta_dot - eta_dot_r = e_eta_dot + nu e_eta
//!   tau_b = Q^-T ( M eta_ddot_r + C eta_dot_r - tau_e_hat - D_o v_eta - K_o e_eta )     (eq. 15)
//! ```
//!
//! (M = M(eta), C = C(eta, eta_dot) of [`crate::control::rpy`]). The closed loop is
//! `M v_dot + (C + D_o) v + K_o e = tau_e - tau_e_hat` (seed eq. 25); with `M_dot - 2C` skew, a
//! Lyapunov function built on `1/2 v^T M v + 1/2 e^T K_o e` proves convergence (Lyapunov
//! theory rather than a Hurwitz matrix, since v is not the derivative of e). Near hover (M = I_b) the linearised
//! loop is `I_b e_ddot + (nu I_b + D_o) e_dot + (nu D_o + K_o) e = 0`.
//!
//! Everything that needs `Q^-1` returns [`RpyError`] at theta = +-pi/2.

use crate::control::hierarchical::{finish, inner_errors, RpyOutput};
use crate::control::position_loop::{position_loop, PositionLoopParams};
use crate::control::rpy::{body_torque_from_generalized_trig, RpyError};
use crate::state::VehicleState;
use crate::trajectory::FlatOutput;
use crate::{Mat3, Real, Vec3};

/// Attitude gains of the passivity-based controller (torque level, generalized coordinates).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PassivityGains {
    /// K_o, N m/rad, > 0, per RPY angle.
    pub ko: Vec3,
    /// D_o, N m s/rad, > 0, per RPY angle.
    pub d_o: Vec3,
    /// nu, 1/s, > 0: the weight of e_eta in the reference velocity.
    pub nu: Real,
}

impl PassivityGains {
    /// nu of the shipped scenarios, 1/s: with K_o = 100, D_o = 10 and I = 1.24 kg m^2 the
    /// linearised roll/pitch loop has a natural frequency of 9.4 rad/s and damping 0.48, close
    /// to the geometric controller's 9.0 rad/s and 0.45 with K_R = 100, K_w = 10.
    pub const DEFAULT_NU: Real = 1.0;
}

/// Nominal model and gains of the passivity-based controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PassivityParams {
    /// The position loop (mass, K_p, K_v, tilt limit).
    pub position: PositionLoopParams,
    /// Nominal inertia I_b, body FRD, kg m^2.
    pub inertia_frd_kgm2: Mat3,
    /// Attitude gains.
    pub gains: PassivityGains,
}

/// The passivity-based controller (stateless).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PassivityController {
    /// Nominal model and gains.
    pub params: PassivityParams,
}

impl PassivityController {
    /// A controller with the given model and gains.
    pub fn new(params: PassivityParams) -> Self {
        Self { params }
    }

    /// One step. `ext_force_ned_n` (N, NED) and `ext_torque_rpy_nm` (generalized torque conjugate
    /// to eta, N m: the estimator's tau_e_hat) are the estimates to compensate, zero without
    /// estimator feedback. An error at the RPY singularity.
    pub fn update(
        &self,
        state: &VehicleState,
        reference: &FlatOutput,
        ext_force_ned_n: &Vec3,
        ext_torque_rpy_nm: &Vec3,
    ) -> Result<RpyOutput, RpyError> {
        let p = &self.params;
        let g = &p.gains;
        let outer = position_loop(&p.position, state, reference, ext_force_ned_n);
        let err = inner_errors(state, &outer.attitude)?;
        let eta_dot = &err.rpy.eta_dot_rad_s;
        let d = &outer.attitude;
        let eta_dot_r = d.eta_dot_rad_s - err.e * g.nu;
        let eta_ddot_r = d.eta_ddot_rad_s2 - err.e_dot * g.nu;
        let v = eta_dot - eta_dot_r;
        // M eta_ddot_r, C eta_dot_r and Q^-T from the state's own sines and cosines (no matrix
        // products, no trigonometry).
        let trig = &err.rpy.trig;
        let inertia = &p.inertia_frd_kgm2;
        let tau_eta = trig.inertia_times(inertia, &eta_ddot_r)
            + trig.coriolis_times(eta_dot, inertia, &eta_dot_r)
            - ext_torque_rpy_nm
            - g.d_o.component_mul(&v)
            - g.ko.component_mul(&err.e);
        let tau = body_torque_from_generalized_trig(trig, &tau_eta)?;
        finish(state, &outer, &err, tau)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::position_loop::state_on_reference;
    use crate::control::rpy::{coriolis_matrix, inertia_matrix, q_matrix};
    use crate::so3::rot_from_euler_zyx;
    use crate::trajectory::{LineTrajectory, TimeLaw};
    use crate::GRAVITY_M_S2;

    fn params() -> PassivityParams {
        PassivityParams {
            position: PositionLoopParams {
                mass_kg: 1.5,
                kp: Vec3::new(100.0, 100.0, 200.0),
                kv: Vec3::new(1.0, 1.0, 20.0),
                max_tilt_rad: None,
            },
            inertia_frd_kgm2: Mat3::from_diagonal(&Vec3::new(1.2416, 1.2416, 2.4832)),
            gains: PassivityGains {
                ko: Vec3::new(100.0, 100.0, 100.0),
                d_o: Vec3::new(10.0, 10.0, 10.0),
                nu: PassivityGains::DEFAULT_NU,
            },
        }
    }

    #[test]
    fn hover_gives_weight_and_no_torque() {
        let c = PassivityController::new(params());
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
        // A yaw error to the right is corrected with a negative yaw torque.
        let mut s2 = s;
        s2.rot_frd_to_ned = rot_from_euler_zyx(0.0, 0.0, 0.3);
        let out2 = c
            .update(
                &s2,
                &FlatOutput::hover(s.pos_ned_m, 0.0),
                &Vec3::zeros(),
                &Vec3::zeros(),
            )
            .unwrap();
        assert!(out2.wrench.torque_frd_nm.z < 0.0);
        // The estimate of a generalized yaw torque is cancelled: tau_b gets -Q^-T tau_e_hat.
        let out3 = c
            .update(
                &s,
                &FlatOutput::hover(s.pos_ned_m, 0.0),
                &Vec3::zeros(),
                &Vec3::new(0.0, 0.0, 0.2),
            )
            .unwrap();
        assert!((out3.wrench.torque_frd_nm - Vec3::new(0.0, 0.0, -0.2)).norm() < 1e-12);
    }

    /// On the reference (errors zero) the passivity law is the inverse dynamics, like the
    /// hierarchical one: M eta_ddot_d + C eta_dot_d = Q^T tau_b.
    ///
    /// f32 bound (1e-9 in f64 as before): each side is ~12 (left) to ~20 (right: the law's M, C,
    /// Q^-T) roundings of terms no larger than the side, times cond(Q) ~1.5: ~30 eps of
    /// |lhs| + |rhs|, bound 32 eps of that.
    #[test]
    fn on_reference_the_torque_is_the_inverse_dynamics() {
        let line = LineTrajectory {
            start_ned_m: Vec3::new(0.0, 0.0, 1.0),
            end_ned_m: Vec3::new(-2.0, 3.0, 0.0),
            start_yaw_rad: 0.5,
            end_yaw_rad: -1.0,
            duration_s: 3.0,
            law: TimeLaw::Septic,
        };
        let c = PassivityController::new(params());
        let r = line.sample(1.7);
        let (s, d) = state_on_reference(&c.params.position, &r);
        let out = c.update(&s, &r, &Vec3::zeros(), &Vec3::zeros()).unwrap();
        let j = c.params.inertia_frd_kgm2;
        let lhs = inertia_matrix(&d.eta_rad, &j) * d.eta_ddot_rad_s2
            + coriolis_matrix(&d.eta_rad, &d.eta_dot_rad_s, &j) * d.eta_dot_rad_s;
        let rhs = q_matrix(&d.eta_rad).transpose() * out.wrench.torque_frd_nm;
        let tol = if Real::EPSILON > 1e-10 {
            32.0 * Real::EPSILON * (lhs.norm() + rhs.norm())
        } else {
            1e-9
        };
        assert!((lhs - rhs).norm() < tol, "{lhs} vs {rhs}");
    }

    #[test]
    fn singular_attitude_is_an_error() {
        let c = PassivityController::new(params());
        let mut s = VehicleState::at_rest(Vec3::zeros());
        s.rot_frd_to_ned = rot_from_euler_zyx(0.0, -core::f64::consts::FRAC_PI_2 as Real, 1.0);
        let r = c.update(
            &s,
            &FlatOutput::hover(Vec3::zeros(), 0.0),
            &Vec3::zeros(),
            &Vec3::zeros(),
        );
        assert!(matches!(r, Err(RpyError::Singular { .. })));
    }
}
