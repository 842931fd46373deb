//! Square root and trigonometry for the core, cheap on a Cortex-M4F, with no libm in the f32
//! core (docs/embedded.md, "Cheap maths" and "Flash (H14k)").
//!
//! The Cortex-M4F FPU is single precision. libm's `sinf`/`cosf`/`tanf` reduce and evaluate in
//! f64, which that FPU does in software (about 1,100-1,600 instructions a call), and
//! `libm::sqrtf` is a bit-by-bit integer loop (Rust's `core` has no `f32::sqrt`, and without
//! `unsafe` there is no way to reach `vsqrt.f32`). In the f32 core ([`crate::Real`] = f32)
//! [`sqrt`], [`sin_cos`], [`sin`], [`cos`], [`tan`], [`atan2`], [`atan`], [`asin`], [`acos`] use
//! the f32 versions here and in `trig`; in the f64 core they are libm's (through nalgebra), bit
//! for bit what the core used before (the seed reproductions and the SITL are unchanged).
//!
//! Error bounds (tested against f64 libm, in both packages):
//! - [`sqrt_f32`]: within 1 ulp of the correctly rounded square root, for every finite x >= 0;
//!   NaN for x < 0 or NaN, +inf for +inf.
//! - the trigonometry: `trig`'s module documentation ([`sin_cos_f32`] within 2.5e-7 for
//!   |x| <= 8192 rad, [`atan2_f32`] within 3e-7 rad, [`asin_f32`] / [`acos_f32`] within 4e-7
//!   rad, [`tan_f32`] within 1e-6 relative for |x| <= 1.5 rad).

use crate::Real;

mod trig;
pub use trig::{acos_f32, asin_f32, atan2_f32, rem_2pi_f32, sin_cos_f32, tan_f32};

/// `x` limited to `[lo, hi]`: `lo` below, `hi` above, `x` otherwise (NaN stays NaN), the same
/// result as `Real::clamp` for `lo <= hi`, without its assertion (a panic path with formatting in
/// the embedded build, docs/embedded.md). For `lo > hi` or a NaN bound (where `clamp` panics)
/// the result is `lo` or `hi`, never a panic. Any unit; the bounds carry the unit of `x`.
#[cfg_attr(not(octolink_size), inline)]
#[cfg_attr(octolink_size, inline(never))]
pub fn clamp(x: Real, lo: Real, hi: Real) -> Real {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// The larger of `a` and `b`, with `Real::max`'s NaN rule (a NaN argument gives the other one).
/// f32 core: two compares inline (on thumbv7em `f32::max` is a call to compiler_builtins'
/// `fmaxf`, which makes the caller save its FPU registers around it); f64 core: `Real::max`
/// itself, so the f64 results are unchanged. Any unit.
#[cfg_attr(not(octolink_size), inline(always))]
#[cfg_attr(octolink_size, inline(never))]
pub fn max(a: Real, b: Real) -> Real {
    #[cfg(octolink_f32)]
    {
        if a < b || a.is_nan() {
            b
        } else {
            a
        }
    }
    #[cfg(not(octolink_f32))]
    {
        a.max(b)
    }
}

/// The smaller of `a` and `b`, with `Real::min`'s NaN rule (a NaN argument gives the other one);
/// see [`max`]. Any unit.
#[cfg_attr(not(octolink_size), inline(always))]
#[cfg_attr(octolink_size, inline(never))]
pub fn min(a: Real, b: Real) -> Real {
    #[cfg(octolink_f32)]
    {
        if b < a || a.is_nan() {
            b
        } else {
            a
        }
    }
    #[cfg(not(octolink_f32))]
    {
        a.min(b)
    }
}

/// Square root of `x` (`x` >= 0; NaN below 0 or for NaN). f32 core: [`sqrt_f32`]'s value, its
/// usual cases (a normal, finite, positive x: three Newton steps; +-0) inlined at the call site
/// and the rest a call; f64 core: libm `sqrt`. For the per-tick roots; [`FastNorm`] is the plain call.
#[inline]
pub fn sqrt(x: Real) -> Real {
    #[cfg(all(octolink_f32, octolink_size))]
    {
        sqrt_f32(x)
    }
    #[cfg(all(octolink_f32, not(octolink_size)))]
    {
        if (f32::MIN_POSITIVE..f32::INFINITY).contains(&x) {
            heron3(x)
        } else if x == 0.0 {
            // +-0 (a zero vector's norm, frequent in a hover): sqrt(+-0) = +-0, no call.
            x
        } else {
            sqrt_f32(x)
        }
    }
    #[cfg(not(octolink_f32))]
    {
        nalgebra::ComplexField::sqrt(x)
    }
}

/// [`sqrt`] as a plain call in the f32 core ([`sqrt_f32`], nothing inlined): for the roots off
/// the step's path (a mode's set-up, the EKF's alignment, mission checks), where the inlined
/// Newton steps would only cost flash. f64 core: libm `sqrt`.
#[inline]
pub fn sqrt_cold(x: Real) -> Real {
    #[cfg(octolink_f32)]
    {
        sqrt_f32(x)
    }
    #[cfg(not(octolink_f32))]
    {
        nalgebra::ComplexField::sqrt(x)
    }
}

/// (sin x, cos x), x in rad (any finite x). f32 core: [`sin_cos_f32`]; f64 core: libm `sin` and
/// `cos`.
#[inline]
pub fn sin_cos(x_rad: Real) -> (Real, Real) {
    #[cfg(octolink_f32)]
    {
        sin_cos_f32(x_rad)
    }
    #[cfg(not(octolink_f32))]
    {
        (
            nalgebra::ComplexField::sin(x_rad),
            nalgebra::ComplexField::cos(x_rad),
        )
    }
}

/// Defines a `Real` function of one argument: the f32 function in the f32 core, nalgebra's (libm)
/// in the f64 core (bit for bit what the f64 core used before).
macro_rules! real_fn {
    ($(#[$doc:meta])* $name:ident, $f32:expr, $f64:path) => {
        $(#[$doc])*
        #[inline]
        pub fn $name(x: Real) -> Real {
            #[cfg(octolink_f32)]
            {
                $f32(x)
            }
            #[cfg(not(octolink_f32))]
            {
                $f64(x)
            }
        }
    };
}

real_fn!(
    /// sin x, x in rad (any finite x). f32 core: [`sin_cos_f32`]'s sine; f64 core: libm `sin`.
    sin,
    |x| sin_cos_f32(x).0,
    nalgebra::ComplexField::sin
);
real_fn!(
    /// cos x, x in rad (any finite x). f32 core: [`sin_cos_f32`]'s cosine; f64 core: libm `cos`.
    cos,
    |x| sin_cos_f32(x).1,
    nalgebra::ComplexField::cos
);
real_fn!(
    /// tan x, x in rad. f32 core: [`tan_f32`]; f64 core: libm `tan`.
    tan,
    tan_f32,
    nalgebra::ComplexField::tan
);
real_fn!(
    /// asin x, rad in [-pi/2, pi/2] (NaN for |x| > 1). f32 core: [`asin_f32`]; f64 core: libm.
    asin,
    asin_f32,
    nalgebra::ComplexField::asin
);
real_fn!(
    /// acos x, rad in [0, pi] (NaN for |x| > 1). f32 core: [`acos_f32`]; f64 core: libm.
    acos,
    acos_f32,
    nalgebra::ComplexField::acos
);

/// atan2(y, x), rad in [-pi, pi] (C's signed zeros). f32 core: [`atan2_f32`]; f64 core: libm.
#[inline]
pub fn atan2(y: Real, x: Real) -> Real {
    #[cfg(octolink_f32)]
    {
        atan2_f32(y, x)
    }
    #[cfg(not(octolink_f32))]
    {
        nalgebra::RealField::atan2(y, x)
    }
}

/// atan x, rad in (-pi/2, pi/2): [`atan2`]`(x, 1)` in the f32 core (the same value within its
/// bound); libm `atan` in the f64 core.
#[inline]
pub fn atan(x: Real) -> Real {
    #[cfg(octolink_f32)]
    {
        atan2_f32(x, 1.0)
    }
    #[cfg(not(octolink_f32))]
    {
        nalgebra::ComplexField::atan(x)
    }
}

/// [`sqrt`] of an `x` known to be finite (not infinite, not NaN; any sign): the same result,
/// with one compare instead of the full range test in the f32 core (the callers' `x` is
/// clamped into a finite box). Behind a non-finite `x` the f32 result is unspecified.
#[inline]
pub fn sqrt_of_finite(x: Real) -> Real {
    #[cfg(all(octolink_f32, octolink_size))]
    {
        sqrt_f32(x)
    }
    #[cfg(all(octolink_f32, not(octolink_size)))]
    {
        if x >= f32::MIN_POSITIVE {
            heron3(x)
        } else {
            sqrt_f32(x)
        }
    }
    #[cfg(not(octolink_f32))]
    {
        nalgebra::ComplexField::sqrt(x)
    }
}

/// nalgebra's `norm` without libm: the Euclidean norm (Frobenius for a matrix) of any vector,
/// matrix or view of [`Real`], in its unit. f32 core: a call of [`sqrt_f32`] (the sites that were
/// libm `sqrtf` calls; [`norm2`], [`norm3`] inline the usual case for the per-tick norms); f64
/// core: the same value as nalgebra's `norm` (which is `sqrt(norm_squared)`).
pub trait FastNorm {
    /// The Euclidean norm, in the unit of the entries.
    fn fast_norm(&self) -> Real;
}

impl<R: nalgebra::Dim, C: nalgebra::Dim, S: nalgebra::storage::Storage<Real, R, C>> FastNorm
    for nalgebra::Matrix<Real, R, C, S>
{
    #[inline]
    fn fast_norm(&self) -> Real {
        sqrt_cold(self.norm_squared())
    }
}

/// Euclidean norm of a 3-vector with [`sqrt`] (the usual case inlined; per-tick norms).
#[inline]
pub fn norm3(v: &crate::Vec3) -> Real {
    sqrt(v.norm_squared())
}

/// Euclidean norm of a 2-vector with [`sqrt`] (f64: the same value as nalgebra's `norm`).
#[inline]
pub fn norm2(v: &nalgebra::Vector2<Real>) -> Real {
    sqrt(v.norm_squared())
}

/// Square root in f32 arithmetic only: an initial guess from the exponent bits, then three Newton
/// (Heron) steps `y <- (y + x / y) / 2`; within 1 ulp (module documentation). Subnormal inputs are
/// scaled by 2^24 first. Out of line (docs/embedded.md, "Flash (H14k)": inlined at every
/// root it was ~16 kB of the opt-3 image); [`sqrt`], [`norm2`], [`norm3`] and
/// [`sqrt_of_finite`] inline its usual case for the per-tick roots.
#[inline(never)]
pub fn sqrt_f32(x: f32) -> f32 {
    // The usual case first, with one range test (false for NaN): a normal, finite, positive x.
    if (f32::MIN_POSITIVE..f32::INFINITY).contains(&x) {
        return heron3(x);
    }
    if x.is_nan() || x < 0.0 {
        return f32::NAN;
    }
    if x == 0.0 || x == f32::INFINITY {
        return x;
    }
    // Subnormal: 2^24 x is normal; sqrt(2^-24) = 2^-12.
    heron3(x * 16_777_216.0) * (1.0 / 4096.0)
}

/// sqrt of a normal, finite, positive `x`: halving the biased exponent (relative error of the
/// guess < 4 %), then three Newton (Heron) steps.
#[inline(always)]
fn heron3(x: f32) -> f32 {
    let mut y = f32::from_bits(0x1fbd_1df5 + (x.to_bits() >> 1));
    y = 0.5 * (y + x / y);
    y = 0.5 * (y + x / y);
    0.5 * (y + x / y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in ulps between two positive finite f32.
    fn ulps(a: f32, b: f32) -> u32 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs() as u32
    }

    #[test]
    fn sqrt_f32_is_within_one_ulp() {
        // Every exponent, many mantissas (about 4 M values), subnormals included.
        let mut bits: u32 = 1;
        let mut worst = 0;
        while bits < 0x7f80_0000 {
            let x = f32::from_bits(bits);
            let exact = (x as f64).sqrt() as f32;
            worst = worst.max(ulps(sqrt_f32(x), exact));
            bits += 509;
        }
        assert!(worst <= 1, "worst {worst} ulp");
        assert_eq!(sqrt_f32(0.0), 0.0);
        assert_eq!(sqrt_f32(4.0), 2.0);
        assert_eq!(sqrt_f32(f32::INFINITY), f32::INFINITY);
        assert!(sqrt_f32(-1.0).is_nan() && sqrt_f32(f32::NAN).is_nan());
    }

    #[test]
    fn clamp_is_real_clamp_without_the_panic() {
        let xs = [
            -3.0,
            -1.0,
            -0.5,
            0.0,
            0.5,
            1.0,
            3.0,
            Real::INFINITY,
            -Real::INFINITY,
        ];
        for &x in &xs {
            for &(lo, hi) in &[(-1.0, 1.0), (0.0, 0.0), (-2.0, -1.0)] {
                assert_eq!(clamp(x, lo, hi), x.clamp(lo, hi), "x {x} in [{lo}, {hi}]");
            }
        }
        assert!(clamp(Real::NAN, -1.0, 1.0).is_nan());
        // Where Real::clamp panics: a bound, never a panic.
        assert_eq!(clamp(0.0, 1.0, -1.0), 1.0);
        assert_eq!(clamp(5.0, 1.0, -1.0), -1.0);
        assert_eq!(clamp(0.0, Real::NAN, 1.0), 0.0);
    }
    /// `max`/`min` give `Real::max`/`Real::min`'s values, the NaN rule included (H14g).
    #[test]
    fn max_min_are_real_max_min() {
        let xs = [
            -3.0,
            -0.5,
            0.0,
            0.5,
            3.0,
            Real::INFINITY,
            -Real::INFINITY,
            Real::NAN,
        ];
        let same = |a: Real, b: Real| (a.is_nan() && b.is_nan()) || a == b;
        for &a in &xs {
            for &b in &xs {
                assert!(same(max(a, b), a.max(b)), "max({a}, {b})");
                assert!(same(min(a, b), a.min(b)), "min({a}, {b})");
            }
        }
    }

    /// `sqrt_of_finite` is `sqrt` for every finite x (normal, subnormal, zero, negative).
    #[test]
    fn sqrt_of_finite_is_sqrt_for_finite_x() {
        let xs = [
            0.0,
            -0.0,
            -1.0,
            Real::MIN_POSITIVE,
            Real::MIN_POSITIVE / 8.0,
            1e-30,
            0.25,
            2.0,
            1e30,
            Real::MAX,
        ];
        for &x in &xs {
            let (a, b) = (sqrt_of_finite(x), sqrt(x));
            assert!(
                (a.is_nan() && b.is_nan()) || a.to_bits() == b.to_bits(),
                "{x}"
            );
        }
        let mut x: Real = 1e-3;
        while x < 1e6 {
            assert_eq!(sqrt_of_finite(x).to_bits(), sqrt(x).to_bits(), "{x}");
            x *= 1.37;
        }
    }
}
