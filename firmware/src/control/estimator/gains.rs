//! The estimator's gains (seed Ex. 4, eq. 29-33): k_1..k_r for all r poles at -p in closed form,
//! and the seed's MATLAB recursion from the characteristic polynomial, kept for the tests.

use crate::Real;

/// Gains k_1..k_r for all r poles at -p (seed eq. 29-33 and its MATLAB recursion):
/// `k_i = p i / (r - i + 1)`, 1/s. Writes `out[0..r]`, `r = out.len()`.
pub fn gains_all_poles_at(pole_rad_s: Real, out: &mut [Real]) {
    let r = out.len();
    for (idx, k) in out.iter_mut().enumerate() {
        let i = (idx + 1) as Real;
        *k = pole_rad_s * i / ((r - idx) as Real);
    }
}

/// The seed's MATLAB recursion (Ex. 4): from the denominator coefficients `c = [c_{r-1}, ...,
/// c_1, c_0]` of `s^r + c_{r-1} s^{r-1} + ... + c_0` (descending powers, leading 1 omitted, as
/// MATLAB's `poly` gives them after the first), `k(j) = c(j) / prod_{l<j} k(l)`, then reversed.
/// Writes k_1..k_r into `out` (same length as `c`).
pub fn gains_from_coefficients(c_descending: &[Real], out: &mut [Real]) {
    let r = c_descending.len().min(out.len());
    let mut ptmp: Real = 1.0;
    for j in 0..r {
        out[j] = c_descending[j] / ptmp;
        ptmp *= out[j];
    }
    out[..r].reverse();
}

#[cfg(test)]
pub(super) mod tests {
    extern crate std;
    use super::*;

    /// Binomial coefficient (n k), as a [`Real`] (shared with the estimator's tests).
    pub(in crate::control::estimator) fn binom(n: u64, k: u64) -> Real {
        (0..k).fold(1.0, |acc, i| acc * (n - i) as Real / (i + 1) as Real)
    }

    /// The closed form k_i = p i / (r - i + 1) is the seed's MATLAB recursion applied to the
    /// coefficients of (s + p)^r, and satisfies prod_{i=j+1}^r k_i = c_j (eq. 30).
    ///
    /// Relative bound in f32 (1e-12 in f64 as before): `c_j` is `binom` (2 roundings a factor,
    /// at most r factors) times `libm_pow` (r - 1 roundings): 3r eps. The recursion's running
    /// product is c_(j-1) again after each step (2 roundings), so k(j) = c_j / c_(j-1) carries
    /// 3r + 3r + 4 eps and the closed form 2 eps: (6r + 6) eps. The product of r - j gains:
    /// 2 (r - j) + (r - j) eps, against c_j's 3r eps: also within (6r + 6) eps.
    #[test]
    fn gains_match_the_seed_recursion() {
        for r in 1..=12usize {
            let tol_rel = if Real::EPSILON > 1e-10 {
                (6 * r + 6) as Real * Real::EPSILON
            } else {
                1e-12
            };
            for p in [1.0, 50.0, 500.0] {
                // c_j = binom(r, j) p^(r-j); MATLAB order: c_{r-1}, ..., c_0.
                let c: std::vec::Vec<Real> = (0..r)
                    .rev()
                    .map(|j| binom(r as u64, j as u64) * libm_pow(p, (r - j) as i32))
                    .collect();
                let mut k_seed = std::vec![0.0; r];
                gains_from_coefficients(&c, &mut k_seed);
                let mut k = std::vec![0.0; r];
                gains_all_poles_at(p, &mut k);
                for i in 0..r {
                    assert!(
                        (k[i] - k_seed[i]).abs() <= tol_rel * k[i].abs(),
                        "r={r} p={p} i={i}: {} vs {}",
                        k[i],
                        k_seed[i]
                    );
                }
                for j in 0..r {
                    let prod: Real = k[j..].iter().product();
                    let cj = binom(r as u64, j as u64) * libm_pow(p, (r - j) as i32);
                    assert!(
                        (prod - cj).abs() <= tol_rel * cj,
                        "r={r} j={j}: {prod} vs {cj}"
                    );
                }
            }
        }
        let mut k = [0.0; 1];
        gains_all_poles_at(50.0, &mut k);
        assert_eq!(k, [50.0]);
    }

    /// x^n by repeated multiplication (shared with the estimator's tests).
    pub(in crate::control::estimator) fn libm_pow(x: Real, n: i32) -> Real {
        (0..n).fold(1.0, |a, _| a * x)
    }
}
