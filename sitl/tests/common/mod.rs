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

/// What `octolink run FILE --out DIR` did with a scenario file `name` holding `text`, both in a
/// fresh temporary directory: exit code, stderr, stdout, and whether DIR exists afterwards.
pub struct FileRun {
    /// Exit status code (`None`: killed by a signal).
    pub code: Option<i32>,
    /// Standard error, lossy UTF-8.
    pub stderr: String,
    /// Standard output, bytes.
    pub stdout: Vec<u8>,
    /// Whether the `--out` directory was created.
    pub wrote_out_dir: bool,
}

/// Run the `octolink` binary on a scenario written from `text` (see [`FileRun`]).
pub fn run_file(name: &str, text: &str) -> FileRun {
    let dir = tempfile::tempdir().unwrap();
    let scen = dir.path().join(name);
    std::fs::write(&scen, text).unwrap();
    let out_dir = dir.path().join("results");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_octolink"))
        .arg("run")
        .arg(&scen)
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    FileRun {
        code: out.status.code(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        stdout: out.stdout,
        wrote_out_dir: out_dir.exists(),
    }
}
