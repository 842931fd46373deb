//! The pseudo-inverse of the healthy rotors' columns of G, and which axes it still controls
//! ([`Authority`]). Used by [`super::Allocator::with_mask`]; fixed-size, no heap.
//!
//! With the columns of the failed rotors set to zero (`G_m`), the rows scaled to unit norm
//! (`D G_m`, as for the full inverse):
//! - rank 4: `G_m^+ = (D G_m)^T (D G_m (D G_m)^T)^-1 D`, every axis kept ([`Authority::Full`]);
//! - rank < 4 but the thrust, roll and pitch rows have rank 3 (e.g. a quad minus one rotor):
//!   yaw is given up first: the same formula on those three rows, the yaw column of the inverse is
//!   zero, and the yaw torque is whatever the thrust/roll/pitch solution produces ("best
//!   effort": with rank(G_m) < 4 no healthy-rotor direction changes yaw without changing thrust,
//!   roll or pitch, so there is no yaw freedom left to use) ([`Authority::NoYaw`]);
//! - otherwise thrust alone along the thrust row ([`Authority::ThrustOnly`]), or nothing
//!   ([`Authority::None`], every request refused) when no healthy rotor is left.
//!
//! Rank is decided on the eigenvalues of `D G_m (D G_m)^T`: an eigenvalue below [`RANK_TOL`]
//! times the largest counts as zero (the criterion of `Airframe::rank`). The 1-, 3- and 4-row
//! inverses are one routine ([`rows_pinv`], Gauss-Jordan on the normal matrix); they agree with
//! nalgebra's `try_inverse` products within 1,024 eps (`firmware/tests/allocation_inverse.rs`).

use super::kernels::cold_sqrt;
use super::PseudoInverse;
use crate::airframe::{Effectiveness, MAX_ROTORS};
use crate::Real;

/// Relative eigenvalue below which a direction counts as lost: 4096 eps (9.1e-13 in f64, where it
/// was 1e-12; 4.9e-4 in f32). Derivation: forming `M = D G (D G)^T` from n <= 12 rotor columns
/// rounds each entry by <= n eps |M|, and the symmetric eigen-solver adds a backward error of a few
/// eps |M| per sweep (Golub & Van Loan 8.4), so a lost direction shows up as an eigenvalue of about
/// (n + 4 * 10 sweeps) eps = 52 eps times the largest; 4096 eps leaves a factor ~80 above that and
/// stays far below the smallest real eigenvalue of every airframe (> 1e-2 of the largest).
pub(crate) const RANK_TOL: Real = 4096.0 * Real::EPSILON;

/// Which wrench axes the healthy rotors still command independently.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Authority {
    /// Thrust, roll, pitch and yaw.
    #[default]
    Full,
    /// Thrust, roll and pitch; yaw is lost (follows from the other three).
    NoYaw,
    /// Collective thrust only; roll, pitch and yaw are lost.
    ThrustOnly,
    /// Nothing (no healthy rotor): every request is refused.
    None,
}

impl Authority {
    /// Yaw torque can be commanded.
    pub fn yaw(self) -> bool {
        self == Authority::Full
    }
    /// Roll and pitch torques can be commanded.
    pub fn roll_pitch(self) -> bool {
        matches!(self, Authority::Full | Authority::NoYaw)
    }
    /// Collective thrust can be commanded.
    pub fn thrust(self) -> bool {
        self != Authority::None
    }
}

/// Wrench-space rows over the rotor slots: row k is wrench axis k (thrust, roll, pitch, yaw),
/// entry j rotor j; also the columns of a [`PseudoInverse`] (same storage order). Plain arrays
/// with run-time bounds (rotor count, row count), and the per-rotor loops in the out-of-line
/// [`dot`], [`axpy`]: each loop nest below is one copy, not a fixed-size product that the
/// optimiser unrolls (docs/embedded.md, "Flash (H14l)"). Cold code: configure, rotor failure.
type Rows = [[Real; MAX_ROTORS]; 4];

/// A symmetric matrix of at most 4 x 4 whose first `k` rows and columns are used.
type Small = [[Real; 4]; 4];

/// Sum of `a_j b_j` over the first `n` rotor slots, in slot order.
#[inline(never)]
fn dot(a: &[Real; MAX_ROTORS], b: &[Real; MAX_ROTORS], n: usize) -> Real {
    let mut s = 0.0;
    for (x, y) in a.iter().zip(b).take(n) {
        s += x * y;
    }
    s
}

/// `y_j = alpha y_j + beta x_j` over the first `n` rotor slots.
#[inline(never)]
pub(super) fn axpy(
    y: &mut [Real; MAX_ROTORS],
    alpha: Real,
    beta: Real,
    x: &[Real; MAX_ROTORS],
    n: usize,
) {
    for (v, x) in y.iter_mut().zip(x).take(n) {
        *v = alpha * *v + beta * x;
    }
}

/// `x` of [`axpy`] when only `y` is scaled (0 * x must be 0, not NaN).
const ZERO: [Real; MAX_ROTORS] = [0.0; MAX_ROTORS];

/// Every entry of the first `n` slots finite: `0 * v` is 0 for a finite `v` and NaN for an
/// infinite or NaN one, so the row's [`dot`] with zeros is 0 exactly when the row is finite.
fn finite(r: &Rows, n: usize) -> bool {
    r.iter().all(|row| dot(row, &ZERO, n) == 0.0)
}

/// The plane rotation `(a, b) <- (c a - s b, s a + c b)`. Out of line so that the Jacobi loops
/// that call it stay rolled (the board's optimiser unrolls call-free loops, even with a run-time
/// count; cold code).
#[inline(never)]
fn rotate(a: &mut Real, b: &mut Real, c: Real, s: Real) {
    (*a, *b) = (c * *a - s * *b, s * *a + c * *b);
}

/// Scale `row` (first `n` slots) to unit norm; returns the factor (1 for a zero or non-finite
/// norm, the row then unchanged).
#[inline(never)]
fn unit_row(row: &mut [Real; MAX_ROTORS], n: usize) -> Real {
    let norm = cold_sqrt(dot(row, row, n));
    let d = if norm > 0.0 && norm.is_finite() {
        1.0 / norm
    } else {
        1.0
    };
    axpy(row, d, 0.0, &ZERO, n);
    d
}

/// True if every eigenvalue of the symmetric positive semi-definite `m` (first `k` rows and
/// columns, finite entries) is above [`RANK_TOL`] times the largest. Eigenvalues by cyclic Jacobi
/// rotations (Golub & Van Loan, Matrix Computations, 8.5): at most 32 sweeps, stopping when the
/// off-diagonal part is below the scalar's epsilon times the norm. Used instead of nalgebra's
/// `SymmetricEigen`, whose `unwrap`s keep panic paths in the embedded build (docs/embedded.md);
/// the values agree within rounding.
#[inline(never)]
fn full_rank(m: &Small, k: usize) -> bool {
    let k = k.min(4);
    let mut m = *m;
    let mut scale = 0.0;
    for row in m.iter().take(k) {
        for v in row.iter().take(k) {
            scale += v * v;
        }
    }
    if !scale.is_finite() {
        return false;
    }
    for _ in 0..32 {
        let mut off = 0.0;
        for (p, row) in m.iter().enumerate().take(k) {
            for v in row.iter().take(k).skip(p + 1) {
                off += v * v;
            }
        }
        if off.is_nan() || off <= Real::EPSILON * Real::EPSILON * scale {
            break;
        }
        for p in 0..k {
            for q in p + 1..k {
                let apq = m[p][q];
                if apq == 0.0 {
                    continue;
                }
                // The rotation (c, s) that zeroes m[p][q].
                let theta = (m[q][q] - m[p][p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + cold_sqrt(theta * theta + 1.0));
                let c = 1.0 / cold_sqrt(t * t + 1.0);
                let s = t * c;
                // p < q < k <= 4: `get_disjoint_mut` never fails (no panic path either way).
                for row in m.iter_mut().take(k) {
                    if let Ok([mkp, mkq]) = row.get_disjoint_mut([p, q]) {
                        rotate(mkp, mkq, c, s);
                    }
                }
                if let Ok([mp, mq]) = m.get_disjoint_mut([p, q]) {
                    for (mpi, mqi) in mp.iter_mut().zip(mq.iter_mut()).take(k) {
                        rotate(mpi, mqi, c, s);
                    }
                }
            }
        }
    }
    let mut max: Real = 0.0;
    for (i, row) in m.iter().enumerate().take(k) {
        max = crate::fastmath::max(max, row[i]);
    }
    max > 0.0
        && m.iter()
            .enumerate()
            .take(k)
            .all(|(i, row)| row[i] > max * RANK_TOL)
}

/// Minimum-norm right inverse of the first `k` (1..=4) rows of the row-scaled `gs` over `n` rotor
/// slots, undoing the scaling `d`: `P = gs_k^T (gs_k gs_k^T)^-1 D_k`, into `out` by columns (column
/// a is the rotor direction of wrench axis a, (rad/s)^2 per N or N m; columns k.. are zero).
/// False (and `out` untouched) when `gs_k gs_k^T` has lost rank ([`full_rank`]), a pivot is not
/// positive or a value is not finite. `X = (gs_k gs_k^T)^-1 gs_k` by Gauss-Jordan elimination
/// without pivoting, which is stable on a symmetric positive definite matrix (Golub & Van Loan
/// 4.2); then `P_ja = X_aj d_a`.
#[inline(never)]
fn rows_pinv(gs: &Rows, d: &[Real; 4], k: usize, n: usize, out: &mut Rows) -> bool {
    let k = k.min(4);
    let mut m: Small = [[0.0; 4]; 4];
    for (a, row) in m.iter_mut().enumerate().take(k) {
        for (b, v) in row.iter_mut().enumerate().take(k) {
            *v = dot(&gs[a], &gs[b], n);
        }
    }
    if !full_rank(&m, k) {
        return false;
    }
    let mut x: Rows = [[0.0; MAX_ROTORS]; 4];
    x[..k].copy_from_slice(&gs[..k]);
    for c in 0..k {
        // Rows by `get` (c < k <= 4): no bounds-check panic path survives in the board build.
        let (Some(mut mc), Some(mut xc)) = (m.get(c).copied(), x.get(c).copied()) else {
            return false;
        };
        let pivot = mc.get(c).copied().unwrap_or(0.0);
        if !(pivot > 0.0 && pivot.is_finite()) {
            return false;
        }
        let inv = 1.0 / pivot;
        mc.iter_mut().for_each(|v| *v *= inv);
        axpy(&mut xc, inv, 0.0, &ZERO, n);
        for (r, (mr, xr)) in m.iter_mut().zip(x.iter_mut()).enumerate().take(k) {
            if r == c {
                (*mr, *xr) = (mc, xc);
                continue;
            }
            let f = mr.get(c).copied().unwrap_or(0.0);
            for (v, p) in mr.iter_mut().zip(&mc) {
                *v -= f * p;
            }
            axpy(xr, 1.0, -f, &xc, n);
        }
    }
    for (xa, da) in x.iter_mut().zip(d) {
        axpy(xa, *da, 0.0, &ZERO, n);
    }
    if finite(&x, n) {
        *out = x;
    }
    finite(&x, n)
}

/// Entries below this fraction of their column's largest are rounding, set to exactly 0.
const CLEAN_REL: Real = 1e-10;

/// Rounding residue (e.g. -2e-11 where a rotor's share is exactly 0) set to 0: the desaturation
/// divides by these entries, and a residue of the wrong sign would read as a huge, false limit.
#[inline(never)]
fn clean(p: &mut Rows) {
    for col in p.iter_mut() {
        let max = col
            .iter()
            .fold(0.0 as Real, |m, v| crate::fastmath::max(m, v.abs()));
        col.iter_mut().for_each(|v| {
            if v.abs() <= max * CLEAN_REL {
                *v = 0.0;
            }
        });
    }
}

/// The columns of `p` as [`Rows`] (the same storage order), to write in place.
fn columns_mut(p: &mut PseudoInverse) -> Option<&mut Rows> {
    let (cols, _) = p.as_mut_slice().as_chunks_mut::<MAX_ROTORS>();
    cols.try_into().ok()
}

/// G^+ of the healthy columns of `g` into `pinv` (bit i of `mask` = rotor i healthy; rotors at and
/// beyond `rotor_count` are never used; rows of failed rotors are zero), the desaturation
/// directions into `desat`, and the axes kept. `desat`: columns 0..3 the thrust, roll, pitch
/// directions of the three-row inverse (they may produce yaw: yaw is given up first), column 3 a
/// healthy-rotor direction that changes yaw alone, per N m of yaw (zero when yaw is lost); `pinv`
/// itself when there is no such split. Both are written in place (the allocator's own fields:
/// no 200-byte copies on the start-up stack).
#[inline(never)]
pub(super) fn masked_pseudo_inverse(
    g: &Effectiveness,
    mask: u16,
    rotor_count: usize,
    pinv: &mut PseudoInverse,
    desat: &mut PseudoInverse,
) -> Authority {
    let (Some(pinv), Some(desat)) = (columns_mut(pinv), columns_mut(desat)) else {
        return Authority::None;
    };
    let n = rotor_count.min(MAX_ROTORS);
    // G_m: the healthy columns of G (the others zero), as rows.
    let mut gm: Rows = [[0.0; MAX_ROTORS]; 4];
    for (j, col) in g.as_slice().chunks_exact(4).enumerate().take(n) {
        if j < 16 && mask & (1 << j) != 0 {
            for (row, v) in gm.iter_mut().zip(col) {
                row[j] = *v;
            }
        }
    }
    // Row scaling D (unit-norm rows), G^+ = (D G)^+ D.
    let mut d = [1.0; 4];
    let mut gs = gm;
    for (row, dk) in gs.iter_mut().zip(&mut d) {
        *dk = unit_row(row, n);
    }

    // Thrust, roll, pitch rows (yaw given up first).
    *pinv = [[0.0; MAX_ROTORS]; 4];
    *desat = *pinv;
    let has_p3 = rows_pinv(&gs, &d, 3, n, desat);
    let authority = if rows_pinv(&gs, &d, 4, n, pinv) {
        // Yaw alone: the yaw row projected on the null space of the thrust/roll/pitch rows
        // (P3 G3 is the orthogonal projector on their row space), per N m.
        let yaw_row = &gm[3];
        let mut null = *yaw_row;
        for (col, row) in desat.iter().zip(&gm).take(3) {
            axpy(&mut null, 1.0, -dot(row, yaw_row, n), col, n);
        }
        let gain = dot(yaw_row, &null, n);
        axpy(&mut null, 1.0 / gain, 0.0, &ZERO, n);
        desat[3] = null;
        if !(has_p3 && gain > 0.0 && gain.is_finite() && finite(desat, n)) {
            *desat = *pinv;
        }
        Authority::Full
    } else if has_p3 {
        *pinv = *desat;
        Authority::NoYaw
    } else if rows_pinv(&gs, &d, 1, n, pinv) {
        // Thrust alone.
        *desat = *pinv;
        Authority::ThrustOnly
    } else {
        Authority::None
    };
    clean(pinv);
    clean(desat);
    authority
}

#[cfg(test)]
mod eigen_tests {
    use super::*;
    use nalgebra::{Matrix3, Matrix4};

    fn small<const N: usize>(m: &nalgebra::SMatrix<Real, N, N>) -> Small {
        core::array::from_fn(|i| {
            core::array::from_fn(|j| if i < N && j < N { m[(i, j)] } else { 0.0 })
        })
    }

    /// The Jacobi rank test agrees with nalgebra's SymmetricEigen on full-rank and rank-deficient
    /// matrices.
    #[test]
    fn jacobi_rank_matches_nalgebra() {
        let a = Matrix4::new(
            4.0, 1.0, -2.0, 0.5, 1.0, 3.0, 0.0, -1.0, -2.0, 0.0, 5.0, 2.0, 0.5, -1.0, 2.0, 1.0,
        );
        let m = a * a.transpose();
        let theirs = nalgebra::SymmetricEigen::new(m).eigenvalues;
        assert!(theirs.min() > theirs.max() * RANK_TOL);
        assert!(full_rank(&small(&m), 4));
        // Rank 2: two eigenvalues at rounding level.
        let g =
            nalgebra::Matrix3x4::new(1.0, 2.0, 3.0, 4.0, 0.5, 1.0, 1.5, 2.0, 1.0, 0.0, 1.0, 0.0);
        let gg3 = g.transpose() * g; // 4x4 of rank 2
        assert!(!full_rank(&small(&gg3), 4));
        assert!(full_rank(&small(&gg3), 1));
        let m3 = Matrix3::new(2.0, 0.1, 0.0, 0.1, 1.0, 0.0, 0.0, 0.0, 0.5);
        assert!(full_rank(&small(&m3), 3));
        assert!(!full_rank(&[[0.0; 4]; 4], 2));
        assert!(!full_rank(&small(&(m * Real::NAN)), 4));
    }
}
