//! The outer (position) loop of the RPY controllers, seed eq. 16 and 18, shared by the
//! hierarchical ([`crate::control::hierarchical`]) and passivity-based
//! ([`crate::control::passivity`]) controllers: the desired acceleration, the thrust and the
//! desired roll and pitch with their exact time derivatives.
//!
//! NED world, FRD body, eta = [roll, pitch, yaw] ZYX ([`crate::control::rpy`]).
//!
//! # Outer loop, seed eq. 16 and 18
//! A PD+ law with the reference acceleration as feed-forward gives the desired acceleration
//!
//! ```text
//!   mu_d = p_ddot_d - (K_p e_p + K_v e_v) / m,        e_p = p - p_d, e_v = p_dot - p_dot_d (NED)
//! ```
//!
//! and eq. 18, `mu_d = -(1/m) u_T R_b(eta_d) e3 + g e3 + f_e_hat / m`, is solved for the thrust and
//! the desired roll and pitch (the flat-output relations): with the thrust acceleration
//! `a = g e3 - mu_d + f_e_hat / m` (so that `u_T R_b(eta_d) e3 = m a`; `a = g e3` in a level
//! hover) and `b = Rz(psi_d)^T a`,
//!
//! ```text
//!   u_T = m ||a||,   theta_d = atan2(b_x, b_z),   phi_d = atan2(-b_y, sqrt(b_x^2 + b_z^2)).
//! ```
//!
//! `eta_dot_d` and `eta_ddot_d` are the exact time derivatives of these relations along the
//! closed loop: `a_dot`, `a_ddot` use the reference's jerk and snap and the model-predicted
//! acceleration and jerk of the vehicle (as the geometric controller does for w_d), not finite
//! differences. The vertical thrust acceleration is kept >= 0.1 g (thrust never points down), and
//! an optional tilt limit bounds the angle of `a` from the vertical; when either limit is active
//! the derivatives are set to zero.
//!

use crate::fastmath::FastNorm;
use crate::state::VehicleState;
use crate::trajectory::FlatOutput;
use crate::{Real, Vec3, GRAVITY_M_S2};

/// Smallest vertical thrust acceleration the outer loop asks for, as a fraction of g.
pub const MIN_VERTICAL_THRUST_ACCEL_G: Real = 0.1;

/// The position loop shared by the RPY controllers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionLoopParams {
    /// Nominal mass m, kg, > 0.
    pub mass_kg: Real,
    /// K_p, N/m, >= 0, per NED axis.
    pub kp: Vec3,
    /// K_v, N s/m, >= 0, per NED axis.
    pub kv: Vec3,
    /// Largest angle between the thrust direction and the vertical, rad, in (0, pi/2); `None` = no
    /// limit other than the 0.1 g vertical floor (seed).
    pub max_tilt_rad: Option<Real>,
}

/// Desired attitude in RPY coordinates with two derivatives.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RpyReference {
    /// eta_d = [phi_d, theta_d, psi_d], rad.
    pub eta_rad: Vec3,
    /// eta_dot_d, rad/s.
    pub eta_dot_rad_s: Vec3,
    /// eta_ddot_d, rad/s^2.
    pub eta_ddot_rad_s2: Vec3,
}

/// What the position loop computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionLoopOutput {
    /// Total thrust u_T, N, >= 0.
    pub thrust_n: Real,
    /// Desired attitude.
    pub attitude: RpyReference,
    /// Desired acceleration mu_d (seed eq. 16), world NED, m/s^2.
    pub mu_d_ned_m_s2: Vec3,
    /// e_p = p - p_d, world NED, m.
    pub pos_err_ned_m: Vec3,
    /// e_v = p_dot - p_dot_d, world NED, m/s.
    pub vel_err_ned_m_s: Vec3,
}

/// atan2(y, x) and its first two time derivatives from `[y, y', y'']`, `[x, x', x'']`.
fn atan2_d2(y: [Real; 3], x: [Real; 3]) -> [Real; 3] {
    let ang = crate::fastmath::atan2(y[0], x[0]);
    let n = x[0] * x[0] + y[0] * y[0];
    if n <= Real::MIN_POSITIVE {
        return [ang, 0.0, 0.0];
    }
    let num = x[0] * y[1] - y[0] * x[1];
    let d1 = num / n;
    let num1 = x[0] * y[2] - y[0] * x[2];
    let n1 = 2.0 * (x[0] * x[1] + y[0] * y[1]);
    let d2 = (num1 * n - num * n1) / (n * n);
    [ang, d1, d2]
}

/// sqrt(u) and its first two time derivatives from `[u, u', u'']`, u > 0.
fn sqrt_d2(u: [Real; 3]) -> [Real; 3] {
    let h = crate::fastmath::sqrt(u[0]);
    if h <= Real::MIN_POSITIVE {
        return [h, 0.0, 0.0];
    }
    let h1 = u[1] / (2.0 * h);
    let h2 = (u[2] / 2.0 - h1 * h1) / h;
    [h, h1, h2]
}

/// Roll and pitch (with derivatives) of the attitude whose body z-axis is along `a` (NED,
/// `[a, a_dot, a_ddot]`) at heading `yaw = [psi, psi_dot, psi_ddot]`: the flat-output relations of
/// the seed's eq. 18 for ZYX angles. Returns `[phi; 3]`, `[theta; 3]`.
pub fn roll_pitch_from_thrust_direction(a: [Vec3; 3], yaw: [Real; 3]) -> ([Real; 3], [Real; 3]) {
    let (s, c) = (crate::fastmath::sin(yaw[0]), crate::fastmath::cos(yaw[0]));
    // Rz^T v = (c v_x + s v_y, c v_y - s v_x, v_z), without the products by Rz's zeros.
    let rzt = |v: &Vec3| Vec3::new(c * v.x + s * v.y, c * v.y - s * v.x, v.z);
    // d/dt Rz^T = psi_dot J Rz^T with J = [[0,1,0],[-1,0,0],[0,0,0]]: J v = (v_y, -v_x, 0).
    let j = |v: &Vec3| Vec3::new(v.y, -v.x, 0.0);
    let b0 = rzt(&a[0]);
    let ra1 = rzt(&a[1]);
    let b1 = ra1 + j(&b0) * yaw[1];
    // b'' = Rz^T a'' + psi' J Rz^T a' + psi'' J b + psi' J b'
    let b2 = rzt(&a[2]) + j(&ra1) * yaw[1] + j(&b0) * yaw[2] + j(&b1) * yaw[1];
    let theta = atan2_d2([b0.x, b1.x, b2.x], [b0.z, b1.z, b2.z]);
    let d = [
        b0.x * b0.x + b0.z * b0.z,
        2.0 * (b0.x * b1.x + b0.z * b1.z),
        2.0 * (b1.x * b1.x + b0.x * b2.x + b1.z * b1.z + b0.z * b2.z),
    ];
    let h = sqrt_d2(d);
    let phi = atan2_d2([-b0.y, -b1.y, -b2.y], h);
    (phi, theta)
}

/// Keep the thrust acceleration `a` (NED) at least `MIN_VERTICAL_THRUST_ACCEL_G` g upwards and
/// within `max_tilt_rad` of the vertical. Returns the limited vector and whether it was changed.
fn limit_thrust_accel(a: Vec3, max_tilt_rad: Option<Real>) -> (Vec3, bool) {
    let min_up = MIN_VERTICAL_THRUST_ACCEL_G * GRAVITY_M_S2;
    let mut out = a;
    let mut limited = false;
    if out.z < min_up {
        out.z = min_up;
        limited = true;
    }
    if let Some(tilt) = max_tilt_rad {
        let h = crate::fastmath::sqrt(out.x * out.x + out.y * out.y);
        let max_h = out.z * crate::fastmath::tan(tilt);
        if h > max_h {
            out.x *= max_h / h;
            out.y *= max_h / h;
            limited = true;
        }
    }
    (out, limited)
}

/// The shared position loop (seed eq. 16, 18) with the flat-output conversion to u_T and
/// (phi_d, theta_d); psi_d and its rates come from the reference. `ext_force_ned_n` is the
/// estimated external force to compensate (N, NED; zero without estimator feedback).
pub fn position_loop(
    params: &PositionLoopParams,
    state: &VehicleState,
    reference: &FlatOutput,
    ext_force_ned_n: &Vec3,
) -> PositionLoopOutput {
    let m = params.mass_kg;
    let e3 = Vec3::z();
    let e_p = state.pos_ned_m - reference.pos_ned_m;
    let e_v = state.vel_ned_m_s - reference.vel_ned_m_s;
    let mu_d = reference.acc_ned_m_s2
        - (params.kp.component_mul(&e_p) + params.kv.component_mul(&e_v)) / m;
    let a_raw = e3 * GRAVITY_M_S2 - mu_d + ext_force_ned_n / m;
    let (a, limited) = limit_thrust_accel(a_raw, params.max_tilt_rad);
    let a_norm = a.fast_norm();
    let thrust = m * a_norm;

    // Derivatives of a along the closed loop (f_e_hat taken as constant).
    let (a1, a2) = if limited || a_norm <= Real::MIN_POSITIVE {
        (Vec3::zeros(), Vec3::zeros())
    } else {
        let (z_b, z_b1) = crate::so3::body_z_and_rate(&state.rot_frd_to_ned, &state.rate_frd_rad_s);
        let acc = e3 * GRAVITY_M_S2 - z_b * (thrust / m) + ext_force_ned_n / m;
        let e_a = acc - reference.acc_ned_m_s2;
        let mu1 = reference.jerk_ned_m_s3
            - (params.kp.component_mul(&e_v) + params.kv.component_mul(&e_a)) / m;
        let a1 = -mu1;
        let thrust1 = m * a.dot(&a1) / a_norm;
        let jerk = -(z_b * thrust1 + z_b1 * thrust) / m;
        let e_j = jerk - reference.jerk_ned_m_s3;
        let mu2 = reference.snap_ned_m_s4
            - (params.kp.component_mul(&e_a) + params.kv.component_mul(&e_j)) / m;
        (a1, -mu2)
    };
    let yaw = [
        reference.yaw_rad,
        reference.yaw_rate_rad_s,
        reference.yaw_acc_rad_s2,
    ];
    let (phi, theta) = roll_pitch_from_thrust_direction([a, a1, a2], yaw);
    PositionLoopOutput {
        thrust_n: thrust,
        attitude: RpyReference {
            eta_rad: Vec3::new(phi[0], theta[0], yaw[0]),
            eta_dot_rad_s: Vec3::new(phi[1], theta[1], yaw[1]),
            eta_ddot_rad_s2: Vec3::new(phi[2], theta[2], yaw[2]),
        },
        mu_d_ned_m_s2: mu_d,
        pos_err_ned_m: e_p,
        vel_err_ned_m_s: e_v,
    }
}

/// Test set-up shared by the RPY controllers: the state that sits exactly on the desired attitude
/// and rates the outer loop asks for at reference `r` (eta_d does not depend on the attitude,
/// eta_dot_d on the attitude only, eta_ddot_d on the rates too: three passes settle all three),
/// with that desired attitude.
#[cfg(test)]
pub(crate) fn state_on_reference(
    params: &PositionLoopParams,
    r: &FlatOutput,
) -> (VehicleState, RpyReference) {
    use crate::control::rpy::q_matrix;
    use crate::so3::rot_from_euler_zyx;
    let mut s = VehicleState::at_rest(r.pos_ned_m);
    s.vel_ned_m_s = r.vel_ned_m_s;
    let mut d = RpyReference::default();
    for _ in 0..3 {
        d = position_loop(params, &s, r, &Vec3::zeros()).attitude;
        s.rot_frd_to_ned = rot_from_euler_zyx(d.eta_rad.x, d.eta_rad.y, d.eta_rad.z);
        s.rate_frd_rad_s = q_matrix(&d.eta_rad) * d.eta_dot_rad_s;
    }
    (s, d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::so3::rot_from_euler_zyx;
    use nalgebra::ComplexField;

    /// The flat-output relations invert R(eta) e3, and their derivatives match finite
    /// differences of the angles (the thrust direction's derivatives are analytic).
    ///
    /// f32 bounds (f64: the old figures): R from the angles and the normalised `a`, ~16 eps,
    /// bound 32 eps. A central difference of an angle over 2h with h = 2^-7 (exact; the step
    /// that balances the two terms below): an angle from `atan2_d2` is rounded to ~8 eps and its
    /// first derivative to ~16 eps (the chain of `b`, `d`, `sqrt_d2`), so the rounding terms are
    /// 8 eps / h and 16 eps / h; the truncation terms are h^2 / 6 times the third (fourth)
    /// derivative of the angle: the difference of phi'' gives |phi'''| = 0.19 and
    /// |theta'''| = 4e-3 at t, taken as <= 0.5 (fourth: <= 1) on [t - 2h, t + 2h]. Doubled:
    /// 2 (8 eps / h + 0.5 h^2 / 6) = 2.5e-4 and 2 (16 eps / h + h^2 / 6) = 4.9e-4 (rounding
    /// dominates; measured 1.5e-6 and 5.3e-6).
    #[test]
    fn roll_pitch_relations_and_derivatives() {
        let a = |t: Real| {
            Vec3::new(
                2.0 * ComplexField::sin(t),
                -1.5 * ComplexField::cos(0.7 * t),
                9.81 + 0.5 * t,
            )
        };
        let a1 = |t: Real| {
            Vec3::new(
                2.0 * ComplexField::cos(t),
                1.05 * ComplexField::sin(0.7 * t),
                0.5,
            )
        };
        let a2 = |t: Real| {
            Vec3::new(
                -2.0 * ComplexField::sin(t),
                0.735 * ComplexField::cos(0.7 * t),
                0.0,
            )
        };
        let yaw = |t: Real| 0.3 + 0.4 * t + 0.1 * t * t;
        let t = 0.8;
        let f32 = Real::EPSILON > 1e-10;
        let h: Real = if f32 { 1.0 / 128.0 } else { 1e-4 };
        let eps = Real::EPSILON;
        let (tol_z, tol_d1, tol_d2) = if f32 {
            (
                32.0 * eps,
                2.0 * (8.0 * eps / h + 0.5 * h * h / 6.0),
                2.0 * (16.0 * eps / h + h * h / 6.0),
            )
        } else {
            (1e-12, 1e-6, 1e-5)
        };
        let eval = |t: Real| {
            roll_pitch_from_thrust_direction([a(t), a1(t), a2(t)], [yaw(t), 0.4 + 0.2 * t, 0.2])
        };
        let (phi, theta) = eval(t);
        let r = rot_from_euler_zyx(phi[0], theta[0], yaw(t));
        let z = r * Vec3::z();
        assert!(
            (z - a(t).normalize()).norm() < tol_z,
            "{z} vs {}",
            a(t).normalize()
        );
        let (pp, tp) = eval(t + h);
        let (pm, tm) = eval(t - h);
        let fd = |p: Real, m: Real| (p - m) / (2.0 * h);
        let e = [
            (phi[1] - fd(pp[0], pm[0])).abs(),
            (theta[1] - fd(tp[0], tm[0])).abs(),
            (phi[2] - fd(pp[1], pm[1])).abs(),
            (theta[2] - fd(tp[1], tm[1])).abs(),
        ];
        assert!(e[0] < tol_d1 && e[1] < tol_d1, "{e:?}");
        assert!(e[2] < tol_d2 && e[3] < tol_d2, "{e:?}");
    }

    #[test]
    fn thrust_never_points_down_and_tilt_is_limited() {
        let (a, lim) = limit_thrust_accel(Vec3::new(1.0, 0.0, -5.0), None);
        assert!(lim && (a.z - 0.1 * GRAVITY_M_S2).abs() < 1e-12);
        let (a, lim) = limit_thrust_accel(Vec3::new(30.0, 40.0, 9.81), Some(0.5));
        assert!(lim);
        let tilt = ComplexField::atan((a.x * a.x + a.y * a.y).sqrt() / a.z);
        assert!((tilt - 0.5).abs() < 1e-12);
        assert!((a.y / a.x - 4.0 / 3.0).abs() < 1e-12);
    }
}
