//! The study subcommands of the `octolink` binary: `sweep`, `compare`, `airframe` and `bench`
//! (the headless wing does the work; this file parses nothing and only maps results to exit codes:
//! 0 success, 1 a run or a write failed, 2 bad input).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use sitl::headless::airframe_json::airframe_json;
use sitl::headless::progress::Progress;
use sitl::headless::scenario::{load_airframe, Scenario};

pub(crate) fn cmd_sweep(
    scenario: Option<&Path>,
    out: &Path,
    orders: &[u32],
    poles: &[f64],
) -> ExitCode {
    let path = scenario
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("scenarios/seed/ex4-estimator.toml"));
    let base = match Scenario::from_file(&path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("octolink: error: {e}");
            return ExitCode::from(2);
        }
    };
    let progress = Progress::new("sweep", orders.len() * poles.len());
    let runs = match sitl::headless::sweep::run_sweep(&base, orders, poles, &progress) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("octolink: error: sweep: {e}");
            return ExitCode::from(2);
        }
    };
    if let Err(e) = sitl::headless::sweep::write_outputs(out, &runs) {
        eprintln!("octolink: error: writing results: {e}");
        return ExitCode::from(1);
    }
    let step = out.join("step_response.png");
    if let Err(e) = sitl::headless::sweep::write_step_response_figure(
        &step,
        &base,
        &[(1, 50.0), (3, 50.0)],
        0.3,
    ) {
        eprintln!("octolink: error: writing {}: {e}", step.display());
        return ExitCode::from(1);
    }
    let results: Vec<_> = runs.into_iter().map(|r| r.result).collect();
    print!("{}", sitl::headless::sweep::table_markdown(&results));
    ExitCode::SUCCESS
}

pub(crate) fn cmd_compare(out: &Path) -> ExitCode {
    let progress = Progress::new("compare", sitl::headless::compare::RUNS);
    let both = sitl::headless::compare::run_compare(&progress)
        .and_then(|runs| sitl::headless::compare::run_components(&progress).map(|c| (runs, c)));
    let (runs, components) = match both {
        Ok(r) => r,
        Err(e) => {
            eprintln!("octolink: error: compare: {e}");
            return ExitCode::from(1);
        }
    };
    if let Err(e) = sitl::headless::compare::write_outputs(out, &runs, &components) {
        eprintln!("octolink: error: writing results: {e}");
        return ExitCode::from(1);
    }
    let results: Vec<_> = runs.into_iter().map(|r| r.result).collect();
    print!("{}", sitl::headless::compare::table_markdown(&results));
    let components: Vec<_> = components.into_iter().map(|r| r.result).collect();
    println!();
    print!("{}", sitl::headless::compare::table_markdown(&components));
    ExitCode::SUCCESS
}

pub(crate) fn cmd_airframe(spec: &str) -> ExitCode {
    match load_airframe(spec, None) {
        Ok((name, airframe)) => {
            println!("{}", airframe_json(&name, &airframe));
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("octolink: error: {e}");
            ExitCode::from(2)
        }
    }
}

/// Seed Ex. 5, the default scenario of `octolink bench`.
const EX5_SCENARIO: &str = include_str!("../../scenarios/seed/ex5-geometric.toml");

pub(crate) fn cmd_bench(scenario: Option<&Path>, runs: u32) -> ExitCode {
    let sc = match scenario {
        Some(p) => Scenario::from_file(p),
        None => Scenario::from_toml_str(EX5_SCENARIO),
    };
    let sc = match sc {
        Ok(s) => s,
        Err(e) => {
            eprintln!("octolink: error: {e}");
            return ExitCode::from(2);
        }
    };
    match sitl::headless::bench::run_bench(&sc, runs as usize) {
        Ok(report) => {
            println!("{report}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("octolink: error: bench: {e}");
            ExitCode::from(1)
        }
    }
}
