//! Octolink controller core.
//!
//! The "flight software" of Octolink: control allocation, reference generation, the control stack
//! ([`control`]: geometric SE(3) and RPY controllers, momentum-based wrench estimator), the
//! flight-mode commander, missions (feature `mission`), the geofence (`geofence`), the onboard
//! EKF (`ekf`), parameters, and [`vehicle::Vehicle`] tying them together. It is `#![no_std]`, allocates nothing, and never reads a clock:
//! callers pass `now`/`dt`. It knows nothing of MAVLink or sockets.
//!
//! Conventions (see `docs/architecture.md`): world frame NED (z down), body frame FRD, SI units.
//! `R` ("rot_frd_to_ned") maps body-frame vectors to world-frame vectors. Names carry frame and unit.
#![no_std]
#![forbid(unsafe_code)]

/// Scalar type of the core: `f32` in the `firmware-f32` package (built with `--cfg octolink_f32`
/// by its build script), see docs/scalar.md.
#[cfg(octolink_f32)]
pub type Real = f32;
/// Scalar type of the core: `f64` in the `firmware` package, see docs/scalar.md.
#[cfg(not(octolink_f32))]
pub type Real = f64;

/// A 3-vector of [`Real`]; the frame and unit are in the name of whatever holds it.
pub type Vec3 = nalgebra::Vector3<Real>;
/// A 3x3 matrix of [`Real`].
pub type Mat3 = nalgebra::Matrix3<Real>;

/// True if every component of `v` is finite (the one home of this check: commander inputs, the
/// RPY controllers, the EKF's GPS gate). Out of line in the opt-level "s" build (`octolink_size`).
#[cfg_attr(octolink_size, inline(never))]
pub fn vec3_finite(v: &Vec3) -> bool {
    v.iter().all(|c| c.is_finite())
}

/// The zero `R x C` matrix of [`Real`], usable in `const` items (nalgebra's `zeros()` is not a
/// `const fn`); the constructors of `Vehicle::empty` use it.
pub const fn const_zeros<const R: usize, const C: usize>() -> nalgebra::SMatrix<Real, R, C> {
    nalgebra::SMatrix::from_array_storage(nalgebra::ArrayStorage([[0.0; R]; C]))
}

/// The 3x3 identity of [`Real`], usable in `const` items.
pub const MAT3_IDENTITY: Mat3 = Mat3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);

/// Standard gravity used throughout, m/s^2 (the seed's g = 9.81).
pub const GRAVITY_M_S2: Real = 9.81;

pub mod airframe;
pub mod allocation;
pub mod commander;
pub mod control;
#[cfg(feature = "ekf")]
pub mod estimation;
/// Without the `ekf` feature the estimator is left out: only the pre-flight failure type the
/// commander's context names stays (never produced: the vehicle flies on the state it is given).
#[cfg(not(feature = "ekf"))]
pub mod estimation {
    mod fail;
    pub use fail::EstimatorFail;
}
pub mod fastmath;
pub mod geofence;
#[cfg(feature = "mission")]
pub mod mission;
pub mod params;
pub mod sensors;
pub mod so3;
pub mod state;
pub mod trajectory;
pub mod vehicle;
