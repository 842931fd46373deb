//! The masked pseudo-inverse (`Allocator::with_mask`, module `allocation::masked`, rewritten with
//! run-time loops and one Gauss-Jordan solver for flash, docs/embedded.md "Flash (H14l)") against
//! the algorithm it replaced, written here with nalgebra's fixed-size algebra: for every preset and
//! every healthy-rotor mask, the same axes kept, the same inverse within a stated tolerance, zero
//! rows for failed rotors, and `G_m G^+ = I` on the axes kept.

use firmware::airframe::{Airframe, PRESET_NAMES};
use firmware::allocation::{Allocator, Authority, PseudoInverse};
use firmware::Real;
use nalgebra::{Matrix3, Matrix4, SMatrix, SymmetricEigen};

/// Relative tolerance (to the largest entry of a column of G^+, and to 1 for `G G^+ = I`):
/// 1024 eps. Both algorithms are backward stable on `D G_m (D G_m)^T`, whose condition number is
/// below 100 for every preset and mask kept at rank 3 or 4 (smallest eigenvalue > 1e-2 of the
/// largest, module `masked`), so they differ by about (cond * rows * eps) = 400 eps at most.
const TOL: Real = 1024.0 * Real::EPSILON;

/// `RANK_TOL` of the module (4096 eps): an eigenvalue below it times the largest counts as lost.
const RANK_TOL: Real = 4096.0 * Real::EPSILON;

fn significant(e: &[Real]) -> bool {
    let max = e.iter().fold(0.0 as Real, |m, v| m.max(*v));
    max > 0.0 && e.iter().all(|v| *v > max * RANK_TOL)
}

/// The replaced algorithm: nalgebra products and `try_inverse` on the row-scaled healthy columns.
fn reference(af: &Airframe, mask: u16) -> (PseudoInverse, Authority) {
    let mut gm = af.effectiveness();
    for j in 0..gm.ncols() {
        if j >= af.rotor_count() || mask & (1 << j) == 0 {
            gm.column_mut(j).fill(0.0);
        }
    }
    let d = Matrix4::from_fn(|i, j| {
        let n = gm.row(i).norm();
        if i == j && n > 0.0 {
            1.0 / n
        } else if i == j {
            1.0
        } else {
            0.0
        }
    });
    let gs = d * gm;
    let gg = gs * gs.transpose();
    if significant(SymmetricEigen::new(gg).eigenvalues.as_slice()) {
        let p: PseudoInverse = gs.transpose() * gg.try_inverse().unwrap() * d;
        return (p, Authority::Full);
    }
    let g3: SMatrix<Real, 3, 12> = gs.fixed_rows::<3>(0).into_owned();
    let gg3: Matrix3<Real> = g3 * g3.transpose();
    let mut p = PseudoInverse::zeros();
    if significant(SymmetricEigen::new(gg3).eigenvalues.as_slice()) {
        let p3: SMatrix<Real, 12, 3> = g3.transpose() * gg3.try_inverse().unwrap();
        for k in 0..3 {
            p.set_column(k, &(p3.column(k) * d[(k, k)]));
        }
        return (p, Authority::NoYaw);
    }
    let n2 = gs.row(0).norm_squared();
    if n2 > 0.0 {
        p.set_column(0, &(gs.row(0).transpose() * (d[(0, 0)] / n2)));
        return (p, Authority::ThrustOnly);
    }
    (p, Authority::None)
}

#[test]
fn masked_inverse_matches_the_replaced_algorithm_on_every_preset_and_mask() {
    let mut worst: Real = 0.0;
    let mut checked = 0;
    for name in PRESET_NAMES {
        let af = Airframe::preset(name).expect("preset");
        let n = af.rotor_count();
        let g = af.effectiveness();
        for mask in 0..(1u16 << n) {
            let what = format!("{name} mask {mask:#b}");
            let alloc = Allocator::with_mask(&af, mask);
            let (p_ref, auth_ref) = reference(&af, mask);
            assert_eq!(alloc.authority(), auth_ref, "{what}");
            let p = alloc.pseudo_inverse();
            for k in 0..4 {
                let scale = p_ref.column(k).amax();
                for j in 0..p.nrows() {
                    let err = (p[(j, k)] - p_ref[(j, k)]).abs();
                    if scale > 0.0 {
                        worst = worst.max(err / scale);
                    }
                    assert!(
                        err <= TOL * scale,
                        "{what}: P[{j},{k}] {} vs {}",
                        p[(j, k)],
                        p_ref[(j, k)]
                    );
                    if j >= n || mask & (1 << j) == 0 {
                        assert_eq!(p[(j, k)], 0.0, "{what}: failed rotor {j} has a share");
                    }
                }
            }
            // G_m G^+ = I on the axes kept (failed rows are zero, so G itself serves).
            let kept = match auth_ref {
                Authority::Full => 4,
                Authority::NoYaw => 3,
                Authority::ThrustOnly => 1,
                Authority::None => 0,
            };
            let gp = g * p;
            for a in 0..kept {
                for b in 0..4 {
                    let want = if a == b { 1.0 } else { 0.0 };
                    // Row a of G scaled to unit size against column b of P (units cancel).
                    let unit = g.row(a).amax() * p.column(b).amax();
                    let err = (gp[(a, b)] - want).abs();
                    assert!(
                        err <= TOL.max(TOL * unit),
                        "{what}: (G P)[{a},{b}] = {}",
                        gp[(a, b)]
                    );
                }
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 16 + 16 + 64 + 256);
    println!(
        "worst relative difference to the replaced algorithm: {worst:e} ({} eps)",
        worst / Real::EPSILON
    );
}
