//! Geometric tracking controller on SE(3): seed Ex. 5, eq. (49)-(59), after T. Lee, M. Leok,
//! N. H. McClamroch, "Geometric tracking control of a quadrotor UAV on SE(3)", CDC 2010.
//!
//! NED world, FRD body, z_b = R e3 points down. Outer loop (eq. 49, 51, with the sign of eq. 21 so that
//! z_b,d points down): F = -Kp e_p - Kv e_v - m g e3 + m p_ddot_d - f_e_hat, u_T = -F . R e3,
//! z_b,d = -F / ||F||. Inner loop (eq. 52-59): R_d from z_b,d and the yaw, e_R, e_w and
//! tau = -K_R e_R - K_w e_w + w x I w - I (S(w) R^T R_d w_d - R^T R_d w_dot_d) - tau_e_hat.
//!
//! The desired angular velocity w_d and acceleration w_dot_d (in the desired body frame) are not set
//! to zero: R_d(t) is differentiated twice in closed form, using the flat outputs (jerk, snap, yaw
//! rate and acceleration) and the model-predicted acceleration and jerk of the vehicle for the
//! derivatives of the feedback terms, as Lee et al. prescribe. Feeding only the reference's w_d
//! (see [`flat_attitude`]) leaves the inner loop without the derivative of the outer loop's command;
//! with the seed's gains and inertia that loop is unstable (docs/geometric-control.md).

use crate::fastmath::{norm3, sin_cos};
use crate::so3::{body_z_and_rate, rot_from_z_and_yaw, vee};
use crate::state::{VehicleState, Wrench};
use crate::trajectory::FlatOutput;
use crate::{Mat3, Real, Vec3, GRAVITY_M_S2};

/// Diagonal gains of the geometric controller (seed eq. 50, 60).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeometricGains {
    /// K_p, N/m, > 0, per NED axis.
    pub kp: Vec3,
    /// K_v, N s/m, > 0, per NED axis.
    pub kv: Vec3,
    /// K_R, N m (per unit of e_R), > 0, per FRD axis.
    pub kr: Vec3,
    /// K_w, N m s/rad, > 0, per FRD axis.
    pub kw: Vec3,
}

impl GeometricGains {
    /// The seed's gains: Kp = diag(100,100,200), Kv = diag(1,1,20), KR = diag(100,100,100),
    /// Kw = diag(10,10,10).
    pub fn seed() -> Self {
        Self {
            kp: Vec3::new(100.0, 100.0, 200.0),
            kv: Vec3::new(1.0, 1.0, 20.0),
            kr: Vec3::new(100.0, 100.0, 100.0),
            kw: Vec3::new(10.0, 10.0, 10.0),
        }
    }
}

/// Nominal model and gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeometricParams {
    /// Nominal mass m, kg, > 0.
    pub mass_kg: Real,
    /// Nominal inertia I_b about the centre of mass, FRD, kg m^2, symmetric positive definite.
    pub inertia_frd_kgm2: Mat3,
    /// Gains.
    pub gains: GeometricGains,
    /// Largest angle between z_b,d and straight down, rad, in (0, pi/2); `None` = no limit (seed).
    pub max_tilt_rad: Option<Real>,
}

/// Everything one controller step computed (for logging and the estimator).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeometricOutput {
    /// Commanded wrench: u_T (N, >= 0) and tau_b (N m, FRD).
    pub wrench: Wrench,
    /// Desired attitude R_b,d (FRD -> NED) of eq. (56).
    pub rot_desired: Mat3,
    /// Position error e_p = p - p_d, NED, m (eq. 47).
    pub pos_err_ned_m: Vec3,
    /// Velocity error, NED, m/s (eq. 48).
    pub vel_err_ned_m_s: Vec3,
    /// Attitude error e_R (eq. 57), dimensionless, ||e_R|| <= 1.
    pub att_err: Vec3,
    /// Angular velocity error e_w (eq. 58), FRD, rad/s.
    pub rate_err_frd_rad_s: Vec3,
    /// Feed-forward angular velocity w_d in the desired body frame, rad/s.
    pub rate_desired_rad_s: Vec3,
}

/// The ideal attitude along a flat trajectory and its first two derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatAttitude {
    /// R_d (FRD -> NED).
    pub rot: Mat3,
    /// Angular velocity w_d in the desired body frame, rad/s: S(w_d) = R_d^T R_d_dot.
    pub rate_rad_s: Vec3,
    /// Angular acceleration w_dot_d in the desired body frame, rad/s^2.
    pub rate_dot_rad_s2: Vec3,
}

/// `a x h` for a horizontal `h` = (h_x, h_y, 0) (the heading direction and its derivatives): the
/// cross product without the products by h_z = 0 (the same values as `a.cross(&h)`).
#[inline(always)]
fn cross_horizontal(a: &Vec3, hx: Real, hy: Real) -> Vec3 {
    Vec3::new(-(a.z * hy), a.z * hx, a.x * hy - a.y * hx)
}

/// u = v/||v|| and its first two time derivatives, given v, v_dot, v_ddot.
fn normalize_d2(v: Vec3, v1: Vec3, v2: Vec3) -> Option<(Vec3, Vec3, Vec3)> {
    let n = norm3(&v);
    if n.is_nan() || n < 1e-9 {
        return None;
    }
    let inv_n = 1.0 / n;
    let u = v * inv_n;
    let n1 = u.dot(&v1);
    let u1 = (v1 - u * n1) * inv_n;
    let u2 = (v2 - u1 * (2.0 * n1) - u * (u1.dot(&v1) + u.dot(&v2))) * inv_n;
    Some((u, u1, u2))
}

/// The attitude a perfectly tracking vehicle has along the flat outputs, with w_d and w_dot_d.
///
/// Thrust direction t = g e3 - p_ddot_d + f_e/m (NED, so that u_T z_b = m t), t_dot = -jerk,
/// t_ddot = -snap; z_d = t/||t||, then [`attitude_from_thrust_direction`]. `None` when the thrust
/// direction is undefined (free fall) or parallel to the heading direction.
pub fn flat_attitude(reference: &FlatOutput, ext_accel_ned_m_s2: &Vec3) -> Option<FlatAttitude> {
    let t = Vec3::z() * GRAVITY_M_S2 - reference.acc_ned_m_s2 + ext_accel_ned_m_s2;
    attitude_from_thrust_direction(
        [t, -reference.jerk_ned_m_s3, -reference.snap_ned_m_s4],
        [
            reference.yaw_rad,
            reference.yaw_rate_rad_s,
            reference.yaw_acc_rad_s2,
        ],
    )
}

/// Seed eq. (51)-(56) with two time derivatives: the attitude whose body z-axis is along `b`
/// (`[b, b_dot, b_ddot]`, NED, any positive scale) and whose heading follows `yaw`
/// (`[psi, psi_dot, psi_ddot]`, rad, rad/s, rad/s^2), with w_d and w_dot_d in the desired body frame.
pub fn attitude_from_thrust_direction(b: [Vec3; 3], yaw: [Real; 3]) -> Option<FlatAttitude> {
    let (z, z1, z2) = normalize_d2(b[0], b[1], b[2])?;
    let (s, c) = sin_cos(yaw[0]);
    let (r, ra) = (yaw[1], yaw[2]);
    // x_c = (c, s, 0) and its derivatives are horizontal: the crosses skip their zero z.
    let (xc1x, xc1y) = (-s * r, c * r);
    let r2 = r * r;
    let (xc2x, xc2y) = (-s * ra - c * r2, c * ra - s * r2);
    let v = cross_horizontal(&z, c, s);
    let v1 = cross_horizontal(&z1, c, s) + cross_horizontal(&z, xc1x, xc1y);
    let v2 = cross_horizontal(&z2, c, s)
        + cross_horizontal(&z1, xc1x, xc1y) * 2.0
        + cross_horizontal(&z, xc2x, xc2y);
    let (y, y1, y2) = normalize_d2(v, v1, v2)?;
    let x = y.cross(&z);
    let x1 = y1.cross(&z) + y.cross(&z1);
    // S(w) = skew part of R^T R_dot; R_ddot = R (S(w)^2 + S(w_dot)) => S(w_dot) = skew part of
    // R^T R_ddot (S(w)^2 is symmetric). vee of the skew part of R^T A, A = [a1 a2 a3], is
    // 1/2 (z.a2 - y.a3, x.a3 - z.a1, y.a1 - x.a2). The columns stay orthonormal along t
    // (x.y = y.z = z.x = 0 for all t, by construction), so their derivatives give
    // y.z1 = -z.y1, ... and y.z2 = -z.y2 - 2 y1.z1, ...: w_d = (z.y1, x.z1, -x.y1) and
    // w_dot_d = (z.y2 + y1.z1, x.z2 + x1.z1, -(x.y2 + x1.y1)), without x_ddot (three cross
    // products) and with half the dot products of w_d.
    let rate = Vec3::new(z.dot(&y1), x.dot(&z1), -x.dot(&y1));
    let rate_dot = Vec3::new(
        z.dot(&y2) + y1.dot(&z1),
        x.dot(&z2) + x1.dot(&z1),
        -(x.dot(&y2) + x1.dot(&y1)),
    );
    Some(FlatAttitude {
        rot: Mat3::from_columns(&[x, y, z]),
        rate_rad_s: rate,
        rate_dot_rad_s2: rate_dot,
    })
}

/// The geometric controller (stateless: the same inputs give the same output).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeometricController {
    /// Nominal model and gains; may be changed between steps (live parameter updates).
    pub params: GeometricParams,
    /// (max_tilt_rad, tan(max_tilt_rad)) of [`Self::new`]'s parameters: tan is formed once per
    /// parameter change, not per step (a libm `tanf` is ~1,600 instructions on a Cortex-M4F). Used
    /// only while `params.max_tilt_rad` still equals the first value.
    tilt_tan: Option<(Real, Real)>,
}

impl GeometricController {
    /// A controller with the given nominal model and gains.
    pub fn new(params: GeometricParams) -> Self {
        Self {
            params,
            tilt_tan: params.max_tilt_rad.map(|t| (t, crate::fastmath::tan(t))),
        }
    }

    /// A controller for [`Self::attitude_control`] alone (the inner loop has no tilt limit, so
    /// nothing is cached).
    pub(crate) const fn inner_loop(params: GeometricParams) -> Self {
        Self {
            params,
            tilt_tan: None,
        }
    }

    /// tan of `max_tilt_rad`: the cached value when it is for this angle.
    fn tan_of_tilt(&self, max_tilt_rad: Real) -> Real {
        match self.tilt_tan {
            Some((t, tan)) if t == max_tilt_rad => tan,
            _ => crate::fastmath::tan(max_tilt_rad),
        }
    }

    /// One step. `ext_force_ned_n` / `ext_torque_frd_nm` are estimates of the external wrench to
    /// compensate (zero when no estimator feeds back).
    pub fn update(
        &self,
        state: &VehicleState,
        reference: &FlatOutput,
        ext_force_ned_n: &Vec3,
        ext_torque_frd_nm: &Vec3,
    ) -> GeometricOutput {
        let p = &self.params;
        let m = p.mass_kg;
        let e3 = Vec3::z();
        let r = state.rot_frd_to_ned;
        let w = state.rate_frd_rad_s;

        // Outer loop, eq. (47)-(51).
        let e_p = state.pos_ned_m - reference.pos_ned_m;
        let e_v = state.vel_ned_m_s - reference.vel_ned_m_s;
        let mut f = -p.gains.kp.component_mul(&e_p)
            - p.gains.kv.component_mul(&e_v)
            - e3 * (m * GRAVITY_M_S2)
            + reference.acc_ned_m_s2 * m
            - ext_force_ned_n;
        let f_unlimited = f;
        if let Some(tilt) = p.max_tilt_rad {
            f = limit_tilt(f, self.tan_of_tilt(tilt), m);
        }
        let (z_b, z_b1) = body_z_and_rate(&r, &w);
        let thrust_raw = -f.dot(&z_b);
        let thrust = crate::fastmath::max(thrust_raw, 0.0);

        // w_d, w_dot_d: R_d(t) of eq. (51)-(56) differentiated twice along the closed loop, as in
        // Lee et al. (2010): F_dot and F_ddot from the model-predicted acceleration and jerk (no
        // accelerometer needed), the flat outputs' jerk and snap, and the yaw rates.
        let gk = &p.gains;
        // Without an external force estimate (the usual case) skip its three divisions by m.
        let ext_accel = if *ext_force_ned_n == Vec3::zeros() {
            Vec3::zeros()
        } else {
            ext_force_ned_n / m
        };
        let acc = e3 * GRAVITY_M_S2 - z_b * (thrust / m) + ext_accel;
        let e_a = acc - reference.acc_ned_m_s2;
        let f1 =
            -gk.kp.component_mul(&e_v) - gk.kv.component_mul(&e_a) + reference.jerk_ned_m_s3 * m;
        let thrust1 = if thrust_raw > 0.0 {
            -f1.dot(&z_b) - f.dot(&z_b1)
        } else {
            0.0
        };
        let jerk = -(z_b * thrust1 + z_b1 * thrust) / m;
        let e_j = jerk - reference.jerk_ned_m_s3;
        let f2 =
            -gk.kp.component_mul(&e_a) - gk.kv.component_mul(&e_j) + reference.snap_ned_m_s4 * m;
        let tilt_limited = p.max_tilt_rad.is_some() && (f - f_unlimited).norm_squared() > 0.0;
        let yaw = [
            reference.yaw_rad,
            reference.yaw_rate_rad_s,
            reference.yaw_acc_rad_s2,
        ];
        let ff = if tilt_limited {
            attitude_from_thrust_direction([-f, Vec3::zeros(), Vec3::zeros()], yaw)
        } else {
            attitude_from_thrust_direction([-f, -f1, -f2], yaw)
        };
        let (rot_d, w_d, w_dot_d) = match ff {
            Some(a) => (a.rot, a.rate_rad_s, a.rate_dot_rad_s2),
            // z_b,d = -F / ||F|| (eq. 51) without the derivatives (only when those are undefined).
            None => (
                rot_from_z_and_yaw(&(-f / norm3(&f)), reference.yaw_rad).unwrap_or(r),
                Vec3::zeros(),
                Vec3::zeros(),
            ),
        };

        // Inner loop, eq. (57)-(59).
        let (tau, e_r, e_w) =
            self.attitude_control(state, &rot_d, &w_d, &w_dot_d, ext_torque_frd_nm);

        GeometricOutput {
            wrench: Wrench {
                thrust_n: thrust,
                torque_frd_nm: tau,
            },
            rot_desired: rot_d,
            pos_err_ned_m: e_p,
            vel_err_ned_m_s: e_v,
            att_err: e_r,
            rate_err_frd_rad_s: e_w,
            rate_desired_rad_s: w_d,
        }
    }
}

impl GeometricController {
    /// The inner loop alone, seed eq. (57)-(59): torque tracking `rot_d` (FRD -> NED) with angular
    /// velocity `w_d` and acceleration `w_dot_d` (desired body frame, rad/s, rad/s^2). Returns
    /// (tau_b N m FRD, e_R, e_w rad/s). Used by [`GeometricController::update`] and for attitude
    /// setpoints (manual and offboard attitude modes).
    pub fn attitude_control(
        &self,
        state: &VehicleState,
        rot_d: &Mat3,
        w_d: &Vec3,
        w_dot_d: &Vec3,
        ext_torque_frd_nm: &Vec3,
    ) -> (Vec3, Vec3, Vec3) {
        let p = &self.params;
        let r = state.rot_frd_to_ned;
        let w = state.rate_frd_rad_s;
        let inertia = p.inertia_frd_kgm2;
        let rt_rd = r.tr_mul(rot_d);
        // e_R = 1/2 vee(R_d^T R - R^T R_d) (so3::attitude_error) with R_d^T R = (R^T R_d)^T: one
        // 3x3 product serves e_R, e_w and the feed-forward.
        let e_r = vee(&(rt_rd.transpose() - rt_rd)) * 0.5;
        let w_d_body = rt_rd * w_d;
        let e_w = w - w_d_body;
        let tau = -p.gains.kr.component_mul(&e_r) - p.gains.kw.component_mul(&e_w)
            + w.cross(&(inertia * w))
            - inertia * (w.cross(&w_d_body) - rt_rd * w_dot_d)
            - ext_torque_frd_nm;
        (tau, e_r, e_w)
    }
}

/// Limit the tilt of the thrust vector -F to the angle whose tangent is `tan_max_tilt` from
/// straight up, keeping its vertical part (at least 10 % of the weight upwards, so that z_b,d
/// never points up).
fn limit_tilt(f_ned_n: Vec3, tan_max_tilt: Real, mass_kg: Real) -> Vec3 {
    let up = crate::fastmath::max(-f_ned_n.z, 0.1 * mass_kg * GRAVITY_M_S2);
    let horiz = Vec3::new(f_ned_n.x, f_ned_n.y, 0.0);
    let max_h = up * tan_max_tilt;
    let h = norm3(&horiz);
    let horiz = if h > max_h {
        horiz * (max_h / h)
    } else {
        horiz
    };
    Vec3::new(horiz.x, horiz.y, -up)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{LineTrajectory, TimeLaw};
    use nalgebra::ComplexField;

    #[cfg_attr(octolink_f32, allow(dead_code))]
    fn seed_line() -> LineTrajectory {
        LineTrajectory {
            start_ned_m: Vec3::new(0.0, 0.0, 1.0),
            end_ned_m: Vec3::new(1.0, 1.0, 4.0),
            start_yaw_rad: 0.0,
            end_yaw_rad: (20.0 as Real).to_radians(),
            duration_s: 20.0,
            law: TimeLaw::Quintic,
        }
    }

    /// w_d and w_dot_d from the closed form equal finite differences of R_d(t).
    // f64 only: a central difference with these steps (1e-6, 1e-5) is rounding noise in f32
    // (eps |f| / h = 1.2e-7 * 60 / 1e-6 = 7 for the jerk), and no step gives a useful bound there
    // (the optimum h = (3 eps)^(1/3) = 7e-3 leaves a truncation error ~h^2 f^(3) / 6, 1e-1 relative
    // for the septic's snap). The f32 trajectory and flat rates are checked in closed loop instead
    // (firmware/tests/scalar_f32.rs, seed Ex. 5 in f32).
    #[cfg(not(octolink_f32))]
    #[test]
    fn flat_rates_match_finite_differences() {
        let line = LineTrajectory {
            duration_s: 2.0,
            ..seed_line()
        };
        let h = 1e-5;
        for i in 1..10 {
            let t = i as Real * 0.2;
            let a = flat_attitude(&line.sample(t), &Vec3::zeros()).unwrap();
            let am = flat_attitude(&line.sample(t - h), &Vec3::zeros()).unwrap();
            let ap = flat_attitude(&line.sample(t + h), &Vec3::zeros()).unwrap();
            let rdot = (ap.rot - am.rot) / (2.0 * h);
            let w_fd = vee(&(a.rot.transpose() * rdot));
            assert!(
                (w_fd - a.rate_rad_s).norm() < 1e-6,
                "t={t}: {w_fd} vs {}",
                a.rate_rad_s
            );
            let wdot_fd = (ap.rate_rad_s - am.rate_rad_s) / (2.0 * h);
            assert!((wdot_fd - a.rate_dot_rad_s2).norm() < 1e-5, "t={t}");
        }
    }

    #[test]
    fn hover_on_reference_gives_weight_and_no_torque() {
        let params = GeometricParams {
            mass_kg: 1.5,
            inertia_frd_kgm2: Mat3::from_diagonal(&Vec3::new(1.2416, 1.2416, 2.4832)),
            gains: GeometricGains::seed(),
            max_tilt_rad: None,
        };
        let c = GeometricController::new(params);
        let s = VehicleState::at_rest(Vec3::new(0.0, 0.0, 1.0));
        let out = c.update(
            &s,
            &FlatOutput::hover(s.pos_ned_m, 0.0),
            &Vec3::zeros(),
            &Vec3::zeros(),
        );
        assert!((out.wrench.thrust_n - 1.5 * GRAVITY_M_S2).abs() < 1e-12);
        assert!(out.wrench.torque_frd_nm.norm() < 1e-12);
        // A position error north asks for a tilt towards the north (nose down: negative pitch torque
        // gives negative pitch? In FRD, pitching the nose down is a negative rotation about y).
        let s2 = VehicleState::at_rest(Vec3::new(-0.1, 0.0, 1.0));
        let out2 = c.update(
            &s2,
            &FlatOutput::hover(Vec3::new(0.0, 0.0, 1.0), 0.0),
            &Vec3::zeros(),
            &Vec3::zeros(),
        );
        assert!(
            out2.wrench.torque_frd_nm.y < 0.0,
            "{}",
            out2.wrench.torque_frd_nm
        );
    }

    /// The tangent is cached at construction and still follows a later change of the angle.
    #[test]
    fn tilt_tangent_cache_follows_the_parameter() {
        let mut c = GeometricController::new(GeometricParams {
            mass_kg: 1.5,
            inertia_frd_kgm2: Mat3::identity() * 0.03,
            gains: GeometricGains::seed(),
            max_tilt_rad: Some(0.5),
        });
        assert_eq!(c.tan_of_tilt(0.5), crate::fastmath::tan(0.5));
        c.params.max_tilt_rad = Some(0.2);
        assert_eq!(c.tan_of_tilt(0.2), crate::fastmath::tan(0.2));
    }

    #[test]
    fn tilt_limit_bounds_the_angle() {
        let f = limit_tilt(
            Vec3::new(100.0, 0.0, -10.0),
            ComplexField::tan((30.0 as Real).to_radians()),
            1.0,
        );
        let ang = ComplexField::atan((f.x * f.x + f.y * f.y).sqrt() / -f.z);
        assert!((ang - (30.0 as Real).to_radians()).abs() < 1e-9);
    }
}
