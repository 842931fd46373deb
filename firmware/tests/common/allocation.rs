//! Helpers of the allocation tests: the airframes under test, full-scale tolerances, and the
//! invariants every allocation must satisfy.

use firmware::airframe::{Airframe, MAX_ROTORS};
use firmware::allocation::{Allocation, Allocator};
use firmware::state::Wrench;
use firmware::Real;
use nalgebra::{SVector, Vector4};
use proptest::prelude::*;

/// Relative tolerance (to full scale) for "exact": 1e-9 in f64.
pub const TOL: Real = if (1e3 * Real::EPSILON) > 1e-9 {
    1e3 * Real::EPSILON
} else {
    1e-9
};

/// The airframes under test: presets with w_min = 0, and the same geometry with w_min > 0 so that
/// the lower limit is a real constraint.
pub fn airframe(index: usize) -> Airframe {
    let af = match index % 3 {
        0 => Airframe::quad_x(),
        1 => Airframe::hexa_x(),
        _ => Airframe::octo_x(0.25, 5.84e-6, 0.06 * 5.84e-6).expect("valid octo-x"),
    };
    if index < 3 {
        af
    } else {
        Airframe::new(af.rotors(), 150.0, af.omega_max_rad_s).expect("valid airframe")
    }
}

pub const AIRFRAMES: usize = 6;

/// Largest |component| each wrench row can reach (sum of |G_kj| u_max): the full scale that
/// tolerances are relative to.
pub fn full_scale(alloc: &Allocator) -> Vector4<Real> {
    let g = alloc.effectiveness();
    let w = alloc.airframe().omega_max_rad_s;
    Vector4::from_fn(|k, _| (0..MAX_ROTORS).map(|j| g[(k, j)].abs()).sum::<Real>() * w * w)
}

pub fn assert_close(got: &Wrench, want: &Wrench, scale: &Vector4<Real>, what: &str) {
    let (g, w) = (got.as_vector(), want.as_vector());
    for k in 0..4 {
        assert!(
            (g[k] - w[k]).abs() <= TOL * scale[k],
            "{what}: component {k}: got {:e}, want {:e} (diff {:e}, scale {:e})",
            g[k],
            w[k],
            g[k] - w[k],
            scale[k]
        );
    }
}

/// Invariants that hold for every request: speeds within limits, unused slots 0, produced and
/// unallocated consistent with the speeds, all finite.
pub fn assert_well_formed(alloc: &Allocator, desired: &Wrench, out: &Allocation) {
    let af = alloc.airframe();
    let n = af.rotor_count();
    for (i, w) in out.omega_rad_s.iter().enumerate() {
        if i < n {
            assert!(
                *w >= af.omega_min_rad_s && *w <= af.omega_max_rad_s,
                "rotor {i}: {w} outside [{}, {}]",
                af.omega_min_rad_s,
                af.omega_max_rad_s
            );
        } else {
            assert_eq!(*w, 0.0, "unused slot {i}");
        }
    }
    assert_eq!(out.produced, alloc.wrench_of(&out.omega_rad_s));
    let (d, p, u) = (
        desired.as_vector(),
        out.produced.as_vector(),
        out.unallocated.as_vector(),
    );
    for k in 0..4 {
        assert!(
            p[k].is_finite() && u[k].is_finite(),
            "non-finite output {out:?}"
        );
        if d[k].is_finite() {
            assert_eq!(u[k], d[k] - p[k], "unallocated component {k}");
        }
    }
}

/// True if speed `w` is on the limit `limit`, compared in u = w^2 (sqrt amplifies rounding near 0).
pub fn on(w: Real, limit: Real, af: &Airframe) -> bool {
    (w * w - limit * limit).abs() <= TOL * af.omega_max_rad_s * af.omega_max_rad_s
}

pub fn wrench(v: Vector4<Real>) -> Wrench {
    Wrench::from_vector(&v)
}

/// G u for u = w^2 given as fractions of [u_min, u_max] per rotor.
pub fn wrench_from_fractions(alloc: &Allocator, frac: &[Real; MAX_ROTORS]) -> Wrench {
    let af = alloc.airframe();
    let (lo, hi) = (
        af.omega_min_rad_s * af.omega_min_rad_s,
        af.omega_max_rad_s * af.omega_max_rad_s,
    );
    let mut u = SVector::<Real, MAX_ROTORS>::zeros();
    for i in 0..af.rotor_count() {
        u[i] = lo + frac[i] * (hi - lo);
    }
    Wrench::from_vector(&(alloc.effectiveness() * u))
}

/// True if the min-norm solution of `w` is within the limits (strictly, by a margin of `margin`
/// of the range).
pub fn min_norm_inside(alloc: &Allocator, w: &Wrench, margin: Real) -> bool {
    let af = alloc.airframe();
    let (lo, hi) = (
        af.omega_min_rad_s * af.omega_min_rad_s,
        af.omega_max_rad_s * af.omega_max_rad_s,
    );
    let u = alloc.pseudo_inverse() * w.as_vector();
    let m = margin * (hi - lo);
    (0..af.rotor_count()).all(|i| u[i] >= lo + m && u[i] <= hi - m)
}

pub fn fractions() -> impl Strategy<Value = [Real; MAX_ROTORS]> {
    prop::array::uniform12(0.0..=1.0 as Real)
}
