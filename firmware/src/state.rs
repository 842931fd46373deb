//! Vehicle state and wrench types shared by controllers, estimator and allocation.

use crate::{Mat3, Real, Vec3};

/// Rigid-body state as the controller sees it (ground truth in SITL).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleState {
    /// Position of the centre of mass in the world frame, NED, m.
    pub pos_ned_m: Vec3,
    /// Velocity of the centre of mass in the world frame, NED, m/s.
    pub vel_ned_m_s: Vec3,
    /// Attitude R_b: maps FRD body vectors to NED world vectors (orthonormal, det +1).
    pub rot_frd_to_ned: Mat3,
    /// Angular velocity of the body relative to the world, in body axes FRD, rad/s.
    pub rate_frd_rad_s: Vec3,
}

impl VehicleState {
    /// At rest at `pos_ned_m`, level, facing north.
    pub const fn at_rest(pos_ned_m: Vec3) -> Self {
        Self {
            pos_ned_m,
            vel_ned_m_s: crate::const_zeros(),
            rot_frd_to_ned: crate::MAT3_IDENTITY,
            rate_frd_rad_s: crate::const_zeros(),
        }
    }
}

/// Collective thrust and body torque: the 4 inputs a co-planar multirotor really has (seed eq. 2).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    /// Total thrust u_T along body -z (upwards for a level vehicle), N, >= 0 when feasible.
    pub thrust_n: Real,
    /// Torque about the body axes FRD, N m (tau_z > 0 turns the nose right, clockwise seen from above).
    pub torque_frd_nm: Vec3,
}

impl Wrench {
    /// No thrust, no torque (the `Default`, as a `const`).
    pub const ZERO: Self = Self {
        thrust_n: 0.0,
        torque_frd_nm: crate::const_zeros(),
    };

    /// The wrench as the column [u_T, tau_x, tau_y, tau_z] of seed eq. (2).
    pub fn as_vector(&self) -> nalgebra::Vector4<Real> {
        nalgebra::Vector4::new(
            self.thrust_n,
            self.torque_frd_nm.x,
            self.torque_frd_nm.y,
            self.torque_frd_nm.z,
        )
    }
    /// Inverse of [`Wrench::as_vector`].
    pub fn from_vector(v: &nalgebra::Vector4<Real>) -> Self {
        Self {
            thrust_n: v[0],
            torque_frd_nm: Vec3::new(v[1], v[2], v[3]),
        }
    }
}
