#!/usr/bin/env bash
# The core's optional parts are additive Cargo features (firmware/Cargo.toml: `ekf`, `mission`,
# `geofence`, `param-descriptions`, all default on; docs/embedded.md, "Flash (H14m)"). This checks
# that every combination of `ekf`, `mission` and `geofence` builds: the f32 core and its embedded
# example for the board target (thumbv7em-none-eabihf), and the f64 core with its unit and
# integration tests on the host. `cargo check` only (no link, no LTO): about a minute a
# combination. Usage: scripts/check-features.sh [--quick]  (--quick: the board target only).
set -euo pipefail
cd "$(dirname "$0")/.."
rustup target add thumbv7em-none-eabihf >/dev/null
quick=${1:-}
failed=0
for ekf in "" ekf; do
  for mission in "" mission; do
    for geofence in "" geofence; do
      features=$(echo "$ekf $mission $geofence" | xargs | tr ' ' ',')
      label=${features:-core}
      if cargo check --quiet -p firmware-f32 --target thumbv7em-none-eabihf \
        --no-default-features --features "$features" --lib --example embedded_flight &&
        { [ "$quick" = --quick ] ||
          cargo check --quiet -p firmware --no-default-features --features "$features" --tests; }; then
        echo "features [$label]: builds"
      else
        echo "features [$label]: FAILED"
        failed=1
      fi
    done
  done
done
[ "$failed" = 0 ] || { echo "a feature combination does not build"; exit 1; }
echo "every combination of ekf, mission, geofence builds"
