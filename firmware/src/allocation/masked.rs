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
//! times the largest counts as zero (the criterion of `Airframe::rank`).

use super::PseudoInverse;
use crate::airframe::{Effectiveness, MAX_ROTORS};
use crate::fastmath::FastNorm;
use crate::Real;
use nalgebra::{Matrix3, Matrix4, SMatrix, Vector4};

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

/// All eigenvalues of a symmetric positive semi-definite matrix are significant.
fn eigen_full_rank(eigenvalues: &[Real]) -> bool {
    let max = eigenvalues
        .iter()
        .fold(0.0 as Real, |a, v| crate::fastmath::max(a, *v));
    max > 0.0 && eigenvalues.iter().all(|v| *v > max * RANK_TOL)
}

fn full_rank4(m: &Matrix4<Real>) -> bool {
    m.iter().all(|v| v.is_finite()) && eigen_full_rank(&symmetric_eigenvalues(*m))
}

fn full_rank3(m: &Matrix3<Real>) -> bool {
    m.iter().all(|v| v.is_finite()) && eigen_full_rank(&symmetric_eigenvalues(*m))
}

/// Eigenvalues of the symmetric matrix `m` (finite entries), by cyclic Jacobi rotations (Golub &
/// Van Loan, Matrix Computations, 8.5): at most 32 sweeps, stopping when the off-diagonal part is
/// below the scalar's epsilon times the norm. Used instead of nalgebra's `SymmetricEigen`, whose
/// `unwrap`s keep panic paths in the embedded build (docs/embedded.md); the values agree within
/// rounding.
fn symmetric_eigenvalues<const N: usize>(mut m: SMatrix<Real, N, N>) -> [Real; N] {
    let scale = m.norm_squared();
    for _ in 0..32 {
        let mut off = 0.0;
        for p in 0..N {
            for q in p + 1..N {
                off += m[(p, q)] * m[(p, q)];
            }
        }
        if off.is_nan() || off <= Real::EPSILON * Real::EPSILON * scale {
            break;
        }
        for p in 0..N {
            for q in p + 1..N {
                let apq = m[(p, q)];
                if apq == 0.0 {
                    continue;
                }
                // The rotation (c, s) that zeroes m[(p, q)].
                let theta = (m[(q, q)] - m[(p, p)]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + crate::fastmath::sqrt(theta * theta + 1.0));
                let c = 1.0 / crate::fastmath::sqrt(t * t + 1.0);
                let s = t * c;
                for k in 0..N {
                    let (mkp, mkq) = (m[(k, p)], m[(k, q)]);
                    m[(k, p)] = c * mkp - s * mkq;
                    m[(k, q)] = s * mkp + c * mkq;
                }
                for k in 0..N {
                    let (mpk, mqk) = (m[(p, k)], m[(q, k)]);
                    m[(p, k)] = c * mpk - s * mqk;
                    m[(q, k)] = s * mpk + c * mqk;
                }
            }
        }
    }
    core::array::from_fn(|i| m[(i, i)])
}

/// Entries below this fraction of their column's largest are rounding, set to exactly 0.
const CLEAN_REL: Real = 1e-10;

/// Rounding residue (e.g. -2e-11 where a rotor's share is exactly 0) set to 0: the desaturation
/// divides by these entries, and a residue of the wrong sign would read as a huge, false limit.
fn clean(mut p: PseudoInverse) -> PseudoInverse {
    for mut col in p.column_iter_mut() {
        let max = col.amax();
        col.iter_mut().for_each(|v| {
            if v.abs() <= max * CLEAN_REL {
                *v = 0.0;
            }
        });
    }
    p
}

/// What [`masked_pseudo_inverse`] computes.
pub(super) struct Masked {
    /// Minimum-norm right inverse of the healthy columns (exact solution when inside the box).
    pub(super) pinv: PseudoInverse,
    /// Desaturation directions: columns 0..3 the thrust, roll, pitch directions of the
    /// three-row inverse (they may produce yaw: yaw is given up first), column 3 a healthy-rotor
    /// direction that changes yaw alone, per N m of yaw (zero when yaw is lost).
    pub(super) desat: PseudoInverse,
    /// Axes kept.
    pub(super) authority: Authority,
}

/// G^+ of the healthy columns of `g` (bit i of `mask` = rotor i healthy; rotors at and beyond
/// `rotor_count` are never used), the desaturation directions and the axes kept; rows of failed
/// rotors are zero.
pub(super) fn masked_pseudo_inverse(g: &Effectiveness, mask: u16, rotor_count: usize) -> Masked {
    let mut gm = *g;
    for j in 0..MAX_ROTORS {
        if j >= rotor_count || j >= 16 || mask & (1 << j) == 0 {
            gm.column_mut(j).fill(0.0);
        }
    }
    // Row scaling D (unit-norm rows), G^+ = (D G)^+ D.
    let mut d = Vector4::<Real>::from_element(1.0);
    for k in 0..4 {
        let norm = gm.row(k).fast_norm();
        if norm > 0.0 && norm.is_finite() {
            d[k] = 1.0 / norm;
        }
    }
    let gs = Matrix4::from_diagonal(&d) * gm;
    let finite = |p: &PseudoInverse| p.iter().all(|v| v.is_finite());

    let one = |pinv: PseudoInverse, authority| Masked {
        pinv: clean(pinv),
        desat: clean(pinv),
        authority,
    };

    // Thrust, roll, pitch rows (yaw given up first).
    let g3: SMatrix<Real, 3, MAX_ROTORS> = gs.fixed_rows::<3>(0).into_owned();
    let gg3: Matrix3<Real> = g3 * g3.transpose();
    let p3 = full_rank3(&gg3)
        .then(|| gg3.try_inverse())
        .flatten()
        .map(|inv| {
            let p3: SMatrix<Real, MAX_ROTORS, 3> = g3.transpose() * inv;
            let mut p = PseudoInverse::zeros();
            // Column k scaled by d[k] in place (`column(k) * d[k]` builds an owned copy of a
            // view through an iterator whose length check survives in the LTO embedded build).
            p.fixed_columns_mut::<3>(0).copy_from(&p3);
            for (k, &dk) in d.iter().take(3).enumerate() {
                p.column_mut(k).scale_mut(dk);
            }
            p
        })
        .filter(finite);

    let gg = gs * gs.transpose();
    if full_rank4(&gg) {
        if let Some(inv) = gg.try_inverse() {
            let p: PseudoInverse = gs.transpose() * inv * Matrix4::from_diagonal(&d);
            if finite(&p) {
                let Some(mut desat) = p3 else {
                    return one(p, Authority::Full);
                };
                // Yaw alone: the yaw row projected on the null space of the thrust/roll/pitch
                // rows (P3 G3 is the orthogonal projector on their row space), per N m.
                let g3_unscaled: SMatrix<Real, 3, MAX_ROTORS> = gm.fixed_rows::<3>(0).into_owned();
                let yaw_row = gm.row(3).transpose();
                let p3_cols: SMatrix<Real, MAX_ROTORS, 3> =
                    desat.fixed_columns::<3>(0).into_owned();
                let n = yaw_row - p3_cols * (g3_unscaled * yaw_row);
                let gain = yaw_row.dot(&n);
                if gain > 0.0 && gain.is_finite() {
                    desat.set_column(3, &(n / gain));
                    if finite(&desat) {
                        return Masked {
                            pinv: clean(p),
                            desat: clean(desat),
                            authority: Authority::Full,
                        };
                    }
                }
                return one(p, Authority::Full);
            }
        }
    }
    if let Some(p) = p3 {
        return one(p, Authority::NoYaw);
    }
    // Thrust alone.
    let row = gs.row(0);
    let n2 = row.norm_squared();
    if n2 > 0.0 && n2.is_finite() {
        let mut p = PseudoInverse::zeros();
        p.set_column(0, &(row.transpose() * (d[0] / n2)));
        if finite(&p) {
            return one(p, Authority::ThrustOnly);
        }
    }
    one(PseudoInverse::zeros(), Authority::None)
}

#[cfg(test)]
mod eigen_tests {
    use super::*;

    /// Jacobi eigenvalues match nalgebra's SymmetricEigen (sorted) within rounding.
    #[test]
    fn jacobi_eigenvalues_match_nalgebra() {
        let a = Matrix4::new(
            4.0, 1.0, -2.0, 0.5, 1.0, 3.0, 0.0, -1.0, -2.0, 0.0, 5.0, 2.0, 0.5, -1.0, 2.0, 1.0,
        );
        let m = a * a.transpose();
        let mut ours = symmetric_eigenvalues(m);
        let mut theirs: [Real; 4] = nalgebra::SymmetricEigen::new(m).eigenvalues.into();
        ours.sort_by(|x, y| x.total_cmp(y));
        theirs.sort_by(|x, y| x.total_cmp(y));
        for (o, t) in ours.iter().zip(theirs) {
            assert!(
                (o - t).abs() <= 4096.0 * Real::EPSILON * theirs[3],
                "{ours:?} vs {theirs:?}"
            );
        }
        // Rank 3: one eigenvalue at rounding level.
        let g =
            nalgebra::Matrix3x4::new(1.0, 2.0, 3.0, 4.0, 0.5, 1.0, 1.5, 2.0, 1.0, 0.0, 1.0, 0.0);
        let gg3 = g.transpose() * g; // 4x4 of rank 2
        assert!(!full_rank4(&gg3));
        assert!(full_rank4(&m));
        assert!(full_rank3(&Matrix3::new(
            2.0, 0.1, 0.0, 0.1, 1.0, 0.0, 0.0, 0.0, 0.5
        )));
    }
}
