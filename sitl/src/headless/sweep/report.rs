//! Sweep reports: the Markdown table, the CSV and the overlay figures (drawn by
//! [`crate::headless::plot`]) of a set of [`SweepRun`]s, and the step-response figure.
//!
//! May use the parent [`super`] (runs, constants), [`crate::headless::plot`],
//! [`crate::headless::error`] and [`crate::headless::scenario`] only.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::headless::error::RunError;
use crate::headless::plot::{draw_grid, Chart, Line};
use crate::headless::scenario::Scenario;

use super::analytic::analytic_step_response;
use super::{step_response, SweepResult, SweepRun, COMPONENTS, SEED_FIGURES};

fn opt(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) => format!("{x:.digits$}"),
        None => "—".to_string(),
    }
}

/// The results as a Markdown table.
pub fn table_markdown(results: &[SweepResult]) -> String {
    let mut s = String::new();
    s.push_str(
        "| r | p (rad/s) | settling time (s) | overshoot (%) | delay t50 of f_x (s) | \
         t50 of p^r/(s+p)^r (s) | bounded | residual error | max abs eig in f64 (exact) | \
         rounding gain |\n",
    );
    s.push_str("|---:|---:|---:|---:|---:|---:|:---:|---:|---:|---:|\n");
    for r in results {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.3} | {} | {} | {:.4} ({:.4}) | {:.1e} |",
            r.order,
            r.pole,
            opt(r.settling_time_s, 3),
            opt(r.overshoot_pct, 1),
            opt(r.delay_s, 3),
            r.delay_analytic_s,
            if r.stable { "yes" } else { "**no**" },
            if r.final_error.is_finite() {
                format!("{:.1e}", r.final_error)
            } else {
                "not finite".to_string()
            },
            r.recursion_max_eig,
            1.0 - r.pole * r.dt_s,
            r.rounding_gain
        );
    }
    s
}

fn csv(results: &[SweepResult]) -> String {
    let mut s = String::from(
        "order,pole_rad_s,duration_s,settling_time_s,overshoot_pct,delay_s,delay_analytic_s,stable,final_error,recursion_max_eig,rounding_gain\n",
    );
    let o = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
    for r in results {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{}",
            r.order,
            r.pole,
            r.duration_s,
            o(r.settling_time_s),
            o(r.overshoot_pct),
            o(r.delay_s),
            r.delay_analytic_s,
            r.stable,
            r.final_error,
            r.recursion_max_eig,
            r.rounding_gain
        );
    }
    s
}

/// Six charts (one per wrench component) with one line per run, and the truth dashed in grey
/// as a line labelled "true".
fn wrench_charts(runs: &[&SweepRun], label: impl Fn(&SweepResult) -> String) -> Vec<Chart> {
    (0..6)
        .map(|k| {
            let mut lines: Vec<Line> = runs
                .iter()
                .map(|run| Line {
                    label: label(&run.result),
                    points: run.rows.iter().map(|r| (r.time_s, r.est6()[k])).collect(),
                    ..Line::default()
                })
                .collect();
            if let Some(first) = runs.first() {
                let e = first.result.expected[k];
                let t_end = runs.iter().map(|r| r.result.duration_s).fold(0.0, f64::max);
                lines.push(Line {
                    label: "true".into(),
                    points: (0..=400)
                        .map(|i| (t_end * f64::from(i) / 400.0, e))
                        .collect(),
                    ..Line::default()
                });
            }
            let e = runs.first().map_or(1.0, |r| r.result.expected[k]);
            // A diverging case must not squash the others: a range around the truth.
            let span = e.abs().max(if k < 3 { 0.5 } else { 0.05 });
            Chart {
                title: format!("estimated {}", COMPONENTS[k]),
                y_label: COMPONENTS[k].to_string(),
                lines,
                y_range: Some((e - 1.6 * span, e + 1.6 * span)),
            }
        })
        .collect()
}

/// Write `sweep.md`, `sweep.csv` and the figures into `dir` (created if missing).
pub fn write_outputs(dir: &Path, runs: &[SweepRun]) -> Result<Vec<PathBuf>, RunError> {
    std::fs::create_dir_all(dir).map_err(|e| RunError::io(dir, e))?;
    let mut written = Vec::new();
    let results: Vec<SweepResult> = runs.iter().map(|r| r.result.clone()).collect();
    let md = dir.join("sweep.md");
    std::fs::write(&md, table_markdown(&results)).map_err(|e| RunError::io(&md, e))?;
    written.push(md);
    let c = dir.join("sweep.csv");
    std::fs::write(&c, csv(&results)).map_err(|e| RunError::io(&c, e))?;
    written.push(c);

    let mut poles: Vec<f64> = results.iter().map(|r| r.pole).collect();
    poles.sort_by(f64::total_cmp);
    poles.dedup();
    // r = 1, every p.
    let r1: Vec<&SweepRun> = runs.iter().filter(|r| r.result.order == 1).collect();
    if !r1.is_empty() {
        let path = dir.join("sweep_r1.png");
        let t_end = 8.0;
        draw_grid(
            &path,
            &wrench_charts(&r1, |r| format!("p = {}", r.pole)),
            3,
            (0.0, t_end),
            "time [s]",
        )?;
        written.push(path);
    }
    for p in &poles {
        let at_p: Vec<&SweepRun> = runs.iter().filter(|r| r.result.pole == *p).collect();
        if at_p.len() < 2 {
            continue;
        }
        let t_end = at_p
            .iter()
            .map(|r| r.result.delay_analytic_s * 2.0 + 4.0 / p)
            .fold(0.0, f64::max)
            .min(at_p.iter().map(|r| r.result.duration_s).fold(0.0, f64::max));
        let path = dir.join(format!("sweep_p{p}.png"));
        draw_grid(
            &path,
            &wrench_charts(&at_p, |r| format!("r = {}", r.order)),
            3,
            (0.0, t_end.max(0.1)),
            "time [s]",
        )?;
        written.push(path);
    }
    for (order, pole) in SEED_FIGURES {
        if let Some(run) = runs
            .iter()
            .find(|r| r.result.order == order && r.result.pole == pole)
        {
            let path = dir.join(format!("wrench_r{order}_p{pole}.png"));
            let t_end =
                (run.result.delay_analytic_s * 3.0 + 5.0 / pole).clamp(1.0, run.result.duration_s);
            draw_grid(
                &path,
                &wrench_charts(&[run], |r| format!("r = {}, p = {}", r.order, r.pole)),
                3,
                (0.0, t_end),
                "time [s]",
            )?;
            written.push(path);
        }
    }
    Ok(written)
}

/// Figure: simulated step responses against p^r/(s+p)^r for each (r, p) in `cases`.
pub fn write_step_response_figure(
    path: &Path,
    base: &Scenario,
    cases: &[(u32, f64)],
    duration_s: f64,
) -> Result<(), RunError> {
    let mut lines = Vec::new();
    for &(r, p) in cases {
        let sim = step_response(base, r, p, duration_s)?;
        let analytic: Vec<(f64, f64)> = sim
            .iter()
            .map(|(t, _)| (*t, analytic_step_response(r, p, *t)))
            .collect();
        lines.push(Line {
            label: format!("simulated r = {r}, p = {p}"),
            points: sim,
            ..Line::default()
        });
        lines.push(Line {
            label: format!("p^r/(s+p)^r, r = {r}"),
            points: analytic,
            ..Line::default()
        });
    }
    draw_grid(
        path,
        &[Chart {
            title: "f_x estimate / f_x for a step force: simulation vs. analytic".into(),
            y_label: "f_x_hat / f_x (-)".into(),
            lines,
            y_range: Some((-0.05, 1.1)),
        }],
        1,
        (0.0, duration_s),
        "time [s]",
    )
    .map_err(RunError::from)
}
