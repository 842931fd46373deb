//! Builds the shared core source (`../src`) with `Real = f32`: sets `--cfg octolink_f32` for the
//! library, its unit tests and its integration tests, and writes `$OUT_DIR/shared_tests.rs`, one
//! `#[path] mod` per file of `../tests/*.rs`, which `tests/shared.rs` includes: every firmware
//! integration test also runs against the f32 core, a new test file included without an edit here
//! (docs/scalar.md).
//!
//! On a bare-metal target it also sets up the link of the embedded example
//! (`../examples/embedded_flight/`, docs/embedded.md): `memory.x` (QEMU mps2-an386) on the
//! linker's search path with `device.x` (the board's interrupt handlers, for cortex-m-rt's
//! `device` feature), cortex-m-rt's `link.x` as the script. `OCTOLINK_PANIC_REPORT=1` makes
//! the example print a panic instead of failing the link on a panic path (to find the path).
use std::fmt::Write as _;
use std::path::Path;

fn main() {
    println!("cargo::rustc-check-cfg=cfg(octolink_f32)");
    println!("cargo::rustc-cfg=octolink_f32");
    println!("cargo::rerun-if-changed=build.rs");
    size_profile();
    embedded_example_link();
    let manifest = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let tests = Path::new(&manifest).join("../tests");
    println!("cargo::rerun-if-changed={}", tests.display());
    let mut files: Vec<_> = std::fs::read_dir(&tests)
        .expect("firmware/tests exists")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "rs"))
        .collect();
    files.sort();
    let mut out = String::new();
    for f in &files {
        let stem = f
            .file_stem()
            .and_then(|s| s.to_str())
            .expect("UTF-8 test file name");
        let path = f.canonicalize().expect("test file path");
        writeln!(
            out,
            "#[path = {:?}]\nmod {stem};",
            path.display().to_string()
        )
        .unwrap();
    }
    let dest =
        Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("shared_tests.rs");
    std::fs::write(dest, out).expect("write shared_tests.rs");
}

/// `--cfg octolink_size` in a build optimised for size (`opt-level` "s" or "z": the
/// `embedded-s` profile): the fast paths the core inlines for the opt-3 step budget (the usual
/// case of a square root, `min`/`max`) become plain calls there (docs/embedded.md, "Flash (H14o)").
/// Same values either way; only where the instructions live changes.
fn size_profile() {
    println!("cargo::rustc-check-cfg=cfg(octolink_size)");
    if matches!(std::env::var("OPT_LEVEL").as_deref(), Ok("s" | "z")) {
        println!("cargo::rustc-cfg=octolink_size");
    }
}

/// Link setup of the embedded example (module documentation); nothing on the host.
fn embedded_example_link() {
    const MEMORY_X: &str = "../examples/embedded_flight/memory.x";
    const DEVICE_X: &str = "../examples/embedded_flight/device.x";
    println!("cargo::rerun-if-changed={MEMORY_X}");
    println!("cargo::rerun-if-changed={DEVICE_X}");
    println!("cargo::rerun-if-env-changed=OCTOLINK_PANIC_REPORT");
    println!("cargo::rustc-check-cfg=cfg(octolink_panic_report)");
    if std::env::var_os("OCTOLINK_PANIC_REPORT").is_some_and(|v| v == "1") {
        println!("cargo::rustc-cfg=octolink_panic_report");
    }
    if std::env::var("TARGET")
        .unwrap_or_default()
        .starts_with("thumb")
    {
        let out = std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR");
        let out = Path::new(&out);
        std::fs::copy(MEMORY_X, out.join("memory.x")).expect("the example's memory.x is readable");
        std::fs::copy(DEVICE_X, out.join("device.x")).expect("the example's device.x is readable");
        println!("cargo::rustc-link-search={}", out.display());
        println!("cargo::rustc-link-arg-examples=-Tlink.x");
    }
}
