#!/usr/bin/env bash
# Runs every Octolink test on a fresh machine, installing what it needs:
# the thumbv7em-none-eabihf target, the Python venv (pymavlink, mavsdk, pytest), the release build,
# and nightly Rust with cargo-fuzz for the bounded fuzz step.
# Usage: scripts/test-all.sh        (from anywhere; exits non-zero on the first failure)
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "toolchain: thumbv7em-none-eabihf target, rustfmt, clippy"
rustup target add thumbv7em-none-eabihf >/dev/null
rustup component add rustfmt clippy >/dev/null 2>&1 || true

step "python venv with the real ground-station packages"
if [ ! -x .venv/bin/python ]; then python3 -m venv .venv; fi
.venv/bin/pip install --quiet --disable-pip-version-check -r tests/requirements.txt

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy -- -D warnings"
cargo clippy --workspace --all-targets -- -D warnings

step "firmware-f32 (the f32 core) for thumbv7em-none-eabihf"
cargo build -p firmware-f32 --release --target thumbv7em-none-eabihf

step "embedded example: the f32 core flies quad-x and octo-x on QEMU mps2-an386 (docs/embedded.md)"
# Fails on a failed flight, a surviving panic path (link-time check) or a stack budget exceeded
# (control loop, start-up). Issue 14's instruction budget is printed, and enforced with
# OCTOLINK_EMBEDDED_TARGETS=enforce once met (docs/embedded.md says which are not).
scripts/embedded-qemu.sh

step "the core's optional parts (ekf, mission, geofence): every combination builds for the board; the core without them passes its tests"
scripts/check-features.sh --quick
cargo test --release -p firmware --no-default-features --test core_features

step "cargo test (unit, property, closed-loop seed reproductions, CLI)"
cargo test --workspace --release

step "release binary for the SITL tests"
cargo build --release -p sitl --bin octolink

step "pytest: real pymavlink and mavsdk against the SITL over UDP (two workers, ephemeral ports: docs/testing.md)"
if compgen -G "tests/test_*.py" >/dev/null; then
  OCTOLINK_BIN="${CARGO_TARGET_DIR:-$PWD/target}/release/octolink" timeout 1500 .venv/bin/python -m pytest -q -n 2 tests/
else
  echo "no pytest files yet"
fi

step "fuzz: every target of fuzz/ for 20 s (nightly + cargo-fuzz, installed if missing)"
scripts/fuzz.sh 20

step "all tests passed"
