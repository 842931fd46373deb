//! The sines and cosines of the ZYX angles eta = [phi, theta, psi], computed once per sample,
//! and the RPY matrices of [`crate::control::rpy`] built from them (seed eq. 13, 17, 28-36).
//!
//! The estimator used to call sin/cos about 32 times per tick on these three angles; now one
//! [`EtaTrig`] is formed per sample and every matrix of that sample reads it. Taken from a
//! rotation matrix ([`EtaTrig::of_rotation`]) it needs no trigonometry at all: for
//! R = Rz(psi) Ry(theta) Rx(phi) with theta in [-pi/2, pi/2],
//!
//! ```text
//!   sin theta = -R31,   cos theta = hypot(R32, R33) >= 0,
//!   (cos phi, sin phi) = (R33, R32) / cos theta,   (cos psi, sin psi) = (R11, R21) / hypot(R11, R21),
//! ```
//!
//! which are the sines and cosines of the angles [`crate::so3::euler_zyx`] returns (asin and
//! atan2 of the same entries), equal to them within a few rounding errors of the scalar.

use crate::fastmath::{sin_cos, sqrt};
use crate::so3::hat;
use crate::{Mat3, Real, Vec3};

/// sin and cos of roll phi, pitch theta and yaw psi (ZYX, rad), each in [-1, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EtaTrig {
    /// sin(phi).
    pub sin_roll: Real,
    /// cos(phi).
    pub cos_roll: Real,
    /// sin(theta).
    pub sin_pitch: Real,
    /// cos(theta), >= 0 for theta in [-pi/2, pi/2].
    pub cos_pitch: Real,
    /// sin(psi).
    pub sin_yaw: Real,
    /// cos(psi).
    pub cos_yaw: Real,
}

impl EtaTrig {
    /// Of the angles eta = [phi, theta, psi], rad (one sin and one cos per angle).
    #[cfg_attr(octolink_size, inline(never))]
    pub fn of_angles(eta_rad: &Vec3) -> Self {
        let (sin_roll, cos_roll) = sin_cos(eta_rad.x);
        let (sin_pitch, cos_pitch) = sin_cos(eta_rad.y);
        let (sin_yaw, cos_yaw) = sin_cos(eta_rad.z);
        Self {
            sin_roll,
            cos_roll,
            sin_pitch,
            cos_pitch,
            sin_yaw,
            cos_yaw,
        }
    }

    /// Of the ZYX angles of the rotation `rot` (FRD -> NED, orthonormal), without trigonometry
    /// (module documentation). At the singularity (cos theta = 0) roll is taken as 0, as
    /// `atan2(0, 0) = 0` in [`crate::so3::euler_zyx`]. Non-finite entries give non-finite values.
    pub fn of_rotation(rot: &Mat3) -> Self {
        let sin_pitch = (-rot.m31).clamp(-1.0, 1.0);
        let cos_pitch = sqrt(rot.m32 * rot.m32 + rot.m33 * rot.m33);
        let (sin_roll, cos_roll) = unit_or_x(rot.m32, rot.m33, cos_pitch);
        let h = sqrt(rot.m11 * rot.m11 + rot.m21 * rot.m21);
        let (sin_yaw, cos_yaw) = unit_or_x(rot.m21, rot.m11, h);
        Self {
            sin_roll,
            cos_roll,
            sin_pitch,
            cos_pitch,
            sin_yaw,
            cos_yaw,
        }
    }

    /// The ZYX angles [phi, theta, psi] of `rot`, rad, with this value `EtaTrig::of_rotation(rot)`:
    /// [`crate::so3::euler_zyx`] but pitch as atan2(-R31, cos theta) instead of asin(-R31) (the same
    /// angle within rounding, better conditioned near +-pi/2, and a libm `asinf` is ~700
    /// instructions on a Cortex-M4F, `atan2f` ~100).
    pub fn angles(&self, rot: &Mat3) -> Vec3 {
        let roll = crate::fastmath::atan2(rot.m32, rot.m33);
        Vec3::new(roll, self.pitch_rad(), crate::so3::yaw_of(rot))
    }

    /// theta = atan2(sin theta, cos theta), rad, in [-pi/2, pi/2] when cos theta >= 0 (the pitch
    /// of [`Self::angles`]).
    pub fn pitch_rad(&self) -> Real {
        crate::fastmath::atan2(self.sin_pitch, self.cos_pitch)
    }

    /// [phi, theta, psi] = atan2 of each (sin, cos) pair, rad: eta wrapped into (-pi, pi]
    /// (within rounding of the angles the values were formed from).
    pub fn angles_of_pairs(&self) -> Vec3 {
        Vec3::new(
            crate::fastmath::atan2(self.sin_roll, self.cos_roll),
            self.pitch_rad(),
            crate::fastmath::atan2(self.sin_yaw, self.cos_yaw),
        )
    }

    /// All six values finite.
    pub fn is_finite(&self) -> bool {
        [
            self.sin_roll,
            self.cos_roll,
            self.sin_pitch,
            self.cos_pitch,
            self.sin_yaw,
            self.cos_yaw,
        ]
        .iter()
        .all(|x| x.is_finite())
    }

    /// R = Rz(psi) Ry(theta) Rx(phi), FRD -> NED ([`crate::so3::rot_from_sin_cos_zyx`]).
    pub fn rotation(&self) -> Mat3 {
        crate::so3::rot_from_sin_cos_zyx(
            (self.sin_roll, self.cos_roll),
            (self.sin_pitch, self.cos_pitch),
            (self.sin_yaw, self.cos_yaw),
        )
    }

    /// R e3: the body z axis (down) in NED, the third column of [`Self::rotation`].
    pub fn body_z_ned(&self) -> Vec3 {
        let (sr, cr) = (self.sin_roll, self.cos_roll);
        let (sp, cp) = (self.sin_pitch, self.cos_pitch);
        let (sy, cy) = (self.sin_yaw, self.cos_yaw);
        Vec3::new(cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr)
    }

    /// Q(eta), `w_b = Q eta_dot` ([`crate::control::rpy::q_matrix`]).
    pub fn q(&self) -> Mat3 {
        let (sf, cf) = (self.sin_roll, self.cos_roll);
        let (st, ct) = (self.sin_pitch, self.cos_pitch);
        Mat3::new(1.0, 0.0, -st, 0.0, cf, ct * sf, 0.0, -sf, ct * cf)
    }

    /// dQ/dt along `eta_dot_rad_s`, 1/s ([`crate::control::rpy::q_dot_matrix`]).
    #[cfg_attr(octolink_size, inline(never))]
    pub fn q_dot(&self, eta_dot_rad_s: &Vec3) -> Mat3 {
        let (sf, cf) = (self.sin_roll, self.cos_roll);
        let (st, ct) = (self.sin_pitch, self.cos_pitch);
        let (fd, td) = (eta_dot_rad_s.x, eta_dot_rad_s.y);
        Mat3::new(
            0.0,
            0.0,
            -ct * td,
            0.0,
            -sf * fd,
            -st * sf * td + ct * cf * fd,
            0.0,
            -cf * fd,
            -st * cf * td - ct * sf * fd,
        )
    }

    /// Q(eta)^-1 without the singularity check (the caller has checked |cos theta|).
    pub(crate) fn q_inverse_unchecked(&self) -> Mat3 {
        let (sf, cf) = (self.sin_roll, self.cos_roll);
        let (st, ct) = (self.sin_pitch, self.cos_pitch);
        let tt = st / ct;
        Mat3::new(1.0, sf * tt, cf * tt, 0.0, cf, -sf, 0.0, sf / ct, cf / ct)
    }

    /// M(eta) = Q^T I_b Q, kg m^2 ([`crate::control::rpy::inertia_matrix`]).
    pub fn inertia_matrix(&self, inertia_frd_kgm2: &Mat3) -> Mat3 {
        let q = self.q();
        q.transpose() * inertia_frd_kgm2 * q
    }

    /// M(eta) v = Q^T (I_b (Q v)) (kg m^2 times the unit of `v`): matrix-vector products only,
    /// without M itself ([`Self::inertia_matrix`]; equal within rounding).
    pub fn inertia_times(&self, inertia_frd_kgm2: &Mat3, v: &Vec3) -> Vec3 {
        let q = self.q();
        q.tr_mul(&(inertia_frd_kgm2 * (q * v)))
    }

    /// C(eta, eta_dot) v = Q^T (I_b (Q_dot v) + (Q v) x (I_b w)), w = Q eta_dot (kg m^2/s
    /// times the unit of `v`), from C = Q^T I_b Q_dot - Q^T S(I_b w) Q and S(a) b = a x b:
    /// matrix-vector products only, without C itself ([`Self::coriolis_matrix`]; equal within
    /// rounding). The RPY controllers' C eta_dot and C eta_dot_r (seed eq. 14, 25).
    pub fn coriolis_times(&self, eta_dot_rad_s: &Vec3, inertia_frd_kgm2: &Mat3, v: &Vec3) -> Vec3 {
        let q = self.q();
        let iw = inertia_frd_kgm2 * (q * eta_dot_rad_s);
        let a = inertia_frd_kgm2 * (self.q_dot(eta_dot_rad_s) * v) + (q * v).cross(&iw);
        q.tr_mul(&a)
    }

    /// C(eta, eta_dot) = Q^T I_b Q_dot - Q^T S(I_b Q eta_dot) Q, kg m^2/s
    /// ([`crate::control::rpy::coriolis_matrix`]), as Q^T (I_b Q_dot - S(I_b w) Q) with w = Q
    /// eta_dot: Q^T factored out, three 3x3 products instead of four (H14o; equal within rounding).
    pub fn coriolis_matrix(&self, eta_dot_rad_s: &Vec3, inertia_frd_kgm2: &Mat3) -> Mat3 {
        let q = self.q();
        let qd = self.q_dot(eta_dot_rad_s);
        let w = q * eta_dot_rad_s;
        q.tr_mul(&(inertia_frd_kgm2 * qd - hat(&(inertia_frd_kgm2 * w)) * q))
    }
}

/// (y, x) / h, or (0, 1) when h is 0 (the angle atan2(0, 0) = 0).
fn unit_or_x(y: Real, x: Real, h: Real) -> (Real, Real) {
    if h > 0.0 {
        (y / h, x / h)
    } else if h == 0.0 {
        (0.0, 1.0)
    } else {
        // NaN
        (h, h)
    }
}
