//! Tests of the momentum-based estimator: gains, step response against the analytic law,
//! mass estimate, start in flight and gaps.

use super::gains::tests::{binom, libm_pow};
use super::*;
use crate::control::rpy::inertia_matrix;

fn params(order: usize, pole: Real) -> EstimatorParams {
    EstimatorParams {
        mass_kg: 1.5,
        inertia_frd_kgm2: Mat3::from_diagonal(&Vec3::new(1.2416, 1.2416, 2.4832)),
        order,
        pole_rad_s: pole,
        dt_s: 1e-3,
    }
}

extern crate std;

/// Rounding bound of the step response after `steps` samples, relative to the step (f32; the
/// f64 figures are the old ones). The estimator integrates momentum increments
/// q(k) - q(k-1) = f T_s (seed eq. 36), each from a momentum |q| <= |f| t_max rounded to 2 eps
/// (the test plant's `v +=` and `m v`): an error of 2 eps |f| t_max / (|f| T_s) = 2 eps `steps`
/// relative to the step, a force error the observer follows with DC gain 1. Doubled for the
/// estimator's own roundings (r stages, each below the plant's): 4 eps `steps`; a ratio of two
/// components doubles that, and the reference `binomial_cdf_at_least` (k + 2r roundings of terms
/// summing to at most 1) adds (steps + 2r) eps: within 8 eps `steps` (1.9e-3 for 2000 samples;
/// the Binomial-Poisson gap the test checks is 1.3e-3 to 1.3e-2).
fn response_tol(steps: usize, f64_tol: Real) -> Real {
    if Real::EPSILON > 1e-10 {
        8.0 * steps as Real * Real::EPSILON
    } else {
        f64_tol
    }
}

/// A point mass hovering with a constant external force, integrated exactly as the estimator
/// discretises (Euler): the estimate is exactly the discrete step response
/// P(Binomial(k, p T_s) >= r), and within O(p T_s) of the continuous P(Poisson(p t) >= r) of
/// p^r / (s + p)^r.
fn step_response(order: usize, pole: Real, steps: usize) -> std::vec::Vec<Real> {
    let prm = params(order, pole);
    let mut est = MomentumEstimator::<8>::new(prm).unwrap();
    let f = Vec3::new(0.5, -0.3, 0.2);
    let hover = Wrench {
        thrust_n: prm.mass_kg * GRAVITY_M_S2,
        torque_frd_nm: Vec3::zeros(),
    };
    let tau_e = Vec3::new(0.0, 0.0, 0.2);
    let mut v = Vec3::zeros();
    // Yaw rate driven by the external generalized torque: M eta_ddot = tau_e at eta = 0.
    let mut eta = Vec3::zeros();
    let mut eta_dot = Vec3::zeros();
    let mut out = std::vec::Vec::new();
    for _ in 0..steps {
        let m = MomentumMeasurement::new(v, eta, eta_dot);
        let w = est.update(&m, &hover).unwrap();
        out.push(w.force_ned_n.x / f.x);
        // Ratios of the other components must be the same response.
        let e = (w.force_ned_n.y / f.y - w.force_ned_n.x / f.x).abs();
        assert!(e < response_tol(steps, 1e-9), "{e}");
        let e = (w.torque_rpy_nm.z / tau_e.z - w.force_ned_n.x / f.x).abs();
        assert!(e < response_tol(steps, 1e-6), "{e}");
        // Exact Euler step of the true dynamics (no rotation needed: yaw only).
        v += f / prm.mass_kg * prm.dt_s;
        let mm = inertia_matrix(&eta, &prm.inertia_frd_kgm2);
        let acc = mm.try_inverse().unwrap() * tau_e;
        // Momentum-consistent update: M is constant for a pure yaw motion at zero roll/pitch.
        eta += eta_dot * prm.dt_s;
        eta_dot += acc * prm.dt_s;
    }
    out
}

fn binomial_cdf_at_least(k: usize, a: Real, r: usize) -> Real {
    // 1 - sum_{i<r} binom(k, i) a^i (1-a)^(k-i)
    let mut s = 0.0;
    for i in 0..r.min(k + 1) {
        s += binom(k as u64, i as u64) * libm_pow(a, i as i32) * libm_pow(1.0 - a, (k - i) as i32);
    }
    1.0 - s
}

fn poisson_at_least(x: Real, r: usize) -> Real {
    let mut term = 1.0;
    let mut s = 0.0;
    for i in 0..r {
        if i > 0 {
            term *= x / i as Real;
        }
        s += term;
    }
    1.0 - nalgebra::ComplexField::exp(-x) * s
}

#[test]
fn step_response_matches_p_over_s_plus_p_to_the_r() {
    for (r, p) in [(1usize, 50.0), (3, 50.0), (1, 5.0), (3, 5.0)] {
        let y = step_response(r, p, 2000);
        let tol = response_tol(2000, 1e-9);
        let ts = 1e-3;
        let mut worst_cont: Real = 0.0;
        for (n, yk) in y.iter().enumerate() {
            // Sample n holds the estimate after n recursion steps: n = 0 is the first call.
            let disc = binomial_cdf_at_least(n, p * ts, r);
            assert!((yk - disc).abs() < tol, "r={r} p={p} n={n}: {yk} vs {disc}");
            worst_cont = worst_cont.max((yk - poisson_at_least(p * n as Real * ts, r)).abs());
        }
        // |Binomial - Poisson| <= a bound of order p T_s.
        assert!(worst_cont < 0.25 * p * ts, "r={r} p={p}: {worst_cont}");
        assert!((y[1999] - 1.0).abs() < 1e-3 || p < 10.0);
    }
}

#[test]
fn estimated_mass_uses_ned_sign() {
    let w = WrenchEstimate {
        force_ned_n: Vec3::new(0.5, 0.5, -0.25 * GRAVITY_M_S2),
        torque_rpy_nm: Vec3::zeros(),
    };
    assert!((w.mass_kg(1.5) - 1.25).abs() < 1e-12);
}

#[test]
fn bad_parameters_are_refused() {
    assert_eq!(
        MomentumEstimator::<4>::new(params(5, 50.0)).unwrap_err(),
        EstimatorError::Order { order: 5, max: 4 }
    );
    assert!(MomentumEstimator::<4>::new(params(0, 50.0)).is_err());
    assert_eq!(
        MomentumEstimator::<4>::new(params(1, 2500.0)).unwrap_err(),
        EstimatorError::Pole
    );
    assert_eq!(
        MomentumEstimator::<4>::new(params(1, Real::NAN)).unwrap_err(),
        EstimatorError::Pole
    );
    let mut p = params(1, 50.0);
    p.mass_kg = -1.0;
    assert_eq!(
        MomentumEstimator::<4>::new(p).unwrap_err(),
        EstimatorError::Mass
    );
    let mut p = params(1, 50.0);
    p.dt_s = 0.0;
    assert_eq!(
        MomentumEstimator::<4>::new(p).unwrap_err(),
        EstimatorError::SampleTime
    );
    // The default capacity takes the seed's r = 130.
    assert!(MomentumEstimator::<MAX_ORDER>::new(params(130, 50.0)).is_ok());
}

/// A measurement that cannot be formed holds the estimate; nothing non-finite gets in.
#[test]
fn hold_and_non_finite_input() {
    let prm = params(1, 50.0);
    let mut est = MomentumEstimator::<2>::new(prm).unwrap();
    let hover = Wrench {
        thrust_n: prm.mass_kg * GRAVITY_M_S2 - 1.0,
        torque_frd_nm: Vec3::zeros(),
    };
    let mut m = MomentumMeasurement::new(Vec3::zeros(), Vec3::zeros(), Vec3::zeros());
    // 1 N of thrust missing (model) plus 1 N of external force down: 2 N net down.
    for _ in 0..200 {
        est.update(&m, &hover).unwrap();
        m.vel_ned_m_s.z += 2.0 / prm.mass_kg * prm.dt_s;
    }
    let held = est.estimate();
    assert!((held.force_ned_n.z - 1.0).abs() < 1e-3, "{held:?}");
    let mut bad = m;
    bad.trig.sin_roll = Real::NAN;
    assert_eq!(est.update(&bad, &hover), Err(RpyError::NonFinite));
    assert_eq!(est.estimate(), held);
    // A jump in momentum across the gap is not taken as an impulse.
    m.vel_ned_m_s.z += 10.0;
    let after = est.update(&m, &hover).unwrap();
    assert_eq!(after, held);
    let next = {
        m.vel_ned_m_s.z += 2.0 / prm.mass_kg * prm.dt_s;
        est.update(&m, &hover).unwrap()
    };
    assert!((next.force_ned_n.z - held.force_ned_n.z).abs() < 1e-3);
}
