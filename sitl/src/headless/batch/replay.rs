//! `octolink batch replay SPEC --index K`: sample K alone, written as `octolink run` writes a
//! run (`summary.json`, `timeseries.csv`, the PNG plots) plus `scenario.toml`, the sample's
//! scenario as TOML. The summary's figures are those of row K of `results.csv`.
//!
//! May use [`crate::headless::runner`], [`crate::headless::output`] and the siblings only.

use std::path::Path;

use super::{BatchError, Campaign};
use crate::headless::output::Summary;
use crate::headless::runner::run_scenario;

/// Run sample `index` of `c` and write its run into `out` (created).
pub fn replay(c: &Campaign, index: usize, out: &Path) -> Result<Summary, BatchError> {
    let total = c.spec.total();
    if index >= total {
        return Err(BatchError::Spec {
            key: "--index".into(),
            message: format!("must be < {total} (the campaign's samples), got {index}"),
        });
    }
    let sc = c.scenario(index).map_err(|m| BatchError::Spec {
        key: format!("sample {index}"),
        message: format!("makes an invalid scenario: {m}"),
    })?;
    let run = run_scenario(&sc).map_err(|e| BatchError::Output(format!("run: {e}")))?;
    let output = |e: crate::headless::output::OutputError| BatchError::Output(e.to_string());
    std::fs::create_dir_all(out).map_err(|e| BatchError::io(out, e))?;
    let p = out.join("scenario.toml");
    std::fs::write(&p, sc.to_toml_string()).map_err(|e| BatchError::io(&p, e))?;
    let mut summary = run.summary;
    if summary.scenario.is_empty() {
        summary.scenario = sc.display_name().to_string();
    }
    summary.write(out.join("summary.json")).map_err(output)?;
    run.recorder
        .write_csv(out.join("timeseries.csv"))
        .map_err(output)?;
    run.recorder.write_plots(out).map_err(output)?;
    Ok(summary)
}
