//! `octolink sweep`: the momentum-based estimator's order r and pole p (seed Ex. 4, Figs. 3-9).
//!
//! Every (r, p) of the grid (default r in {1, 5, 30, 100, 130} x p in {1, 50, 500} rad/s) runs
//! the Ex. 4 scenario (`scenarios/seed/ex4-estimator.toml`: hover, nominal 1.5 kg, true 1.25 kg,
//! [0.5, 0.5, 0] N and a 0.2 N m yaw torque, no compensation) with that estimator, for long enough
//! for G(s) = p^r / (s + p)^r to settle (about (r + 4 sqrt(r) + 4) / p, at least 10 s). Measured
//! against the true generalized wrench at the end of the run, [`expected_wrench`]:
//!
//! - **settling time**: from when on all six components stay within 2 % of the truth (at least
//!   10 mN, 1 mN m);
//! - **overshoot**: the largest excursion beyond the truth, in % of it, over the components whose
//!   truth is at least 0.1 (N or N m): f_x, f_y, f_z, tau_yaw;
//! - **delay**: when f_x first reaches half its true value (t_50), next to the t_50 of the
//!   continuous G(s) (the median of a Gamma(r, p) distribution) for the same step;
//! - **stable**: every estimate stays finite and within 100 times the largest true component.
//!
//! [`write_outputs`] writes `sweep.md` (the table), `sweep.csv`, overlay figures
//! (`sweep_r1.png`: r = 1, every p; `sweep_p<P>.png`: every r at one p) and, for the seven cases
//! of the seed's Figs. 3-9, `wrench_r<R>_p<P>.png`.

//!
//! Submodules: [`analytic`] (the theory), [`report`] (table, CSV, figures). This module owns the
//! cases, their runs and figures of merit. May use [`crate::headless::runner`],
//! [`crate::headless::progress`],
//! [`crate::headless::scenario`], [`crate::headless::output`], [`crate::headless::plot`] (through
//! `report`) and `firmware` only.

pub mod analytic;
pub mod report;

pub use analytic::{
    analytic_delay_s, analytic_step_response, recursion_spectral_radius, rounding_gain,
};
pub use report::{table_markdown, write_outputs, write_step_response_figure};

use crate::headless::error::RunError;
use crate::headless::output::Row;
use crate::headless::progress::Progress;
use crate::headless::runner::run_scenario;
use crate::headless::scenario::Scenario;
use firmware::GRAVITY_M_S2;

/// Orders of the sweep (seed Figs. 4, 6-9).
pub const ORDERS: [u32; 5] = [1, 5, 30, 100, 130];
/// Poles of the sweep, rad/s (seed Figs. 3-5).
pub const POLES: [f64; 3] = [1.0, 50.0, 500.0];
/// The (r, p) cases of the seed's Figs. 3-9.
pub const SEED_FIGURES: [(u32, f64); 7] = [
    (1, 1.0),
    (1, 50.0),
    (1, 500.0),
    (5, 50.0),
    (30, 50.0),
    (100, 50.0),
    (130, 50.0),
];

/// Component names of the estimated wrench [f (NED); tau (generalized RPY)].
pub const COMPONENTS: [&str; 6] = [
    "f_x (N)",
    "f_y (N)",
    "f_z (N)",
    "tau_roll (N m)",
    "tau_pitch (N m)",
    "tau_yaw (N m)",
];

/// One case of the sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepResult {
    /// Order r.
    pub order: u32,
    /// Pole p, rad/s.
    pub pole: f64,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Estimator sample time T_s, s.
    pub dt_s: f64,
    /// Time after which all components stay in the band around the truth, s; `None` = never.
    pub settling_time_s: Option<f64>,
    /// Largest excursion beyond the truth, % of it; `None` when unstable.
    pub overshoot_pct: Option<f64>,
    /// t_50 of f_x, s; `None` when it never got there.
    pub delay_s: Option<f64>,
    /// t_50 of the continuous p^r / (s + p)^r for a step, s.
    pub delay_analytic_s: f64,
    /// The estimate stayed finite and bounded.
    pub stable: bool,
    /// Largest |estimate - truth| over the last 20 % of the run and the six components (N or
    /// N m): what is left once settled (rounding noise for large r); infinite when not finite.
    pub final_error: f64,
    /// The true wrench the estimate is compared with (see [`expected_wrench`]).
    pub expected: [f64; 6],
    /// Largest |eigenvalue| of the recursion's r x r matrix as computed in f64 (the exact
    /// value is 1 - p T_s for every eigenvalue; see [`recursion_spectral_radius`]).
    pub recursion_max_eig: f64,
    /// Largest |estimate| a unit error in one gamma_i produces later ([`rounding_gain`]).
    pub rounding_gain: f64,
}

/// A case with its recorded rows (for the figures).
#[derive(Clone, Debug)]
pub struct SweepRun {
    /// Figures of merit.
    pub result: SweepResult,
    /// Recorded rows (time, estimate, attitude, ...).
    pub rows: Vec<Row>,
}

/// Simulated time for case (r, p): about 1.5 times the settling of p^r/(s+p)^r, >= 10 s, <= 400 s.
pub fn case_duration_s(order: u32, pole: f64) -> f64 {
    let r = f64::from(order);
    (1.5 * (r + 4.0 * r.sqrt() + 4.0) / pole).clamp(10.0, 400.0)
}

/// The true generalized wrench at the end of a run of `sc`: f = plant force + (m_true - m) g e3
/// (NED; the estimator uses the nominal mass), tau = Q(eta)^T tau_ext at the final attitude
/// (a body torque seen in RPY coordinates; seed eq. 17).
pub fn expected_wrench(sc: &Scenario, last: &Row) -> [f64; 6] {
    let f = sc.plant.force_ned_n;
    let dm = sc.plant_mass_kg() - sc.vehicle.mass_kg;
    let eta = firmware::Vec3::from(last.euler_rpy_rad);
    let tau = firmware::control::rpy::generalized_from_body_torque(
        &eta,
        &firmware::Vec3::from(sc.plant.torque_frd_nm),
    );
    [f[0], f[1], f[2] + dm * GRAVITY_M_S2, tau.x, tau.y, tau.z]
}

/// Figures of merit of a recorded run against `expected` (see the module documentation).
/// `dt_s` is the estimator's sample time.
pub fn evaluate(order: u32, pole: f64, dt_s: f64, rows: &[Row], expected: [f64; 6]) -> SweepResult {
    let scale = expected.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let stable = rows.iter().all(|r| {
        r.est6()
            .iter()
            .all(|v| v.is_finite() && v.abs() <= 100.0 * scale)
    });
    let band: Vec<f64> = expected
        .iter()
        .enumerate()
        .map(|(k, e)| (0.02 * e.abs()).max(if k < 3 { 0.01 } else { 0.001 }))
        .collect();
    let inside = |r: &Row| {
        r.est6()
            .iter()
            .zip(expected.iter().zip(band.iter()))
            .all(|(v, (e, b))| (v - e).abs() <= *b)
    };
    let settling_time_s = match rows.last() {
        Some(last) if stable && inside(last) => {
            let mut t = last.time_s;
            for r in rows.iter().rev() {
                if !inside(r) {
                    break;
                }
                t = r.time_s;
            }
            Some(t)
        }
        _ => None,
    };
    let overshoot_pct = stable.then(|| {
        let mut worst = 0.0f64;
        for (k, e) in expected.iter().enumerate() {
            if e.abs() < 0.1 {
                continue;
            }
            for r in rows {
                let v = r.est6()[k];
                worst = worst.max((v * e.signum() - e.abs()) / e.abs());
            }
        }
        100.0 * worst
    });
    let delay_s = rows
        .iter()
        .find(|r| r.est_force_n[0] * expected[0].signum() >= 0.5 * expected[0].abs())
        .map(|r| r.time_s);
    let t_end = rows.last().map_or(0.0, |r| r.time_s);
    let final_error = if rows.is_empty() {
        f64::INFINITY
    } else {
        rows.iter()
            .filter(|r| r.time_s >= 0.8 * t_end)
            .flat_map(|r| {
                r.est6().into_iter().zip(expected).map(|(v, e)| {
                    if v.is_finite() {
                        (v - e).abs()
                    } else {
                        f64::INFINITY
                    }
                })
            })
            .fold(0.0, f64::max)
    };
    SweepResult {
        order,
        pole,
        duration_s: rows.last().map_or(0.0, |r| r.time_s),
        dt_s,
        settling_time_s,
        overshoot_pct,
        delay_s,
        delay_analytic_s: analytic_delay_s(order, pole),
        stable,
        final_error,
        expected,
        recursion_max_eig: recursion_spectral_radius(order, pole, dt_s),
        rounding_gain: rounding_gain(
            order,
            pole,
            dt_s,
            (((4.0 * analytic_delay_s(order, pole) + 10.0 / pole) / dt_s) as usize).min(200_000),
        ),
    }
}

/// Run one case on `base` (the Ex. 4 scenario) with order r and pole p.
pub fn run_case(base: &Scenario, order: u32, pole: f64) -> Result<SweepRun, RunError> {
    let mut sc = base.clone();
    sc.estimator.enabled = true;
    sc.estimator.compensate = false;
    sc.estimator.order = order;
    sc.estimator.pole = pole;
    sc.duration_s = case_duration_s(order, pole);
    // At most ~40 000 recorded rows; 1 kHz for the short cases.
    let rate = sc.controller.rate_hz;
    sc.output.record_rate_hz = if sc.duration_s <= 40.0 {
        rate
    } else {
        (1..=rate)
            .rev()
            .find(|h| rate.is_multiple_of(*h) && sc.duration_s * f64::from(*h) <= 40_000.0)
            .unwrap_or(1)
    };
    sc.name = Some(format!("sweep-r{order}-p{pole}"));
    sc.validate()?;
    let run = run_scenario(&sc)?;
    let rows: Vec<Row> = run.recorder.output_rows().copied().collect();
    let last = rows.last().ok_or(RunError::NoSamples)?;
    // The truth at the end: the vehicle's final attitude (a diverged estimate does not move the
    // vehicle, the estimator is not fed back).
    let expected = expected_wrench(&sc, last);
    Ok(SweepRun {
        result: evaluate(order, pole, sc.controller_dt_s(), &rows, expected),
        rows,
    })
}

/// Every (r, p) of `orders` x `poles` on `base`, one `progress` step per case.
pub fn run_sweep(
    base: &Scenario,
    orders: &[u32],
    poles: &[f64],
    progress: &Progress,
) -> Result<Vec<SweepRun>, RunError> {
    let mut out = Vec::new();
    for &p in poles {
        for &r in orders {
            out.push(run_case(base, r, p)?);
            progress.inc();
        }
    }
    progress.finish();
    Ok(out)
}

/// The estimate's step response on `base` without model error (plant mass = nominal, no torque,
/// the force of `base` as a step at t = 0, no compensation): (t, f_x_hat / f_x) of the recorded
/// rows, to compare with [`analytic_step_response`].
pub fn step_response(
    base: &Scenario,
    order: u32,
    pole: f64,
    duration_s: f64,
) -> Result<Vec<(f64, f64)>, RunError> {
    let mut sc = base.clone();
    sc.plant.mass_kg = None;
    sc.plant.inertia_kgm2 = None;
    sc.plant.torque_frd_nm = [0.0; 3];
    if sc.plant.force_ned_n[0] == 0.0 {
        sc.plant.force_ned_n[0] = 0.5;
    }
    let fx = sc.plant.force_ned_n[0];
    sc.estimator.enabled = true;
    sc.estimator.compensate = false;
    sc.estimator.order = order;
    sc.estimator.pole = pole;
    sc.duration_s = duration_s;
    sc.output.record_rate_hz = sc.controller.rate_hz;
    sc.validate()?;
    let run = run_scenario(&sc)?;
    Ok(run
        .recorder
        .output_rows()
        .map(|r| (r.time_s, r.est_force_n[0] / fx))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analytic_response_and_delay() {
        // r = 1: 1 - exp(-p t); t50 = ln 2 / p.
        assert!((analytic_step_response(1, 50.0, 0.02) - (1.0 - (-1.0f64).exp())).abs() < 1e-12);
        assert!((analytic_delay_s(1, 50.0) - 2f64.ln() / 50.0).abs() < 1e-9);
        // r = 3: 1 - e^-x (1 + x + x^2/2).
        let x: f64 = 2.0;
        let y = 1.0 - (-x).exp() * (1.0 + x + x * x / 2.0);
        assert!((analytic_step_response(3, 50.0, x / 50.0) - y).abs() < 1e-12);
        // The median of Gamma(r, p) is close to (r - 1/3) / p.
        let d = analytic_delay_s(130, 50.0);
        assert!((d - (130.0 - 1.0 / 3.0) / 50.0).abs() < 1e-3, "{d}");
    }

    #[test]
    fn durations_cover_the_settling() {
        assert_eq!(case_duration_s(1, 50.0), 10.0);
        assert!(case_duration_s(130, 1.0) > 200.0);
        assert!(case_duration_s(130, 1.0) <= 400.0);
    }
}
