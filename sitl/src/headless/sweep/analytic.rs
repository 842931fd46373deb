//! The continuous and discrete theory the sweep is measured against: the step response and delay
//! of G(s) = p^r / (s + p)^r, and the spectral radius and rounding gain of the estimator's
//! discrete recursion.
//!
//! May use `std` only. Orders r >= 1, poles p in rad/s, times in s.

/// P(Poisson(x) >= r) = the step response of p^r/(s+p)^r at t = x/p.
pub fn analytic_step_response(order: u32, pole: f64, t_s: f64) -> f64 {
    let x = pole * t_s;
    if x <= 0.0 {
        return 0.0;
    }
    // Sum the Poisson terms in log space (x and r up to a few hundred).
    let mut log_term = -x; // log(e^-x x^0 / 0!)
    let mut sum = 0.0;
    for i in 0..order {
        if i > 0 {
            log_term += x.ln() - f64::from(i).ln();
        }
        sum += log_term.exp();
    }
    (1.0 - sum).clamp(0.0, 1.0)
}

/// t_50 of the continuous p^r/(s+p)^r (median of Gamma(r, p)), s, by bisection.
pub fn analytic_delay_s(order: u32, pole: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, (f64::from(order) + 10.0) / pole);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if analytic_step_response(order, pole, mid) < 0.5 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The matrix A of the estimator's recursion gamma(k+1) = A gamma(k) + B f (seed eq. 35-36,
/// one wrench component): `A = I + T_s K (S - 1 e_r^T)` with K = diag(k_i) and S the shift.
/// In exact arithmetic every eigenvalue is 1 - p T_s (an r-fold, defective one); this returns the
/// largest modulus nalgebra's Schur decomposition finds in f64. The spread shows how sensitive an
/// r-fold pole is to rounding (a perturbation eps moves it by about eps^(1/r)): above 1 the
/// recursion as computed is unstable.
pub fn recursion_spectral_radius(order: u32, pole: f64, dt_s: f64) -> f64 {
    let r = order as usize;
    let mut k = vec![0.0; r];
    firmware::control::estimator::gains_all_poles_at(pole, &mut k);
    let mut a = nalgebra::DMatrix::<f64>::identity(r, r);
    for i in 0..r {
        a[(i, r - 1)] -= k[i] * dt_s;
        if i > 0 {
            a[(i, i - 1)] += k[i] * dt_s;
        }
    }
    a.complex_eigenvalues()
        .iter()
        .map(|c| c.norm())
        .fold(0.0, f64::max)
}

/// How much the recursion amplifies an error in its state: the largest |gamma_r(k)| over k and
/// over i for gamma(0) = e_i (a unit error in stage i, as rounding makes one every step) and no
/// input, over `steps` steps (i over at most 32 evenly spaced stages). 1 for r = 1; for large r the r-fold pole is so non-normal that this
/// is astronomically large, and the ~1e-16 relative rounding of every step reaches the estimate
/// multiplied by it.
pub fn rounding_gain(order: u32, pole: f64, dt_s: f64, steps: usize) -> f64 {
    let r = order as usize;
    let mut k = vec![0.0; r];
    firmware::control::estimator::gains_all_poles_at(pole, &mut k);
    let mut worst: f64 = 0.0;
    let mut g = vec![0.0; r];
    let n_starts = r.min(32);
    for j in 0..n_starts {
        let start = if n_starts == r {
            j
        } else {
            j * (r - 1) / (n_starts - 1)
        };
        g.iter_mut().for_each(|x| *x = 0.0);
        g[start] = 1.0;
        for _ in 0..steps {
            let est = g[r - 1];
            for i in (1..r).rev() {
                g[i] += k[i] * dt_s * (g[i - 1] - est);
            }
            g[0] -= k[0] * dt_s * est;
            let y = g[r - 1].abs();
            if !y.is_finite() {
                return f64::INFINITY;
            }
            worst = worst.max(y);
        }
    }
    worst
}
