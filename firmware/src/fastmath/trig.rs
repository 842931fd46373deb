//! Trigonometry in f32 arithmetic only: the f32 core's sine, cosine, tangent, arc tangent, arc
//! sine, arc cosine and reduction modulo 2 pi, so that the embedded build links no libm (whose
//! `sinf`/`cosf`/`tanf`/`asinf` reduce or evaluate in f64, software on a Cortex-M4F, and whose
//! `rem_pio2f` alone is ~3.9 kB; docs/embedded.md, "Flash (H14k)").
//!
//! Error bounds (each tested below against f64 libm, in every build of the crate):
//! - [`sin_cos_f32`]: absolute error <= 2.5e-7 for |x| <= 8192 rad; beyond, the angle is first
//!   reduced by [`rem_2pi_f32`], which adds at most 2 ulp of x (the input's own spacing, >= 2^-10
//!   rad there; no attitude or heading is that large, a hostile parameter may be).
//! - [`rem_2pi_f32`]: x - 2 pi k within 4e-7 rad (|x| <= 32,768 rad), within 2 ulp of x beyond.
//! - [`atan2_f32`]: absolute error <= 3e-7 rad (1.25 ulp of pi) for all finite (y, x); the signed zeros and
//!   infinities of C's `atan2`; NaN in, NaN out.
//! - [`asin_f32`], [`acos_f32`]: absolute error <= 4e-7 rad on [-1, 1]; NaN outside.
//! - [`tan_f32`]: relative error <= 1e-6 for |x| <= 1.5 rad (tilt limits), s / c of
//!   [`sin_cos_f32`] everywhere.

use core::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// Magnitude below which [`sin_cos_f32`] reduces directly by pi/2 (|k| < 2^13 there).
const SIN_COS_DIRECT_MAX_RAD: f32 = 8192.0;
/// Magnitude below which [`rem_2pi_f32`] reduces in one Cody-Waite step (|k| <= 5,216 < 2^13).
const REM_2PI_DIRECT_MAX_RAD: f32 = 32_768.0;
// pi/2 = DP1 + DP2 + DP3 (Cephes); DP1 and DP2 have few significant bits, so k * DP1, k * DP2
// are exact for |k| < 2^13 (k in units of pi/2, or of 2 pi with four times them).
const DP1: f32 = 1.570_312_5;
#[allow(clippy::excessive_precision)]
const DP2: f32 = 4.837_512_969_970_703e-4;
#[allow(clippy::excessive_precision)]
const DP3: f32 = 7.549_789_954_891_882e-8;

/// (sin x, cos x) in f32 arithmetic: x reduced by k pi/2 (Cody-Waite, three parts of pi/2),
/// then Cephes' minimax polynomials of sinf/cosf on [-pi/4, pi/4]. Absolute error <= 2.5e-7 for
/// |x| <= 8192 rad; larger |x| are reduced by [`rem_2pi_f32`] first (module documentation);
/// NaN or inf give NaN.
// Cephes' published coefficients, kept as printed (f32 rounds them).
#[allow(clippy::excessive_precision)]
pub fn sin_cos_f32(x: f32) -> (f32, f32) {
    let x = if x.abs() <= SIN_COS_DIRECT_MAX_RAD {
        x
    } else if x.is_finite() {
        rem_2pi_f32(x)
    } else {
        return (f32::NAN, f32::NAN);
    };
    const TWO_OVER_PI: f32 = core::f32::consts::FRAC_2_PI;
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

/// tan x = sin x / cos x from [`sin_cos_f32`], x in rad; relative error <= 1e-6 for
/// |x| <= 1.5 rad (module documentation); +-inf never (cos is never exactly 0 in f32).
pub fn tan_f32(x: f32) -> f32 {
    let (s, c) = sin_cos_f32(x);
    s / c
}

/// x - 2 pi k for the nearest integer k (result in about [-pi, pi], rad), in f32 only: one
/// Cody-Waite step for |x| <= 32,768 rad (within 4e-7 of the exact value); larger |x| first drop
/// by coarse steps of f32 2 pi multiples (each one removes ~22 bits of magnitude, at most six from
/// `f32::MAX`; within 2 ulp of x). NaN for a non-finite x. Out of line: a cold path (angles
/// beyond 2 pi) of [`crate::so3::wrap_pi`], inlined at each wrap it was ~6.7 kB of flash.
#[inline(never)]
pub fn rem_2pi_f32(x: f32) -> f32 {
    const TWO_PI: f32 = 2.0 * PI;
    const INV_TWO_PI: f32 = 0.5 * core::f32::consts::FRAC_1_PI;
    if !x.is_finite() {
        return f32::NAN;
    }
    let mut a = x;
    while a.abs() > REM_2PI_DIRECT_MAX_RAD {
        a -= trunc_f32(a * INV_TWO_PI) * TWO_PI;
    }
    let kf = round_half_away(a * INV_TWO_PI);
    ((a - kf * (4.0 * DP1)) - kf * (4.0 * DP2)) - kf * (4.0 * DP3)
}

/// atan2(y, x), rad, in [-pi, pi], in f32 only: the ratio of the smaller to the larger of |y|,
/// |x| (in [0, 1]), Cephes' atanf on it (one reduction by pi/4 above tan(pi/8)), then the octant.
/// Absolute error <= 3e-7 rad; C's signed zeros (atan2(+-0, -0) = +-pi) and infinities;
/// NaN if either argument is NaN.
#[allow(clippy::excessive_precision)]
#[inline(never)]
pub fn atan2_f32(y: f32, x: f32) -> f32 {
    const TAN_PI_8: f32 = 0.414_213_562_373_095_0;
    // pi/2 - (pi/2 as f32), rad.
    const PIO2_TAIL: f32 = -4.371_139e-8;
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ay > ax;
    let (small, large) = if swap { (ax, ay) } else { (ay, ax) };
    let mut a = small / large;
    if a.is_nan() {
        if x.is_nan() || y.is_nan() {
            return f32::NAN;
        }
        // 0 / 0 (both zero) or inf / inf (both infinite).
        a = if large == 0.0 { 0.0 } else { 1.0 };
    }
    let (base, v) = if a > TAN_PI_8 {
        (FRAC_PI_4, (a - 1.0) / (a + 1.0))
    } else {
        (0.0, a)
    };
    let z = v * v;
    let p = (((8.053_744_495_38e-2 * z - 1.387_768_560_32e-1) * z + 1.997_771_064_78e-1) * z
        - 3.333_294_915_39e-1)
        * z;
    let t = base + (v + v * p);
    // The octant, as (c - t) or (c + t) with c in {0, pi/2, pi} split into f32 head + tail (one
    // rounding of the sum; pi/2 + t is pi - (pi/2 - t)).
    let t = match (swap, x.is_sign_negative()) {
        (false, false) => t,
        (true, false) => (FRAC_PI_2 - t) + PIO2_TAIL,
        (false, true) => (PI - t) + 2.0 * PIO2_TAIL,
        (true, true) => (FRAC_PI_2 + t) + PIO2_TAIL,
    };
    if y.is_sign_negative() {
        -t
    } else {
        t
    }
}

/// asin x = atan2(x, sqrt((1 - x)(1 + x))), rad, in [-pi/2, pi/2]; NaN for |x| > 1 or NaN.
/// Absolute error <= 4e-7 rad.
pub fn asin_f32(x: f32) -> f32 {
    atan2_f32(x, super::sqrt_f32((1.0 - x) * (1.0 + x)))
}

/// acos x = atan2(sqrt((1 - x)(1 + x)), x), rad, in [0, pi]; NaN for |x| > 1 or NaN.
/// Absolute error <= 4e-7 rad.
pub fn acos_f32(x: f32) -> f32 {
    atan2_f32(super::sqrt_f32((1.0 - x) * (1.0 + x)), x)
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

/// The integer part of a finite `v` (towards zero), as f32, without libm: |v| >= 2^23 is already
/// an integer; below, the i32 conversion truncates exactly.
fn trunc_f32(v: f32) -> f32 {
    if v.abs() >= 8_388_608.0 {
        v
    } else {
        v as i32 as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Largest |f(x) - g(x)| over `n + 1` points evenly spread on [lo, hi].
    fn worst_abs(lo: f64, hi: f64, n: u32, f: impl Fn(f32) -> f32, g: impl Fn(f64) -> f64) -> f64 {
        (0..=n)
            .map(|i| {
                let x = (lo + (hi - lo) * i as f64 / n as f64) as f32;
                (f(x) as f64 - g(x as f64)).abs()
            })
            .fold(0.0, f64::max)
    }

    /// Spacing of f32 values at |x| (1 ulp), as f64.
    fn ulp(x: f32) -> f64 {
        let a = x.abs();
        (f32::from_bits(a.to_bits() + 1) - a) as f64
    }

    #[test]
    fn sin_cos_f32_error_bound() {
        let sin = |x| sin_cos_f32(x).0;
        let cos = |x| sin_cos_f32(x).1;
        let mut worst: f64 = 0.0;
        // Across the direct range, and densely where attitudes and headings live.
        for (lo, hi) in [(-8192.0, 8192.0), (-7.0, 7.0)] {
            worst = worst.max(worst_abs(lo, hi, 1_000_000, sin, f64::sin));
            worst = worst.max(worst_abs(lo, hi, 1_000_000, cos, f64::cos));
        }
        assert!(worst <= 2.5e-7, "worst {worst}");
        assert_eq!(sin_cos_f32(0.0), (0.0, 1.0));
        // Beyond 8192 rad: within 2.5e-7 plus 2 ulp of x (the reduction; module documentation).
        let mut x: f32 = 8192.5;
        while x < 3e38 {
            let (s, c) = sin_cos_f32(x);
            let bound = 2.5e-7 + 2.0 * ulp(x);
            let xd = x as f64;
            assert!((s as f64 - xd.sin()).abs() <= bound, "sin {x}");
            assert!((c as f64 - xd.cos()).abs() <= bound, "cos {x}");
            assert!(s.is_finite() && c.is_finite());
            x *= 1.618;
        }
        assert!(sin_cos_f32(f32::NAN).0.is_nan() && sin_cos_f32(f32::INFINITY).1.is_nan());
        assert!(sin_cos_f32(-f32::INFINITY).0.is_nan());
    }

    #[test]
    fn rem_2pi_f32_error_bound() {
        let exact =
            |x: f64| x - 2.0 * core::f64::consts::PI * (x / (2.0 * core::f64::consts::PI)).round();
        // At odd multiples of pi either end (-pi or pi) is right: distance modulo 2 pi.
        let modulo = |d: f64| d.min((d - 2.0 * core::f64::consts::PI).abs());
        let worst = (0..=2_000_000)
            .map(|i| {
                let x = (-32_768.0 + 65_536.0 * i as f64 / 2e6) as f32;
                modulo((rem_2pi_f32(x) as f64 - exact(x as f64)).abs())
            })
            .fold(0.0, f64::max);
        assert!(worst <= 4e-7, "worst {worst}");
        let mut x: f32 = 32_769.0;
        while x < 3e38 {
            for x in [x, -x] {
                let r = rem_2pi_f32(x) as f64;
                // Within 2 ulp of x of a representative of x mod 2 pi, and in [-pi, pi] + that.
                let d = modulo((r - exact(x as f64)).abs());
                assert!(d <= 2.0 * ulp(x) + 4e-7, "{x}: {r}");
                assert!(
                    r.abs() <= core::f64::consts::PI + 2.0 * ulp(x) + 1e-6,
                    "{x}: {r}"
                );
            }
            x *= 1.37;
        }
        // The largest magnitudes: the coarse steps never overflow to inf - inf.
        let mut x = f32::MAX;
        for _ in 0..10_000 {
            for x in [x, -x] {
                let r = rem_2pi_f32(x);
                assert!(r.is_finite() && r.abs() <= 4.0, "{x}: {r}");
                assert!(sin_cos_f32(x).0.is_finite(), "{x}");
            }
            x = f32::from_bits(x.to_bits() - 1);
        }
        assert!(rem_2pi_f32(f32::NAN).is_nan() && rem_2pi_f32(f32::INFINITY).is_nan());
    }

    #[test]
    fn atan2_f32_error_bound() {
        let mut worst: f64 = 0.0;
        // Every direction, at radii from tiny to huge.
        let n = 400_000;
        for r in [1e-30f64, 1e-3, 1.0, 7.5, 1e20] {
            for i in 0..=n {
                let ang = -3.2 + 6.4 * i as f64 / n as f64;
                let (y, x) = ((r * ang.sin()) as f32, (r * ang.cos()) as f32);
                let e = (atan2_f32(y, x) as f64 - (y as f64).atan2(x as f64)).abs();
                worst = worst.max(e);
            }
        }
        // Small angles, relatively: the polynomial keeps a few ulp of the result.
        for i in 1..=n {
            let y = 1e-6 * i as f32;
            let (ours, exact) = (atan2_f32(y, 1.0) as f64, (y as f64).atan());
            assert!((ours - exact).abs() <= 4.0 * ulp(exact as f32), "{y}");
        }
        assert!(worst <= 3e-7, "worst {worst}");
        // C's special values, as libm's atan2f.
        let inf = f32::INFINITY;
        for (y, x) in [
            (0.0, 0.0),
            (-0.0, 0.0),
            (0.0, -0.0),
            (-0.0, -0.0),
            (1.0, 0.0),
            (-1.0, -0.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (inf, inf),
            (-inf, inf),
            (inf, -inf),
            (-inf, -inf),
            (1.0, inf),
            (1.0, -inf),
            (-1.0, -inf),
            (inf, 1.0),
            (-inf, -1.0),
        ] {
            let (ours, libm) = (atan2_f32(y, x), nalgebra::RealField::atan2(y, x));
            assert!(
                (ours - libm).abs() <= 3e-7,
                "atan2({y}, {x}) {ours} vs {libm}"
            );
            assert_eq!(
                ours.is_sign_negative(),
                libm.is_sign_negative(),
                "atan2({y}, {x})"
            );
        }
        assert!(atan2_f32(f32::NAN, 1.0).is_nan() && atan2_f32(1.0, f32::NAN).is_nan());
        assert!(atan2_f32(f32::NAN, f32::NAN).is_nan());
    }

    #[test]
    fn asin_acos_f32_error_bound() {
        let n = 2_000_000;
        let asin = worst_abs(-1.0, 1.0, n, asin_f32, f64::asin);
        let acos = worst_abs(-1.0, 1.0, n, acos_f32, f64::acos);
        assert!(asin <= 4e-7 && acos <= 4e-7, "asin {asin}, acos {acos}");
        // Near +-1, where sqrt(1 - x^2) is steep.
        let mut x: f32 = 1.0;
        for _ in 0..100_000 {
            for x in [x, -x] {
                assert!(
                    (asin_f32(x) as f64 - (x as f64).asin()).abs() <= 4e-7,
                    "{x}"
                );
                assert!(
                    (acos_f32(x) as f64 - (x as f64).acos()).abs() <= 4e-7,
                    "{x}"
                );
            }
            x = f32::from_bits(x.to_bits() - 1);
        }
        assert_eq!(asin_f32(0.0), 0.0);
        assert_eq!(asin_f32(1.0), FRAC_PI_2);
        assert_eq!(acos_f32(1.0), 0.0);
        for bad in [1.000_001, -1.000_001, 2.0, f32::INFINITY, f32::NAN] {
            assert!(asin_f32(bad).is_nan() && acos_f32(bad).is_nan(), "{bad}");
        }
    }

    #[test]
    fn tan_f32_error_bound() {
        let mut worst: f64 = 0.0;
        let n = 1_000_000;
        for i in 0..=n {
            let x = (-1.5 + 3.0 * i as f64 / n as f64) as f32;
            let exact = (x as f64).tan();
            if exact != 0.0 {
                worst = worst.max(((tan_f32(x) as f64 - exact) / exact).abs());
            }
        }
        assert!(worst <= 1e-6, "worst relative {worst}");
        assert_eq!(tan_f32(0.0), 0.0);
        assert!(tan_f32(f32::NAN).is_nan() && tan_f32(f32::INFINITY).is_nan());
    }
}
