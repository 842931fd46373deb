//! Helpers shared by the closed-loop integration tests.
#![allow(dead_code)]

use sitl::headless::runner::{run_scenario, RunResult};
use sitl::headless::scenario::Scenario;
use std::path::PathBuf;

/// A shipped scenario, `rel` relative to `scenarios/`.
pub fn scenario(rel: &str) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(rel);
    Scenario::from_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Run a scenario that must run.
pub fn run(sc: &Scenario) -> RunResult {
    run_scenario(sc).unwrap_or_else(|e| panic!("run: {e}"))
}

/// Euclidean norm of a 3-array (the library's, re-exported for the tests).
#[allow(unused_imports)]
pub use sitl::headless::output::norm;

/// Assert that a finished `octolink` command succeeded, showing its stderr otherwise.
pub fn assert_success(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
