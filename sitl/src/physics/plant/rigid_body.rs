//! Rigid body: the 6-DOF state derivative of the seed's eq. (19) and one classical RK4 step.
//!
//! Owns [`Rigid`] (position, velocity, attitude quaternion, body rate as RK4 sees them), the
//! derivative [`derivative`] under an actuator wrench plus the constant disturbances, the RK4 step
//! [`rk4_step`], the sub-step split of a long `dt` and the check of a [`VehicleState`] given to the
//! plant. Knows nothing of rotors or contact (the plant passes the actuator wrench in).
//!
//! May use `firmware` math and state types and [`super::params`]; nothing else.
//!
//! World frame NED (z down), body frame FRD, SI units. With `R` mapping body to world and
//! `e3 = (0, 0, 1)`:
//!
//! ```text
//! m p_ddot = m g e3 - u_T R e3 + f_ext              (f_ext: world frame, N)
//! q_dot    = 1/2 q (0, w)                           (R_dot = R S(w))
//! I w_dot  = -w x I w + tau + tau_ext               (tau_ext: body frame, N m)
//! ```

use firmware::state::{VehicleState, Wrench};
use firmware::{Mat3, Vec3};
use nalgebra::{Quaternion, Rotation3, UnitQuaternion};

use super::disturbance::Loads;
use super::params::PlantError;

/// Longest RK4 step, s; a longer `dt` is split into equal sub-steps no longer than this.
pub const MAX_SUBSTEP_S: f64 = 0.005;

/// Most sub-steps one call makes (bounds the work of an absurd `dt`).
const MAX_SUBSTEPS: usize = 1_000_000;

/// Tolerance on `R^T R - I` (largest entry) for an attitude given to the plant.
const ROTATION_TOLERANCE: f64 = 1e-6;

/// The constant rigid-body data of a derivative: true inertia (body FRD, kg m^2), its inverse and
/// gravity (m/s^2, world +z).
#[derive(Clone, Copy, Debug)]
pub(super) struct Body<'a> {
    pub inertia: &'a Mat3,
    pub inertia_inv: &'a Mat3,
    pub gravity_m_s2: f64,
}

/// Rigid-body state, or its time derivative, as RK4 sees it (the quaternion need not be unit).
#[derive(Clone, Copy, Debug)]
pub(super) struct Rigid {
    /// Position (or velocity), world NED, m (m/s).
    pub pos: Vec3,
    /// Velocity (or acceleration), world NED, m/s (m/s^2).
    pub vel: Vec3,
    /// Attitude body FRD -> world NED (or its derivative), quaternion, not necessarily unit.
    pub att: Quaternion<f64>,
    /// Body rate (or angular acceleration), body FRD, rad/s (rad/s^2).
    pub rate: Vec3,
}

impl Rigid {
    /// `self + h * d`.
    pub fn add_scaled(&self, h: f64, d: &Rigid) -> Rigid {
        Rigid {
            pos: self.pos + d.pos * h,
            vel: self.vel + d.vel * h,
            att: self.att + d.att * h,
            rate: self.rate + d.rate * h,
        }
    }
}

/// Time derivative of the rigid-body state `x` under the actuator wrench `u` (thrust along body
/// -z, N; torque body FRD, N m) and the loads `l` (true mass with payload, drag, constant
/// `f_ext`, `tau_ext`; seed eq. 19 plus disturbances). `inertia` is the true inertia (body FRD,
/// kg m^2), `inertia_inv` its inverse, `gravity_m_s2` along world +z. Ground contact is a
/// projection after each step (see [`super::contact`]); ground and ceiling effect act through the
/// rotor thrust gains, i.e. inside `u`.
pub(super) fn derivative(body: &Body, l: &Loads, x: &Rigid, u: &Wrench) -> Rigid {
    let f_ext_ned = l.force_ned_n + l.drag_ned_n(&x.vel);
    let tau_ext_frd = l.torque_frd_nm;
    // Third column of R (body z in world) of the possibly non-unit quaternion, normalised.
    let q = &x.att;
    let (qw, qx, qy, qz) = (q.w, q.i, q.j, q.k);
    let n2 = q.norm_squared();
    let z_body_ned = Vec3::new(
        2.0 * (qx * qz + qw * qy),
        2.0 * (qy * qz - qw * qx),
        qw * qw - qx * qx - qy * qy + qz * qz,
    ) / n2;
    let accel = Vec3::new(0.0, 0.0, body.gravity_m_s2) - z_body_ned * (u.thrust_n / l.mass_kg)
        + f_ext_ned / l.mass_kg;
    let i_w = body.inertia * x.rate;
    let ang_accel = body.inertia_inv * (u.torque_frd_nm + tau_ext_frd - x.rate.cross(&i_w));
    let q_dot = q * Quaternion::from_imag(x.rate) * 0.5;
    Rigid {
        pos: x.vel,
        vel: accel,
        att: q_dot,
        rate: ang_accel,
    }
}

/// One classical RK4 step of length `h` (s) from `x0`; `f(x, k)` is the derivative at the stage
/// state `x` of stage `k` (0 start, 1 middle, 2 end: the actuator input's sample time). The
/// returned quaternion is not renormalised.
pub(super) fn rk4_step(x0: &Rigid, h: f64, f: impl Fn(&Rigid, usize) -> Rigid) -> Rigid {
    let k1 = f(x0, 0);
    let x1 = x0.add_scaled(0.5 * h, &k1);
    let k2 = f(&x1, 1);
    let x2 = x0.add_scaled(0.5 * h, &k2);
    let k3 = f(&x2, 1);
    let x3 = x0.add_scaled(h, &k3);
    let k4 = f(&x3, 2);
    let s = h / 6.0;
    x0.add_scaled(s, &k1)
        .add_scaled(2.0 * s, &k2)
        .add_scaled(2.0 * s, &k3)
        .add_scaled(s, &k4)
}

/// All three components finite.
pub(super) fn all_finite(v: &Vec3) -> bool {
    v.iter().all(|c| c.is_finite())
}

/// Number and length (s) of the sub-steps for `dt_s`, `None` when `dt_s` is not finite and > 0.
pub(super) fn substeps(dt_s: f64) -> Option<(usize, f64)> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return None;
    }
    let n = ((dt_s / MAX_SUBSTEP_S).ceil() as usize).clamp(1, MAX_SUBSTEPS);
    Some((n, dt_s / n as f64))
}

/// Checks a vehicle state (finite, attitude a rotation to 1e-6) and converts its attitude to a
/// unit quaternion: (position NED m, velocity NED m/s, attitude FRD -> NED, rate FRD rad/s).
pub(super) fn checked_state(
    s: &VehicleState,
) -> Result<(Vec3, Vec3, UnitQuaternion<f64>, Vec3), PlantError> {
    let r = s.rot_frd_to_ned;
    let finite = all_finite(&s.pos_ned_m)
        && all_finite(&s.vel_ned_m_s)
        && all_finite(&s.rate_frd_rad_s)
        && r.iter().all(|v| v.is_finite());
    if !finite
        || (r.transpose() * r - Mat3::identity()).amax() > ROTATION_TOLERANCE
        || r.determinant() <= 0.0
    {
        return Err(PlantError::State);
    }
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    let q = UnitQuaternion::new_normalize(q.into_inner());
    Ok((s.pos_ned_m, s.vel_ned_m_s, q, s.rate_frd_rad_s))
}
