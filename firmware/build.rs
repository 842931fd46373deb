//! Link setup for the embedded example only (`examples/embedded_flight/`, docs/embedded.md):
//! on a bare-metal target, put `memory.x` (QEMU mps2-an386 memory map) on the linker's search
//! path and link the examples with cortex-m-rt's `link.x`. Host builds are untouched.

use std::{env, fs, path::PathBuf};

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-env-changed=OCTOLINK_PANIC_REPORT");
    println!("cargo::rustc-check-cfg=cfg(octolink_panic_report)");
    // OCTOLINK_PANIC_REPORT=1: the example prints a panic instead of failing the link on a panic
    // path (to find the path; docs/embedded.md).
    if env::var_os("OCTOLINK_PANIC_REPORT").is_some_and(|v| v == "1") {
        println!("cargo:rustc-cfg=octolink_panic_report");
    }
    let target = env::var("TARGET").unwrap_or_default();
    if !target.starts_with("thumb") {
        return;
    }
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::copy("memory.x", out.join("memory.x")).expect("firmware/memory.x is readable");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rustc-link-arg-examples=-Tlink.x");
}
