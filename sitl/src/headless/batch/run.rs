//! Running samples: each sample builds its scenario ([`Campaign::scenario`]) and flies it with
//! the headless runner; the samples of a range run in parallel on rayon's pool (all cores unless
//! `jobs` says otherwise) and come back ordered by index, whatever order they finished in.
//!
//! May use [`crate::headless::runner`], [`crate::headless::progress`], `rayon` and the siblings
//! only.

use std::ops::Range;

use rayon::prelude::*;

use super::results::{make_row, Outcome, ResultRow};
use super::{BatchError, Campaign};
use crate::headless::progress::Progress;
use crate::headless::runner::run_scenario;

/// Run sample `index` alone and make its row.
pub fn run_sample(c: &Campaign, index: usize) -> ResultRow {
    let values = c.values(index);
    match c.scenario(index) {
        Err(m) => make_row(&c.spec, index, &values, Outcome::Invalid(&m)),
        Ok(sc) => match run_scenario(&sc) {
            Err(e) => make_row(&c.spec, index, &values, Outcome::Error(&e.to_string())),
            Ok(r) => make_row(
                &c.spec,
                index,
                &values,
                Outcome::Ran {
                    summary: &r.summary,
                    failure: r.failure.as_deref(),
                },
            ),
        },
    }
}

/// Run the samples of `range` on `jobs` threads (`None` = one per core), counting on `progress`.
pub fn run_range(
    c: &Campaign,
    range: Range<usize>,
    jobs: Option<usize>,
    progress: &Progress,
) -> Result<Vec<ResultRow>, BatchError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()
        .map_err(|e| BatchError::Output(format!("cannot start the thread pool: {e}")))?;
    let rows = pool.install(|| {
        range
            .into_par_iter()
            .map(|k| {
                let row = run_sample(c, k);
                progress.inc();
                row
            })
            .collect::<Vec<_>>()
    });
    progress.finish();
    Ok(rows)
}
