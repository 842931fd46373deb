//! Builds the shared core source (`../src`) with `Real = f32`: sets `--cfg octolink_f32` for the
//! library, its unit tests and the integration-test shim `tests/shared.rs` (docs/scalar.md).
//!
//! On a bare-metal target it also sets up the link of the embedded example
//! (`../examples/embedded_flight/`, docs/embedded.md): `memory.x` (QEMU mps2-an386) on the
//! linker's search path, cortex-m-rt's `link.x` as the script. `OCTOLINK_PANIC_REPORT=1` makes
//! the example print a panic instead of failing the link on a panic path (to find the path).
use std::{env, fs, path::PathBuf};

fn main() {
    println!("cargo::rustc-check-cfg=cfg(octolink_f32)");
    println!("cargo::rustc-cfg=octolink_f32");
    println!("cargo::rerun-if-changed=build.rs");

    const MEMORY_X: &str = "../examples/embedded_flight/memory.x";
    println!("cargo::rerun-if-changed={MEMORY_X}");
    println!("cargo::rerun-if-env-changed=OCTOLINK_PANIC_REPORT");
    println!("cargo::rustc-check-cfg=cfg(octolink_panic_report)");
    if env::var_os("OCTOLINK_PANIC_REPORT").is_some_and(|v| v == "1") {
        println!("cargo::rustc-cfg=octolink_panic_report");
    }
    if env::var("TARGET").unwrap_or_default().starts_with("thumb") {
        let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
        fs::copy(MEMORY_X, out.join("memory.x")).expect("the example's memory.x is readable");
        println!("cargo::rustc-link-search={}", out.display());
        println!("cargo::rustc-link-arg-examples=-Tlink.x");
    }
}
