//! SO(3) helpers: hat/vee, attitude construction from a body z-axis and yaw, attitude error,
//! ZYX Euler angles, heading ([`yaw_of`]) and angle wrapping ([`wrap_pi`], [`PI`]). All matrices
//! are rotation matrices R mapping body (FRD) to world (NED). The one home of these helpers in the
//! firmware.

use crate::fastmath::FastNorm;
use crate::{Mat3, Real, Vec3};
use nalgebra::ComplexField;

/// pi as a [`Real`] (the one definition in the firmware).
pub const PI: Real = core::f64::consts::PI as Real;

/// Wrap an angle into (-pi, pi], rad. NaN rule: a non-finite input (NaN, +-inf) gives NaN; callers
/// that need a finite heading decide what to do with it (the commander uses 0).
///
/// f64 core: `angle_rad % 2 pi` is exact, so the result is the exact remainder (for
/// |angle| <= 4 pi it equals `angle - 2 pi k` rounded once). f32 core: |angle| >= 2 pi is reduced
/// by [`crate::fastmath::rem_2pi_f32`] (within 4e-7 rad of angle - 2 pi k for |angle| <= 32,768
/// rad, 2 ulp of the angle beyond; no libm `fmodf`, a software loop on a Cortex-M4F).
#[cfg_attr(octolink_size, inline(never))]
pub fn wrap_pi(angle_rad: Real) -> Real {
    let two_pi = 2.0 * PI;
    // |angle| < 2 pi is its own remainder: skip the reduction, same result.
    let mut a = if ComplexField::abs(angle_rad) < two_pi {
        angle_rad
    } else {
        #[cfg(octolink_f32)]
        {
            crate::fastmath::rem_2pi_f32(angle_rad)
        }
        #[cfg(not(octolink_f32))]
        {
            angle_rad % two_pi
        }
    };
    if a > PI {
        a -= two_pi;
    } else if a <= -PI {
        a += two_pi;
    }
    a
}

/// The body z-axis in the world, z_b = R e3 (the third column of R), and its rate along the body
/// rate w (rad/s, body frame), z_b' = R (w x e3) = w_y R e1 - w_x R e2: the same values as the
/// products, without the terms multiplied by e3's zeros. R maps body to world (FRD -> NED).
pub fn body_z_and_rate(rot: &Mat3, rate_body_rad_s: &Vec3) -> (Vec3, Vec3) {
    let w = rate_body_rad_s;
    (
        rot.column(2).into_owned(),
        rot.column(0) * w.y - rot.column(1) * w.x,
    )
}

/// Heading of an attitude: the yaw of R = Rz(yaw) Ry(pitch) Rx(roll), rad, in [-pi, pi]; the
/// same as `euler_zyx(rot).z`. NaN for a non-finite R.
pub fn yaw_of(rot: &Mat3) -> Real {
    crate::fastmath::atan2(rot[(1, 0)], rot[(0, 0)])
}

/// Skew-symmetric matrix S(v) with S(v) w = v x w (seed eq. 55).
pub fn hat(v: &Vec3) -> Mat3 {
    Mat3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Inverse of [`hat`]: the vector of a skew-symmetric matrix (the "vee" operator of seed eq. 57).
pub fn vee(m: &Mat3) -> Vec3 {
    Vec3::new(m[(2, 1)], m[(0, 2)], m[(1, 0)])
}

/// Seed eq. (52)-(56): the rotation whose third column is `z_body_ned` (unit, world NED) and whose
/// first column lies in the plane spanned by z and the heading direction [cos yaw, sin yaw, 0].
/// Returns `None` when z is (numerically) parallel to the heading direction or not finite.
pub fn rot_from_z_and_yaw(z_body_ned: &Vec3, yaw_rad: Real) -> Option<Mat3> {
    let x_c = Vec3::new(
        crate::fastmath::cos(yaw_rad),
        crate::fastmath::sin(yaw_rad),
        0.0,
    );
    let y_raw = z_body_ned.cross(&x_c);
    let n = y_raw.fast_norm();
    if n.is_nan() || n <= 1e-9 {
        return None;
    }
    let y = y_raw / n;
    let x = y.cross(z_body_ned);
    Some(Mat3::from_columns(&[x, y, *z_body_ned]))
}

/// Attitude error e_R = 1/2 vee(R_d^T R - R^T R_d) (seed eq. 57; Lee, Leok, McClamroch 2010).
/// Dimensionless; ||e_R|| = sin(angle) for a rotation by `angle` about one axis.
pub fn attitude_error(rot_desired: &Mat3, rot: &Mat3) -> Vec3 {
    let m = rot_desired.transpose() * rot - rot.transpose() * rot_desired;
    vee(&m) * 0.5
}

/// ZYX Euler angles [roll, pitch, yaw] (rad) of R = Rz(yaw) Ry(pitch) Rx(roll).
/// Pitch is in [-pi/2, pi/2]; roll and yaw in (-pi, pi].
pub fn euler_zyx(rot: &Mat3) -> Vec3 {
    let pitch = crate::fastmath::asin((-rot[(2, 0)]).clamp(-1.0, 1.0));
    let roll = crate::fastmath::atan2(rot[(2, 1)], rot[(2, 2)]);
    let yaw = yaw_of(rot);
    Vec3::new(roll, pitch, yaw)
}

/// R = Rz(yaw) Ry(pitch) Rx(roll) from ZYX Euler angles (rad).
pub fn rot_from_euler_zyx(roll_rad: Real, pitch_rad: Real, yaw_rad: Real) -> Mat3 {
    // One `sin_cos` per angle (the same values as `sin` and `cos`, in both scalars).
    use crate::fastmath::sin_cos;
    rot_from_sin_cos_zyx(sin_cos(roll_rad), sin_cos(pitch_rad), sin_cos(yaw_rad))
}

/// R = Rz(yaw) Ry(pitch) Rx(roll) (FRD -> NED) from the (sin, cos) pair of each ZYX angle
/// (each value in [-1, 1]): the matrix of [`rot_from_euler_zyx`] for callers that already
/// hold the sines and cosines ([`crate::control::eta_trig::EtaTrig::rotation`]).
pub fn rot_from_sin_cos_zyx(
    (sr, cr): (Real, Real),
    (sp, cp): (Real, Real),
    (sy, cy): (Real, Real),
) -> Mat3 {
    Mat3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// The unit quaternion of rotation vector `v_rad` (axis times angle, rad, any frame): the
/// exponential map, q = (cos |v|/2, sin |v|/2 v/|v|); identity for v = 0. The same operations as
/// nalgebra's `UnitQuaternion::from_scaled_axis`, with the square root and the sine and cosine
/// from [`crate::fastmath`] (f32 core: no libm `sinf`/`cosf`, ~1,200 instructions each on a
/// Cortex-M4F; f64 core: libm's, the same values as nalgebra's).
pub fn quat_from_rotation_vector(v_rad: &Vec3) -> nalgebra::UnitQuaternion<Real> {
    let angle_rad = crate::fastmath::sqrt(v_rad.norm_squared());
    if angle_rad.is_nan() || angle_rad <= 0.0 {
        return nalgebra::UnitQuaternion::identity();
    }
    let axis = v_rad / angle_rad;
    let (s, c) = crate::fastmath::sin_cos(angle_rad / 2.0);
    nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::from_parts(c, axis * s))
}

/// The unit quaternion of ZYX Euler angles (roll, pitch; yaw 0), rad: nalgebra's
/// `UnitQuaternion::from_euler_angles(roll, pitch, 0)`. f32 core: the same products with
/// [`crate::fastmath::sin_cos`] (no libm `sincosf`); f64 core: nalgebra's, bit for bit.
pub fn quat_from_roll_pitch(roll_rad: Real, pitch_rad: Real) -> nalgebra::UnitQuaternion<Real> {
    #[cfg(octolink_f32)]
    {
        let (sr, cr) = crate::fastmath::sin_cos(roll_rad * 0.5);
        let (sp, cp) = crate::fastmath::sin_cos(pitch_rad * 0.5);
        // nalgebra's four products with sin(yaw / 2) = 0, cos(yaw / 2) = 1.
        let q = nalgebra::Quaternion::new(cr * cp, sr * cp, cr * sp, -(sr * sp));
        nalgebra::UnitQuaternion::new_unchecked(q)
    }
    #[cfg(not(octolink_f32))]
    {
        nalgebra::UnitQuaternion::from_euler_angles(roll_rad, pitch_rad, 0.0)
    }
}

/// The unit quaternion of a rotation by `angle_rad` about the z axis of its frame (world down
/// for a heading change): nalgebra's `UnitQuaternion::from_axis_angle(&Vec3::z_axis(), angle)`.
/// f32 core: (cos a/2, 0, 0, sin a/2) with [`crate::fastmath::sin_cos`]; f64 core: nalgebra's.
pub fn quat_about_z(angle_rad: Real) -> nalgebra::UnitQuaternion<Real> {
    #[cfg(octolink_f32)]
    {
        let (s, c) = crate::fastmath::sin_cos(angle_rad * 0.5);
        nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(c, 0.0, 0.0, s))
    }
    #[cfg(not(octolink_f32))]
    {
        nalgebra::UnitQuaternion::from_axis_angle(&Vec3::z_axis(), angle_rad)
    }
}

/// Rotation by `angle_rad` about the unit axis `axis` (Rodrigues).
pub fn rot_from_axis_angle(axis: &Vec3, angle_rad: Real) -> Mat3 {
    let k = hat(axis);
    Mat3::identity()
        + k * crate::fastmath::sin(angle_rad)
        + k * k * (1.0 - crate::fastmath::cos(angle_rad))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two quaternion constructors are nalgebra's within a few ulp of 1 (f32: fastmath's
    /// sine and cosine, within 2.5e-7; f64: nalgebra's own).
    #[test]
    fn roll_pitch_and_z_quaternions_are_nalgebras() {
        let tol = 16.0 * Real::EPSILON;
        for k in 0..200 {
            let a = (Real::from(k as u8) - 100.0) * 0.031;
            let ours = quat_from_roll_pitch(a, -0.5 * a);
            let theirs = nalgebra::UnitQuaternion::from_euler_angles(a, -0.5 * a, 0.0);
            assert!((ours.coords - theirs.coords).amax() <= tol, "{a}");
            let ours = quat_about_z(a);
            let theirs = nalgebra::UnitQuaternion::from_axis_angle(&Vec3::z_axis(), a);
            assert!((ours.coords - theirs.coords).amax() <= tol, "{a}");
        }
    }

    #[test]
    fn rotation_vector_quaternion_is_nalgebras_exponential() {
        // fastmath's sine and cosine are within 2.5e-7 of libm's in f32 (docs/embedded.md) and
        // are libm's in f64: the quaternions agree to a few ulp of 1.
        let tol = 16.0 * Real::EPSILON;
        for k in 0..200 {
            let s = Real::from(k as u8) - 100.0;
            for v in [
                Vec3::new(0.013 * s, -0.007 * s, 0.002 * s),
                Vec3::new(1e-6 * s, 0.0, -3e-7 * s),
                Vec3::new(0.03 * s, 0.02 * s, -0.05 * s),
            ] {
                let ours = quat_from_rotation_vector(&v);
                let theirs = nalgebra::UnitQuaternion::from_scaled_axis(v);
                let d = (ours.coords - theirs.coords).amax();
                assert!(d <= tol, "{v:?}: {d}");
            }
        }
        assert_eq!(
            quat_from_rotation_vector(&Vec3::zeros()),
            nalgebra::UnitQuaternion::identity()
        );
        let nan = quat_from_rotation_vector(&Vec3::new(Real::NAN, 0.0, 0.0));
        assert_eq!(nan, nalgebra::UnitQuaternion::identity());
    }

    /// Tolerance of the identities below: 1e-12 in f64 (as before), 64 eps = 7.6e-6 in f32.
    /// Derivation for f32: each identity is at most ~10 roundings of O(1) values (libm sin / cos /
    /// atan2 / asin within 1 ulp, 3-term products of the rotation matrix, a subtraction of up to
    /// 3 pi / 2 = 4.7 in `wrap_pi`): |error| <= 10 * 4.7 eps = 47 eps < 64 eps.
    const TOL: Real = if Real::EPSILON > 1e-10 {
        64.0 * Real::EPSILON
    } else {
        1e-12
    };
    /// Tolerance of the near-exact identities (hat * b = a x b, wrap_pi inside the range): 1e-15 in
    /// f64 as before, 8 eps in f32 (2 roundings of values up to 2.4).
    const TOL_EXACT: Real = if Real::EPSILON > 1e-10 {
        8.0 * Real::EPSILON
    } else {
        1e-15
    };

    #[test]
    fn wrap_pi_range_and_nan_rule() {
        let pi = PI;
        assert!((wrap_pi(3.0 * pi / 2.0) + pi / 2.0).abs() < TOL);
        assert!((wrap_pi(-3.0 * pi / 2.0) - pi / 2.0).abs() < TOL);
        assert!((wrap_pi(pi) - pi).abs() < TOL);
        assert!((wrap_pi(-pi) - pi).abs() < TOL);
        assert!((wrap_pi(0.1) - 0.1).abs() < TOL_EXACT);
        for k in -20..20 {
            let a = k as Real * 0.7;
            let w = wrap_pi(a);
            assert!(w > -PI - 1e-6 && w <= PI + 1e-6);
            assert!(ComplexField::abs(ComplexField::sin(w) - ComplexField::sin(a)) < 1e-4);
        }
        assert!(wrap_pi(Real::NAN).is_nan());
        assert!(wrap_pi(Real::INFINITY).is_nan());
    }

    #[test]
    fn yaw_of_is_the_euler_yaw() {
        let r = rot_from_euler_zyx(0.2, -0.4, 1.1);
        assert_eq!(yaw_of(&r), euler_zyx(&r).z);
    }

    #[test]
    fn hat_vee_roundtrip_and_cross() {
        let a = Vec3::new(0.3, -1.2, 2.0);
        let b = Vec3::new(-0.7, 0.1, 0.5);
        assert_eq!(vee(&hat(&a)), a);
        assert!((hat(&a) * b - a.cross(&b)).norm() < TOL_EXACT);
    }

    #[test]
    fn eta_trig_rotation_is_the_euler_rotation() {
        // One matrix formula, reached from the angles and from cached sin/cos pairs.
        let eta = Vec3::new(0.2, -0.4, 1.1);
        let r = rot_from_euler_zyx(eta.x, eta.y, eta.z);
        let trig = crate::control::eta_trig::EtaTrig::of_angles(&eta);
        assert!((trig.rotation() - r).norm() < TOL);
        assert!((trig.body_z_ned() - r.column(2)).norm() < TOL);
    }

    #[test]
    fn euler_roundtrip() {
        let r = rot_from_euler_zyx(0.2, -0.4, 1.1);
        let e = euler_zyx(&r);
        assert!((e - Vec3::new(0.2, -0.4, 1.1)).norm() < TOL);
        assert!((r.transpose() * r - Mat3::identity()).norm() < TOL);
    }

    #[test]
    fn attitude_error_of_small_rotation_is_the_angle() {
        let r = rot_from_axis_angle(&Vec3::x(), 0.01);
        let e = attitude_error(&Mat3::identity(), &r);
        assert!((e.norm() - libm_sin(0.01)).abs() < TOL);
        assert!(e.x > 0.0);
    }

    fn libm_sin(x: Real) -> Real {
        ComplexField::sin(x)
    }

    #[test]
    fn z_and_yaw_builds_level_attitude() {
        let r = rot_from_z_and_yaw(&Vec3::z(), 0.3).unwrap();
        assert!((r - rot_from_euler_zyx(0.0, 0.0, 0.3)).norm() < TOL);
        assert!(rot_from_z_and_yaw(&Vec3::x(), 0.0).is_none());
    }
}
