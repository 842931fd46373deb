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
                (ComplexField::asin(MIN_COS_PITCH as Real) as Real).to_degrees(),
                MIN_COS_PITCH
            ),
            RpyError::NonFinite => write!(f, "RPY input is not finite"),
        }
    }
}

fn finite3(v: &Vec3) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// `Ok` when eta is finite and away from the singularity (|cos theta| >= [`MIN_COS_PITCH`]).
pub fn check(eta_rad: &Vec3) -> Result<(), RpyError> {
    if !finite3(eta_rad) {
        return Err(RpyError::NonFinite);
    }
    check_cos_pitch(ComplexField::cos(eta_rad.y), eta_rad.y)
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
    if !finite3(w_frd_rad_s) {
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
    if !finite3(tau_eta_nm) {
        return Err(RpyError::NonFinite);
    }
    Ok(q_inverse(eta_rad)?.transpose() * tau_eta_nm)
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
        if !finite3(&state.rate_frd_rad_s) {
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

    /// R(eta(t)) differentiated numerically gives R S(Q eta_dot): Q really maps eta_dot to w_b.
    #[test]
    #[cfg_attr(
        octolink_f32,
        ignore = "f64 figures (1e-7..1e-14, finite differences); the f32 core: docs/scalar.md"
    )]
    fn q_maps_angle_rates_to_body_rates() {
        let eta = Vec3::new(0.3, -0.5, 1.2);
        let eta_dot = Vec3::new(0.7, -0.2, 0.4);
        let h = 1e-6;
        let r = |e: Vec3| rot_from_euler_zyx(e.x, e.y, e.z);
        let rdot = (r(eta + eta_dot * h) - r(eta - eta_dot * h)) / (2.0 * h);
        let w_fd = crate::so3::vee(&(r(eta).transpose() * rdot));
        let w = q_matrix(&eta) * eta_dot;
        assert!((w - w_fd).norm() < 1e-8, "{w} vs {w_fd}");
        let back = eta_dot_from_body_rate(&eta, &w).unwrap();
        assert!((back - eta_dot).norm() < 1e-12);
        // Q_dot is the derivative of Q.
        let qd_fd = (q_matrix(&(eta + eta_dot * h)) - q_matrix(&(eta - eta_dot * h))) / (2.0 * h);
        assert!((q_dot_matrix(&eta, &eta_dot) - qd_fd).norm() < 1e-8);
    }

    /// M_dot = C + C^T (so M_dot - 2C is skew), and M eta_ddot + C eta_dot = Q^T tau reproduces
    /// Euler's equations I w_dot + w x I w = tau.
    #[test]
    #[cfg_attr(
        octolink_f32,
        ignore = "f64 figures (1e-7..1e-14, finite differences); the f32 core: docs/scalar.md"
    )]
    fn coriolis_is_consistent_with_euler_equations() {
        let j = inertia();
        let eta = Vec3::new(-0.4, 0.6, 2.0);
        let eta_dot = Vec3::new(0.3, 0.9, -0.5);
        let h = 1e-6;
        let m_dot = (inertia_matrix(&(eta + eta_dot * h), &j)
            - inertia_matrix(&(eta - eta_dot * h), &j))
            / (2.0 * h);
        let c = coriolis_matrix(&eta, &eta_dot, &j);
        assert!((m_dot - c - c.transpose()).norm() < 1e-7);
        let s = m_dot - c * 2.0;
        assert!((s + s.transpose()).norm() < 1e-7);
        // Euler: pick eta_ddot, get w_dot = Q eta_ddot + Q_dot eta_dot, tau = I w_dot + w x I w.
        let eta_ddot = Vec3::new(1.0, -2.0, 0.5);
        let q = q_matrix(&eta);
        let w = q * eta_dot;
        let w_dot = q * eta_ddot + q_dot_matrix(&eta, &eta_dot) * eta_dot;
        let tau = j * w_dot + w.cross(&(j * w));
        let lhs = inertia_matrix(&eta, &j) * eta_ddot + c * eta_dot;
        assert!((lhs - q.transpose() * tau).norm() < 1e-12);
    }

    #[test]
    #[cfg_attr(
        octolink_f32,
        ignore = "f64 figures (1e-7..1e-14, finite differences); the f32 core: docs/scalar.md"
    )]
    fn generalized_and_body_torques_are_inverse() {
        let eta = Vec3::new(0.2, -0.3, 0.1);
        let tau_b = Vec3::new(0.1, -0.2, 0.3);
        let g = generalized_from_body_torque(&eta, &tau_b);
        let back = body_torque_from_generalized(&eta, &g).unwrap();
        assert!((back - tau_b).norm() < 1e-14);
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
