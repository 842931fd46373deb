//! Builds the shared core source (`../src`) with `Real = f32`: sets `--cfg octolink_f32` for the
//! library, its unit tests and the integration-test shim `tests/shared.rs` (docs/scalar.md).
fn main() {
    println!("cargo::rustc-check-cfg=cfg(octolink_f32)");
    println!("cargo::rustc-cfg=octolink_f32");
    println!("cargo::rerun-if-changed=build.rs");
}
