//! The RPY dynamic model of a multirotor (seed Ex. 2, eq. 13 and 17): ZYX roll-pitch-yaw angles
//! eta = [phi, theta, psi] (rad), R_b = Rz(psi) Ry(theta) Rx(phi) (FRD body -> NED world, the same
//! convention as [`crate::so3::euler_zyx`]), and the matrices of
//!
//! ```text
//!   M(eta) eta_ddot = -C(eta, eta_dot) eta_dot + Q(eta)^T tau_b + tau_e        (seed eq. 17)
//! ```
//!
//! - `Q(eta)` maps the angle rates to the body angular velocity, `w_b = Q(eta) eta_dot`
//!   (w_b in FRD, rad/s). `det Q = cos(theta)`: the representation is singular at
//!   theta = +-pi/2 (gimbal lock), which is where an RPY controller or estimator cannot work.
//! - `M(eta) = Q^T I_b Q` (kg m^2), symmetric, positive definite away from the singularity.
//! - `C(eta, eta_dot)` (kg m^2/s), the Coriolis/centrifugal matrix. Of the many C with the same
//!   product `C eta_dot`, this module uses the one for which `M_dot = C + C^T` (so
//!   `M_dot - 2C` is skew-symmetric): `C = Q^T I_b Q_dot - Q^T S(I_b Q eta_dot) Q`.
//!   The momentum-based estimator (seed eq. 35) relies on that property: with it,
//!   `d/dt (M eta_dot) = C^T eta_dot + Q^T tau_b + tau_e`. The form usually quoted in lecture
//!   notes, `Q^T S(Q eta_dot) I_b Q + Q^T I_b Q_dot`, gives the same `C eta_dot` but not the skew
//!   property; with it the estimator would report the gyroscopic torque `-Q^T (w x I_b w)` as
//!   external (zero at hover, not during manoeuvres).
//! - `tau_e` here is a *generalized* torque (N m, conjugate to eta): a body torque tau_b acts as
//!   `Q^T tau_b`, and a generalized torque maps back with `Q^-T`.
//!
//! Everything that needs `Q^-1` returns [`RpyError::Singular`] when |cos(theta)| is below
//! [`MIN_COS_PITCH`] and [`RpyError::NonFinite`] on NaN or infinite input, so that no NaN or
//! infinity ever reaches a controller. `Q`, `Q_dot`, `M` and `C` themselves need no inverse and
//! are finite for finite input.

pub use crate::control::eta_trig::EtaTrig;
use crate::state::VehicleState;
use crate::{Mat3, Real, Vec3};
use nalgebra::ComplexField;

/// Smallest |cos(theta)| accepted where `Q^-1` is needed (|theta| <= 89.43 deg). Below it the
/// angle rates of a bounded body rate grow like 1/cos(theta) and the RPY model is not used.
pub const MIN_COS_PITCH: Real = 1e-2;

/// Why an RPY quantity cannot be computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RpyError {
    /// |cos(pitch)| < [`MIN_COS_PITCH`]: theta is (within 0.6 deg of) +-pi/2, `Q` is singular.
    Singular {
        /// The pitch angle theta, rad.
        pitch_rad: Real,
    },
    /// An input was NaN or infinite.
    NonFinite,
}

impl core::fmt::Display for RpyError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RpyError::Singular { pitch_rad } => write!(
                f,
                "RPY singularity: pitch {:.3} rad is within {:.2} deg of +-90 deg (cos < {})",
                pitch_rad,
                (crate::fastmath::asin(MIN_COS_PITCH as Real) as Real).to_degrees(),
                MIN_COS_PITCH
            ),
            RpyError::NonFinite => write!(f, "RPY input is not finite"),
        }
    }
}

/// `Ok` when eta is finite and away from the singularity (|cos theta| >= [`MIN_COS_PITCH`]).
pub fn check(eta_rad: &Vec3) -> Result<(), RpyError> {
    if !crate::vec3_finite(eta_rad) {
        return Err(RpyError::NonFinite);
    }
    check_cos_pitch(crate::fastmath::cos(eta_rad.y), eta_rad.y)
}

/// [`check`] for a pitch whose cosine is known: [`RpyError::Singular`] when
/// |cos theta| < [`MIN_COS_PITCH`].
fn check_cos_pitch(cos_pitch: Real, pitch_rad: Real) -> Result<(), RpyError> {
    if ComplexField::abs(cos_pitch) < MIN_COS_PITCH {
        return Err(RpyError::Singular { pitch_rad });
    }
    Ok(())
}

/// Q(eta): body angular velocity (FRD, rad/s) of the angle rates, `w_b = Q eta_dot`.
///
/// ```text
///       [ 1      0         -s(theta)        ]
///   Q = [ 0    c(phi)   c(theta) s(phi)     ]
///       [ 0   -s(phi)   c(theta) c(phi)     ]
/// ```
pub fn q_matrix(eta_rad: &Vec3) -> Mat3 {
    EtaTrig::of_angles(eta_rad).q()
}

/// dQ/dt along `eta_dot` (rad/s), 1/s.
pub fn q_dot_matrix(eta_rad: &Vec3, eta_dot_rad_s: &Vec3) -> Mat3 {
    EtaTrig::of_angles(eta_rad).q_dot(eta_dot_rad_s)
}

/// Q(eta)^-1: angle rates of a body angular velocity, `eta_dot = Q^-1 w_b`.
/// [`RpyError::Singular`] at the singularity.
pub fn q_inverse(eta_rad: &Vec3) -> Result<Mat3, RpyError> {
    check(eta_rad)?;
    Ok(EtaTrig::of_angles(eta_rad).q_inverse_unchecked())
}

/// [`q_inverse`] from the sines and cosines of eta (the pitch of the error, atan2(sin, cos), is
/// formed only at the singularity).
pub fn q_inverse_trig(trig: &EtaTrig) -> Result<Mat3, RpyError> {
    if !trig.is_finite() {
        return Err(RpyError::NonFinite);
    }
    if ComplexField::abs(trig.cos_pitch) < MIN_COS_PITCH {
        return Err(RpyError::Singular {
            pitch_rad: trig.pitch_rad(),
        });
    }
    Ok(trig.q_inverse_unchecked())
}

/// Angle rates eta_dot (rad/s) of the body angular velocity `w_frd_rad_s` at attitude eta.
pub fn eta_dot_from_body_rate(eta_rad: &Vec3, w_frd_rad_s: &Vec3) -> Result<Vec3, RpyError> {
    if !crate::vec3_finite(w_frd_rad_s) {
        return Err(RpyError::NonFinite);
    }
    Ok(q_inverse(eta_rad)? * w_frd_rad_s)
}

/// M(eta) = Q^T I_b Q, kg m^2 (seed eq. 13). `inertia_frd_kgm2` is I_b about the centre of mass
/// in body FRD axes.
pub fn inertia_matrix(eta_rad: &Vec3, inertia_frd_kgm2: &Mat3) -> Mat3 {
    EtaTrig::of_angles(eta_rad).inertia_matrix(inertia_frd_kgm2)
}

/// C(eta, eta_dot) = Q^T I_b Q_dot - Q^T S(I_b Q eta_dot) Q, kg m^2/s; satisfies
/// `M_dot = C + C^T` and `C eta_dot = Q^T (I_b Q_dot eta_dot + w x I_b w)` with `w = Q eta_dot`.
pub fn coriolis_matrix(eta_rad: &Vec3, eta_dot_rad_s: &Vec3, inertia_frd_kgm2: &Mat3) -> Mat3 {
    EtaTrig::of_angles(eta_rad).coriolis_matrix(eta_dot_rad_s, inertia_frd_kgm2)
}

/// A generalized torque (N m, conjugate to eta) as the body torque (N m, FRD) that does the same
/// work: `tau_b = Q^-T tau_eta`. [`RpyError::Singular`] at the singularity.
pub fn body_torque_from_generalized(eta_rad: &Vec3, tau_eta_nm: &Vec3) -> Result<Vec3, RpyError> {
    if !crate::vec3_finite(tau_eta_nm) {
        return Err(RpyError::NonFinite);
    }
    Ok(q_inverse(eta_rad)?.transpose() * tau_eta_nm)
}

/// [`body_torque_from_generalized`] from the sines and cosines of eta (those of an
/// [`RpyState`], no trigonometry); the errors of [`q_inverse_trig`].
pub fn body_torque_from_generalized_trig(
    trig: &EtaTrig,
    tau_eta_nm: &Vec3,
) -> Result<Vec3, RpyError> {
    if !crate::vec3_finite(tau_eta_nm) {
        return Err(RpyError::NonFinite);
    }
    Ok(q_inverse_trig(trig)?.tr_mul(tau_eta_nm))
}

/// A body torque (N m, FRD) as the generalized torque `Q^T tau_b` (N m, conjugate to eta).
pub fn generalized_from_body_torque(eta_rad: &Vec3, tau_frd_nm: &Vec3) -> Vec3 {
    q_matrix(eta_rad).transpose() * tau_frd_nm
}

/// The attitude of a vehicle state in RPY coordinates: eta and eta_dot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RpyState {
    /// eta = [roll phi, pitch theta, yaw psi], rad (ZYX); theta in [-pi/2, pi/2].
    pub eta_rad: Vec3,
    /// eta_dot, rad/s.
    pub eta_dot_rad_s: Vec3,
    /// sin and cos of eta (from `R_b` itself, no trigonometry).
    pub trig: EtaTrig,
}

impl RpyState {
    /// eta = ZYX angles of `R_b`, eta_dot = Q^-1 w_b. [`RpyError::Singular`] at the singularity,
    /// [`RpyError::NonFinite`] on a non-finite attitude or rate.
    pub fn from_state(state: &VehicleState) -> Result<Self, RpyError> {
        if !state.rot_frd_to_ned.iter().all(|x| x.is_finite()) {
            return Err(RpyError::NonFinite);
        }
        let (trig, eta_dot) = Self::trig_and_rates(state)?;
        Ok(Self {
            eta_rad: trig.angles(&state.rot_frd_to_ned),
            eta_dot_rad_s: eta_dot,
            trig,
        })
    }

    /// The sines and cosines of eta and eta_dot (rad/s) of `state`, without the angles
    /// themselves (no atan2: what the momentum estimator needs); the errors of
    /// [`Self::from_state`].
    pub fn trig_and_rates(state: &VehicleState) -> Result<(EtaTrig, Vec3), RpyError> {
        if !state.rot_frd_to_ned.iter().all(|x| x.is_finite()) {
            return Err(RpyError::NonFinite);
        }
        let trig = EtaTrig::of_rotation(&state.rot_frd_to_ned);
        if !crate::vec3_finite(&state.rate_frd_rad_s) {
            return Err(RpyError::NonFinite);
        }
        Ok((trig, q_inverse_trig(&trig)? * state.rate_frd_rad_s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::so3::rot_from_euler_zyx;

    fn inertia() -> Mat3 {
        Mat3::new(1.2, 0.05, -0.02, 0.05, 1.3, 0.03, -0.02, 0.03, 2.4)
    }

    /// True in the f32 core (`Real::EPSILON` = 1.2e-7), false in the f64 one (2.2e-16).
    const F32: bool = Real::EPSILON > 1e-10;

    /// Step of the central differences below: 1e-6 in f64 (as before); in f32 the step that
    /// balances the rounding term `K_r eps / h` against the truncation term `K_t h^2` of the
    /// error bounds below (h = (K_r eps / (2 K_t))^(1/3) with K_r / K_t ~ 10: 2^-7 = 7.8e-3, a
    /// power of two so `h` itself and `2 h` are exact).
    const H: Real = if F32 { 1.0 / 128.0 } else { 1e-6 };

    /// Bound on a central difference `(f(x + h v) - f(x - h v)) / 2h` of a matrix function whose
    /// entries are rounded to `k_r eps` (absolute) and whose third derivative along `v` is at
    /// most `k_t` (Frobenius, over the 9 entries): `k_r eps / h + k_t h^2 / 6`, doubled.
    fn fd_bound(k_r: Real, k_t: Real) -> Real {
        2.0 * (k_r * Real::EPSILON / H + k_t * H * H / 6.0)
    }

    /// R(eta(t)) differentiated numerically gives R S(Q eta_dot): Q really maps eta_dot to w_b.
    ///
    /// f32 bounds ([`fd_bound`]): an entry of R is at most 2 products of 3 sines / cosines
    /// (each within 1 ulp) and a sum, about 11 eps; the difference of two over 2h is 11 eps / h
    /// an entry, 33 eps / h over the 9 (Frobenius); its third derivative along eta_dot is at
    /// most 2 (|eta_dot|_1)^3 = 4.4 an entry, 13.2 over the 9. Q: at most 2 factors, 3 eps an
    /// entry (9 eps / h) and 3 (|eta_dot|_1)^3 = 6.6. The inverse map: Q^-1 (cond ~2) of a rate
    /// rounded to ~7 eps: 14 eps |eta_dot|, below 32 eps.
    #[test]
    fn q_maps_angle_rates_to_body_rates() {
        let eta = Vec3::new(0.3, -0.5, 1.2);
        let eta_dot = Vec3::new(0.7, -0.2, 0.4);
        let h = H;
        let (tol_w, tol_back, tol_qd) = if F32 {
            (
                fd_bound(33.0, 13.2),
                32.0 * Real::EPSILON,
                fd_bound(9.0, 6.6),
            )
        } else {
            (1e-8, 1e-12, 1e-8)
        };
        let r = |e: Vec3| rot_from_euler_zyx(e.x, e.y, e.z);
        let rdot = (r(eta + eta_dot * h) - r(eta - eta_dot * h)) / (2.0 * h);
        let w_fd = crate::so3::vee(&(r(eta).transpose() * rdot));
        let w = q_matrix(&eta) * eta_dot;
        assert!((w - w_fd).norm() < tol_w, "{w} vs {w_fd}");
        let back = eta_dot_from_body_rate(&eta, &w).unwrap();
        let e = (back - eta_dot).norm();
        assert!(e < tol_back, "{e}");
        // Q_dot is the derivative of Q.
        let qd_fd = (q_matrix(&(eta + eta_dot * h)) - q_matrix(&(eta - eta_dot * h))) / (2.0 * h);
        let e = (q_dot_matrix(&eta, &eta_dot) - qd_fd).norm();
        assert!(e < tol_qd, "{e}");
    }

    /// M_dot = C + C^T (so M_dot - 2C is skew), and M eta_ddot + C eta_dot = Q^T tau reproduces
    /// Euler's equations I w_dot + w x I w = tau.
    ///
    /// f32 bounds: an entry of M = Q^T J Q is rounded to about 10 eps |J|_F = 27 eps (3 eps an
    /// entry of Q, two 3-term products); 27 eps / h an entry of the difference, 81 eps / h over
    /// the 9; entries are products of up to 4 sines / cosines times J, third derivative at most
    /// |J|_F (|eta_dot|_1)^3 = 2.9 * 4.9 an entry, 43 over the 9. Euler's identity has no
    /// difference: about 16 roundings of the terms, each below |lhs| + |Q^T tau|: 32 eps of that.
    #[test]
    fn coriolis_is_consistent_with_euler_equations() {
        let j = inertia();
        let eta = Vec3::new(-0.4, 0.6, 2.0);
        let eta_dot = Vec3::new(0.3, 0.9, -0.5);
        let h = H;
        let tol_fd = if F32 { fd_bound(81.0, 43.0) } else { 1e-7 };
        let m_dot = (inertia_matrix(&(eta + eta_dot * h), &j)
            - inertia_matrix(&(eta - eta_dot * h), &j))
            / (2.0 * h);
        let c = coriolis_matrix(&eta, &eta_dot, &j);
        let e = (m_dot - c - c.transpose()).norm();
        assert!(e < tol_fd, "{e}");
        let s = m_dot - c * 2.0;
        let e = (s + s.transpose()).norm();
        assert!(e < tol_fd, "{e}");
        // Euler: pick eta_ddot, get w_dot = Q eta_ddot + Q_dot eta_dot, tau = I w_dot + w x I w.
        let eta_ddot = Vec3::new(1.0, -2.0, 0.5);
        let q = q_matrix(&eta);
        let w = q * eta_dot;
        let w_dot = q * eta_ddot + q_dot_matrix(&eta, &eta_dot) * eta_dot;
        let tau = j * w_dot + w.cross(&(j * w));
        let lhs = inertia_matrix(&eta, &j) * eta_ddot + c * eta_dot;
        let rhs = q.transpose() * tau;
        let tol = if F32 {
            32.0 * Real::EPSILON * (lhs.norm() + rhs.norm())
        } else {
            1e-12
        };
        assert!((lhs - rhs).norm() < tol, "{lhs} vs {rhs}");
    }

    /// The matrix-free products of the RPY controllers are the matrices' products (H14o), and
    /// the Q^-T of a state's sines and cosines is the one of its angles.
    #[test]
    fn matrix_free_products_are_the_matrix_products() {
        let j = inertia();
        let eta = Vec3::new(-0.4, 0.6, 2.0);
        let eta_dot = Vec3::new(0.3, 0.9, -0.5);
        let v = Vec3::new(-1.1, 0.7, 2.3);
        let trig = EtaTrig::of_angles(&eta);
        let tol = if F32 { 64.0 * Real::EPSILON } else { 1e-13 };
        let c = coriolis_matrix(&eta, &eta_dot, &j) * v;
        let e = (trig.coriolis_times(&eta_dot, &j, &v) - c).norm();
        assert!(e < tol * c.norm(), "{e}");
        let m = inertia_matrix(&eta, &j) * v;
        let e = (trig.inertia_times(&j, &v) - m).norm();
        assert!(e < tol * m.norm(), "{e}");
        let b = body_torque_from_generalized(&eta, &v).unwrap();
        let e = (body_torque_from_generalized_trig(&trig, &v).unwrap() - b).norm();
        assert!(e < tol * b.norm(), "{e}");
        let singular =
            EtaTrig::of_angles(&Vec3::new(0.0, core::f64::consts::FRAC_PI_2 as Real, 0.0));
        assert!(matches!(
            body_torque_from_generalized_trig(&singular, &v),
            Err(RpyError::Singular { .. })
        ));
        assert_eq!(
            body_torque_from_generalized_trig(&trig, &Vec3::new(Real::NAN, 0.0, 0.0)),
            Err(RpyError::NonFinite)
        );
    }

    /// f32 bound: Q^T tau and Q^-T g (cond(Q) ~1.3 at these angles), about 11 roundings of
    /// values up to |tau_b| = 0.37: 5 eps, below 16 eps.
    #[test]
    fn generalized_and_body_torques_are_inverse() {
        let eta = Vec3::new(0.2, -0.3, 0.1);
        let tau_b = Vec3::new(0.1, -0.2, 0.3);
        let g = generalized_from_body_torque(&eta, &tau_b);
        let back = body_torque_from_generalized(&eta, &g).unwrap();
        let tol = if F32 { 16.0 * Real::EPSILON } else { 1e-14 };
        let e = (back - tau_b).norm();
        assert!(e < tol, "{e}");
    }

    /// At theta = +-pi/2 (and within MIN_COS_PITCH of it) everything that needs Q^-1 is an error,
    /// never a NaN or an infinity; Q, M and C stay finite.
    #[test]
    fn singularity_is_an_error_not_a_nan() {
        let half_pi = core::f64::consts::FRAC_PI_2 as Real;
        for pitch in [half_pi, -half_pi, half_pi - 1e-3, -half_pi + 5e-3] {
            let eta = Vec3::new(0.3, pitch, -0.2);
            assert!(matches!(q_inverse(&eta), Err(RpyError::Singular { .. })));
            assert!(eta_dot_from_body_rate(&eta, &Vec3::new(0.1, 0.2, 0.3)).is_err());
            assert!(body_torque_from_generalized(&eta, &Vec3::z()).is_err());
            let m = inertia_matrix(&eta, &inertia());
            let c = coriolis_matrix(&eta, &Vec3::new(1.0, 1.0, 1.0), &inertia());
            assert!(m.iter().chain(c.iter()).all(|x| x.is_finite()));
            // det M = det(I) cos^2(theta): singular, not invertible.
            assert!(m.determinant().abs() < 1e-3);
        }
        // A vehicle pitched to 90 deg: from_state refuses.
        let mut s = VehicleState::at_rest(Vec3::zeros());
        s.rot_frd_to_ned = rot_from_euler_zyx(0.0, half_pi, 0.0);
        s.rate_frd_rad_s = Vec3::new(0.0, 0.1, 0.0);
        assert!(matches!(
            RpyState::from_state(&s),
            Err(RpyError::Singular { .. })
        ));
        s.rot_frd_to_ned[(0, 0)] = Real::NAN;
        assert_eq!(RpyState::from_state(&s), Err(RpyError::NonFinite));
        assert_eq!(
            check(&Vec3::new(Real::NAN, 0.0, 0.0)),
            Err(RpyError::NonFinite)
        );
        // Just inside the accepted region the result is finite.
        let ok = Vec3::new(0.0, ComplexField::acos(1.1 * MIN_COS_PITCH), 0.0);
        assert!(q_inverse(&ok).unwrap().iter().all(|x| x.is_finite()));
    }
}
