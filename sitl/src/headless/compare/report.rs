//! Comparison reports: the Markdown tables, the CSV and one overlay figure per case (drawn by
//! [`crate::headless::plot`]).
//!
//! May use the parent [`super`] (runs, cases, names), [`crate::headless::plot`],
//! [`crate::headless::output`] and [`crate::headless::error`] only.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::headless::error::RunError;
use crate::headless::output::{norm, Row};
use crate::headless::plot::{draw_grid, Chart, Line};

use super::{controller_name, Case, CompareResult, CompareRun, Disturbance};

fn num(v: f64) -> String {
    if !v.is_finite() {
        "not finite".into()
    } else if v != 0.0 && !(1e-3..1e4).contains(&v.abs()) {
        format!("{v:.2e}")
    } else {
        format!("{v:.3}")
    }
}

/// "yes", or "no" with the reason (an RPY singularity and when, or divergence).
fn stable_text(r: &CompareResult) -> String {
    match (&r.failure, r.stable) {
        (Some(f), _) if f.contains("singularity") => {
            let t = f
                .strip_prefix("t = ")
                .and_then(|rest| rest.split(" s:").next())
                .unwrap_or("?");
            format!("**no**: RPY singularity at t = {t} s")
        }
        (Some(f), _) => format!("**no**: {f}"),
        (None, true) => "yes".to_string(),
        (None, false) => "**no**: diverged".to_string(),
    }
}

/// The results as a Markdown table.
pub fn table_markdown(results: &[CompareResult]) -> String {
    let mut s = String::new();
    s.push_str(
        "| case | disturbance | controller | max ‖e_p‖ (m) | RMS ‖e_p‖ (m) | final ‖e_p‖ (m) | \
         max ‖e_R‖ | RMS ‖e_R‖ | RMS (u_T − m g) (N) | RMS ‖τ‖ (N m) | max ‖τ‖ (N m) | stable |\n",
    );
    s.push_str("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|:---:|\n");
    for r in results {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {} | {} | {} | {} |",
            r.case.name(),
            r.disturbance.name(),
            controller_name(r.controller),
            r.max_position_error_m,
            r.rms_position_error_m,
            r.final_position_error_m,
            r.max_attitude_error,
            r.rms_attitude_error,
            num(r.rms_thrust_deviation_n),
            num(r.rms_torque_nm),
            num(r.max_torque_nm),
            stable_text(r)
        );
    }
    s
}

fn csv(results: &[CompareResult]) -> String {
    let mut s = String::from(
        "case,disturbance,controller,stable,max_position_error_m,rms_position_error_m,final_position_error_m,\
         max_attitude_error,rms_attitude_error,rms_thrust_deviation_n,rms_torque_nm,max_torque_nm\n",
    );
    for r in results {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            r.case.name(),
            r.disturbance.name(),
            controller_name(r.controller),
            r.stable,
            r.max_position_error_m,
            r.rms_position_error_m,
            r.final_position_error_m,
            r.max_attitude_error,
            r.rms_attitude_error,
            r.rms_thrust_deviation_n,
            r.rms_torque_nm,
            r.max_torque_nm
        );
    }
    s
}

/// Write `comparison.md`, `comparison.csv` and `compare_<case>.png` into `dir`, and
/// `comparison_components.md` for `components` ([`super::run_components`]) when not empty.
pub fn write_outputs(
    dir: &Path,
    runs: &[CompareRun],
    components: &[CompareRun],
) -> Result<Vec<PathBuf>, RunError> {
    std::fs::create_dir_all(dir).map_err(|e| RunError::io(dir, e))?;
    let results: Vec<CompareResult> = runs.iter().map(|r| r.result.clone()).collect();
    let mut written = Vec::new();
    let md = dir.join("comparison.md");
    std::fs::write(&md, table_markdown(&results)).map_err(|e| RunError::io(&md, e))?;
    written.push(md);
    if !components.is_empty() {
        let c: Vec<CompareResult> = components.iter().map(|r| r.result.clone()).collect();
        let md = dir.join("comparison_components.md");
        std::fs::write(&md, table_markdown(&c)).map_err(|e| RunError::io(&md, e))?;
        written.push(md);
    }
    let c = dir.join("comparison.csv");
    std::fs::write(&c, csv(&results)).map_err(|e| RunError::io(&c, e))?;
    written.push(c);
    for case in Case::ALL {
        let mut charts = Vec::new();
        let mut t_end: f64 = 0.0;
        for (what, unit, f) in [
            (
                "log10 ||e_p||",
                "log10 m",
                (|r: &Row| norm(&r.pos_err_m)) as fn(&Row) -> f64,
            ),
            ("log10 ||e_R||", "log10 (-)", |r: &Row| norm(&r.att_err)),
        ] {
            for dist in Disturbance::ALL {
                let lines = runs
                    .iter()
                    .filter(|r| r.result.case == case && r.result.disturbance == dist)
                    .map(|r| {
                        t_end = t_end.max(r.rows.last().map_or(0.0, |x| x.time_s));
                        Line {
                            label: controller_name(r.result.controller).to_string(),
                            points: r
                                .rows
                                .iter()
                                .map(|x| (x.time_s, f(x).max(1e-12).log10()))
                                .collect(),
                            ..Line::default()
                        }
                    })
                    .collect();
                charts.push(Chart {
                    title: format!("{}: {what}, {}", case.name(), dist.name()),
                    y_label: unit.to_string(),
                    lines,
                    y_range: Some((-9.0, 1.0)),
                });
            }
        }
        let path = dir.join(format!("compare_{}.png", case.name()));
        draw_grid(&path, &charts, 3, (0.0, t_end.max(1.0)), "time [s]")?;
        written.push(path);
    }
    Ok(written)
}
