//! Square root, sine and cosine for the per-tick path, cheap on a Cortex-M4F (docs/embedded.md).
//!
//! The Cortex-M4F FPU is single precision. libm's `sinf`/`cosf` reduce and evaluate in f64, which
//! that FPU does in software (about 1,100-1,200 instructions a call), and `libm::sqrtf` is a
//! bit-by-bit integer loop (Rust's `core` has no `f32::sqrt`, and without `unsafe` there is no
//! way to reach `vsqrt.f32`). In the f32 core ([`crate::Real`] = f32) [`sqrt`] and [`sin_cos`] use
//! the f32 versions below; in the f64 core they are libm's `sqrt` and `sin`/`cos`, bit for bit
//! what the core used before (the seed reproductions are unchanged).
//!
//! Error bounds (tested in this module against f64 libm):
//! - [`sqrt_f32`]: within 1 ulp of the correctly rounded square root, for every finite x >= 0;
//!   NaN for x < 0 or NaN, +inf for +inf.
//! - [`sin_cos_f32`]: absolute error <= 2.5e-7 (about 2 ulp of 1) for |x| <= 8192 rad; beyond
//!   that (never an attitude or heading) it falls back to libm.

use crate::Real;

/// `x` limited to `[lo, hi]`: `lo` below, `hi` above, `x` otherwise (NaN stays NaN), the same
/// result as `Real::clamp` for `lo <= hi`, without its assertion (a panic path with formatting in
/// the embedded build, docs/embedded.md). For `lo > hi` or a NaN bound (where `clamp` panics)
/// the result is `lo` or `hi`, never a panic. Any unit; the bounds carry the unit of `x`.
#[inline]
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
#[inline(always)]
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
#[inline(always)]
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

/// Square root of `x` (`x` >= 0; NaN below 0 or for NaN). f32 core: [`sqrt_f32`]; f64 core:
/// libm `sqrt`.
#[inline]
pub fn sqrt(x: Real) -> Real {
    #[cfg(octolink_f32)]
    {
        sqrt_f32(x)
    }
    #[cfg(not(octolink_f32))]
    {
        nalgebra::ComplexField::sqrt(x)
    }
}

/// (sin x, cos x), x in rad. f32 core: [`sin_cos_f32`]; f64 core: libm `sin` and `cos`.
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

/// [`sqrt`] of an `x` known to be finite (not infinite, not NaN; any sign): the same result,
/// with one compare instead of the full range test in the f32 core (the callers' `x` is
/// clamped into a finite box). Behind a non-finite `x` the f32 result is unspecified.
#[inline]
pub fn sqrt_of_finite(x: Real) -> Real {
    #[cfg(octolink_f32)]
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

/// Euclidean norm of a 3-vector with [`sqrt`].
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
/// scaled by 2^24 first.
#[inline]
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

/// (sin x, cos x) in f32 arithmetic: x reduced by k pi/2 (Cody-Waite, three parts of pi/2, exact
/// for |k| < 2^16), then Cephes' minimax polynomials of sinf/cosf on [-pi/4, pi/4]. Absolute
/// error <= 2.5e-7 for |x| <= 8192 rad; larger |x| go to libm; NaN or inf give NaN.
// Cephes' published coefficients, kept as printed (f32 rounds them).
#[allow(clippy::excessive_precision)]
pub fn sin_cos_f32(x: f32) -> (f32, f32) {
    if x.is_nan() || x.abs() > 8192.0 {
        if x.is_finite() {
            return nalgebra::ComplexField::sin_cos(x);
        }
        return (f32::NAN, f32::NAN);
    }
    const TWO_OVER_PI: f32 = core::f32::consts::FRAC_2_PI;
    // pi/2 = DP1 + DP2 + DP3; DP1 and DP2 have few significant bits, so k * DP1, k * DP2 are exact.
    const DP1: f32 = 1.570_312_5;
    const DP2: f32 = 4.837_512_969_970_703e-4;
    const DP3: f32 = 7.549_789_954_891_882e-8;
    let kf = round_half_away(x * TWO_OVER_PI);
    let r = ((x - kf * DP1) - kf * DP2) - kf * DP3;
    let z = r * r;
    let s = r + r * z * (-1.666_665_461_1e-1 + z * (8.332_160_873_6e-3 + z * -1.951_529_589_1e-4));
    let c = 1.0 - 0.5 * z
        + z * z
            * (4.166_664_568_298_827e-2
                + z * (-1.388_731_625_493_765e-3 + z * 2.443_315_711_809_948e-5));
    match (kf as i32) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// Nearest integer (halves away from zero) of |v| <= 2^23, as f32, without libm.
fn round_half_away(v: f32) -> f32 {
    let t = (v.abs() + 0.5) as i32 as f32;
    if v < 0.0 {
        -t
    } else {
        t
    }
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
    fn sin_cos_f32_error_bound() {
        let mut worst: f64 = 0.0;
        let n = 2_000_000;
        for i in 0..=n {
            let x = (-8192.0 + 16384.0 * i as f64 / n as f64) as f32;
            let (s, c) = sin_cos_f32(x);
            let xd = x as f64;
            worst = worst
                .max((s as f64 - xd.sin()).abs())
                .max((c as f64 - xd.cos()).abs());
        }
        // Densely where attitudes and headings live.
        for i in 0..=n {
            let x = (-7.0 + 14.0 * i as f64 / n as f64) as f32;
            let (s, c) = sin_cos_f32(x);
            let xd = x as f64;
            worst = worst
                .max((s as f64 - xd.sin()).abs())
                .max((c as f64 - xd.cos()).abs());
        }
        assert!(worst <= 2.5e-7, "worst {worst}");
        assert_eq!(sin_cos_f32(0.0), (0.0, 1.0));
        let (s, c) = sin_cos_f32(1e6);
        assert!((s as f64 - 1e6f64.sin()).abs() < 1e-6 && (c as f64 - 1e6f64.cos()).abs() < 1e-6);
        assert!(sin_cos_f32(f32::NAN).0.is_nan() && sin_cos_f32(f32::INFINITY).1.is_nan());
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
