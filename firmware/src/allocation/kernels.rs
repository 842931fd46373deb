//! The allocator's per-rotor kernels (module `allocation`): G w^2 and rows of G^+ w, inlined with
//! a constant rotor count for quad and octo airframes so that their loops unroll on a board
//! (docs/embedded.md, H14g; other counts run the same loop with a run-time count), and the box
//! clamp, the box test and the rotor speeds.

use super::{Allocation, Allocator, PseudoInverse, RotorVec, BOX_TOL_REL};
use crate::airframe::{Effectiveness, MAX_ROTORS};
use crate::state::Wrench;
use crate::Real;
use nalgebra::Vector4;

/// The wrench (u_T N, tau N m FRD) that rotor speeds `omega_rad_s` (rad/s, motor order) give
/// through the effectiveness `g` (seed eq. 2): G w^2, the first `rotor_count` slots only. The one
/// home of [`Allocator::wrench_of`], for callers that hold only G (a plant model).
pub fn wrench_of_speeds(
    g: &Effectiveness,
    rotor_count: usize,
    omega_rad_s: &[Real; MAX_ROTORS],
) -> Wrench {
    wrench_of_mapped(g, rotor_count, omega_rad_s, |w| w)
}

/// [`wrench_of_speeds`] of reported speeds (ESC telemetry): a non-finite or negative entry
/// counts as 0 rad/s (a broken report must not put NaN into the estimator).
pub fn wrench_of_reported_speeds(
    g: &Effectiveness,
    rotor_count: usize,
    omega_rad_s: &[Real; MAX_ROTORS],
) -> Wrench {
    wrench_of_mapped(g, rotor_count, omega_rad_s, |w| {
        // 0 <= w < inf: finite and not negative (false for NaN), one range test.
        if (0.0..Real::INFINITY).contains(&w) {
            w
        } else {
            0.0
        }
    })
}

/// `u` clamped into `[lo, hi]` (`lo <= hi`), NaN to `lo`: the value of
/// `u.max(lo).min(hi)` with two compares (no `fmaxf`/`fminf` calls on the board).
#[inline(always)]
pub(super) fn into_box(u: Real, lo: Real, hi: Real) -> Real {
    if u >= lo {
        if u <= hi {
            u
        } else {
            hi
        }
    } else {
        lo
    }
}

/// sqrt of a box-clamped u (finite, >= 0), rad/s: the normal case (every rotor in flight) inline,
/// 0 and subnormals out of line. The same value as `fastmath::sqrt_of_finite`, whose own test of
/// the normal case this one replaces (the optimiser folds the two), so the tick does the same
/// work; its fallback is then not inlined once per rotor slot of each unrolled copy (-1.2 kB,
/// docs/embedded.md "Flash (H14l)").
#[inline(always)]
fn rotor_speed(u: Real) -> Real {
    if u >= Real::MIN_POSITIVE {
        crate::fastmath::sqrt_of_finite(u)
    } else {
        cold_sqrt(u)
    }
}

/// [`crate::fastmath::sqrt`] out of line: the cold branch of [`rotor_speed`] (0, subnormals) and
/// the cold code of module `masked` (one copy instead of one per call site).
#[inline(never)]
pub(super) fn cold_sqrt(u: Real) -> Real {
    crate::fastmath::sqrt(u)
}

/// G w^2 of `speed(omega_i)` over the first `rotor_count` slots.
#[inline(always)]
fn wrench_of_mapped(
    g: &Effectiveness,
    rotor_count: usize,
    omega_rad_s: &[Real; MAX_ROTORS],
    speed: impl Fn(Real) -> Real,
) -> Wrench {
    // A constant rotor count for quad and octo airframes, so that the loop unrolls.
    let acc = match rotor_count {
        4 => g_times_squares(4, g, omega_rad_s, speed),
        8 => g_times_squares(8, g, omega_rad_s, speed),
        n => g_times_squares(n, g, omega_rad_s, speed),
    };
    Wrench::from_vector(&acc)
}

/// G w^2 over the first `n` rotors: column j times w_j^2, summed column by column in the order of
/// nalgebra's `g * u`. The absent rotors' terms are zero, so this is the full 4 x MAX_ROTORS
/// product (up to the sign of a zero).
#[inline(always)]
fn g_times_squares(
    n: usize,
    g: &Effectiveness,
    omega_rad_s: &[Real; MAX_ROTORS],
    speed: impl Fn(Real) -> Real,
) -> Vector4<Real> {
    let mut acc = Vector4::zeros();
    // Column-major storage: chunk j is column j (slices: no view indexing, no panic path).
    for (col, w) in g.as_slice().chunks_exact(4).zip(omega_rad_s).take(n) {
        let w = speed(*w);
        let u_j = w * w;
        for (a, g_kj) in acc.iter_mut().zip(col) {
            *a += g_kj * u_j;
        }
    }
    acc
}

/// Rows 0..n of G^+ w (the others 0): each row's four terms summed in the order of nalgebra's
/// `p * w` (column by column), so the rows equal the full product's.
#[inline(always)]
pub(super) fn pinv_rows(n: usize, p: &PseudoInverse, w: &Vector4<Real>) -> RotorVec {
    let (w0, w1, w2, w3) = (w.x, w.y, w.z, w.w);
    let mut u = RotorVec::zeros();
    // Column-major storage: chunk j is column j.
    let mut cols = p.as_slice().chunks_exact(MAX_ROTORS);
    let mut col = || cols.next().unwrap_or(&[]);
    let (c0, c1, c2, c3) = (col(), col(), col(), col());
    let rows = u.iter_mut().zip(c0).zip(c1).zip(c2).zip(c3);
    for ((((u_i, a), b), c), d) in rows.take(n) {
        *u_i = a * w0 + b * w1 + c * w2 + d * w3;
    }
    u
}

/// The box test and the rotor speeds, with the same constant-count dispatch.
impl Allocator {
    /// True if every rotor's u_i is within the box, up to rounding.
    pub(super) fn in_box(&self, u: &RotorVec) -> bool {
        match self.rotor_count {
            4 => self.in_box_n(4, u),
            8 => self.in_box_n(8, u),
            n => self.in_box_n(n, u),
        }
    }

    /// [`Self::in_box`] over the first `n` rotors (inlined: a constant `n` unrolls the loop).
    #[inline(always)]
    fn in_box_n(&self, n: usize, u: &RotorVec) -> bool {
        let tol = BOX_TOL_REL * self.u_max;
        u.as_slice()
            .iter()
            .enumerate()
            .take(n)
            .filter(|&(i, _)| self.healthy(i))
            .all(|(_, &u_i)| u_i >= self.u_min - tol && u_i <= self.u_max + tol)
    }

    /// Clamp u into the box, take square roots, and report.
    pub(super) fn finish(&self, desired: &Wrench, u: &RotorVec, saturated: bool) -> Allocation {
        // A constant rotor count for quad and octo, so that the loop unrolls.
        let omega_rad_s = match self.rotor_count {
            4 => self.speeds(4, u),
            8 => self.speeds(8, u),
            n => self.speeds(n, u),
        };
        self.report(desired, omega_rad_s, saturated)
    }

    /// w_i = sqrt(u_i clamped into the box) for the healthy ones of the first `n` rotors, 0 else.
    #[inline(always)]
    fn speeds(&self, n: usize, u: &RotorVec) -> [Real; MAX_ROTORS] {
        let mut omega_rad_s = [0.0; MAX_ROTORS];
        let slots = omega_rad_s.iter_mut().zip(u.as_slice()).enumerate();
        for (i, (omega, u_i)) in slots.take(n) {
            if self.healthy(i) {
                // max/min, not clamp: no assertion (panic path) on a bad box.
                *omega = rotor_speed(into_box(*u_i, self.u_min, self.u_max));
            }
        }
        omega_rad_s
    }
}
