#!/usr/bin/env bash
# The f32 core on a Cortex-M4F: builds firmware/examples/embedded_flight for thumbv7em-none-eabihf
# and runs it on QEMU mps2-an386 (runner in .cargo/config.toml), after the same flight on the host.
# Prints the figures of docs/embedded.md. Exit status:
#   non-zero if a flight fails (host or board), the board run crashes, or a panic path survives
#   in the embedded build (the link-time check, always on);
#   non-zero if a budget is exceeded: the control-loop and the start-up stack <= 8 KiB, the step
#   <= 5,000 instructions in flight, tilted, mean, for quad-x and octo-x, and the core
#   configuration's flash <= 96 KiB at opt-level 3 and <= 64 KiB at "s";
#   with OCTOLINK_EMBEDDED_TARGETS=enforce, also if the example's "targets" line is not MET
#   (today the same budgets; the 2,000-instruction stretch is printed, not a target).
# The "core" configuration (`--no-default-features`: no EKF, no mission executor, no geofence,
# no parameter descriptions; docs/embedded.md, "Flash (H14m)") is built and flown on QEMU too
# (its flights and its step and stack budgets must pass); the flash budgets apply to it. The
# full build's flash (default features) is printed, with no budget.
# The board builds use the `embedded` profile (Cargo.toml: release + fat LTO, one codegen unit,
# abort) and, for the opt-level "s" flash figure and its link-time panic check, `embedded-s`.
# Flash = .vector_table + .text + .rodata (+ .data's load image) of the link-check build (no panic
# report, no core::fmt).
# Usage: scripts/embedded-qemu.sh
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v qemu-system-arm >/dev/null; then
  # Debian's package; refresh the package lists only if the first try cannot find it.
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y --no-install-recommends qemu-system-arm >/dev/null ||
    { apt-get update >/dev/null && apt-get install -y --no-install-recommends qemu-system-arm >/dev/null; }
fi
rustup target add thumbv7em-none-eabihf >/dev/null

echo "-- host: the example's flight in f32"
cargo run --quiet --release -p firmware-f32 --example embedded_flight
echo "-- host: the example's flight in f32, core configuration (--no-default-features)"
cargo run --quiet --release -p firmware-f32 --no-default-features --example embedded_flight

echo "-- QEMU mps2-an386 (Cortex-M4F), -icount shift=0, profile embedded (opt-level 3)"
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
set +e
OCTOLINK_PANIC_REPORT=1 timeout 300 cargo run --quiet --profile embedded -p firmware-f32 \
  --target thumbv7em-none-eabihf --example embedded_flight | tee "$log"
set -e
grep -q "^embedded_flight: flights PASS" "$log" || { echo "embedded flight FAILED"; exit 1; }
# The budgets already met (the control-loop and the start-up stack, the step) are enforced by default.
grep -q "^embedded_flight: enforced budgets .* PASS" "$log" ||
  { echo "an enforced budget (control-loop or start-up stack, or step instructions) is exceeded"; exit 1; }

echo "-- QEMU mps2-an386, profile embedded, core configuration (--no-default-features)"
core_log="$(mktemp)"
trap 'rm -f "$log" "$core_log"' EXIT
set +e
OCTOLINK_PANIC_REPORT=1 timeout 300 cargo run --quiet --profile embedded -p firmware-f32 \
  --no-default-features --target thumbv7em-none-eabihf --example embedded_flight | tee "$core_log"
set -e
grep -q "^embedded_flight: flights PASS" "$core_log" ||
  { echo "embedded flight FAILED (core configuration)"; exit 1; }
grep -q "^embedded_flight: enforced budgets .* PASS" "$core_log" ||
  { echo "an enforced budget is exceeded (core configuration)"; exit 1; }

# Flash of an ELF, bytes: .vector_table + .text + .rodata + .data (its load image: the static
# vehicle's initial value, copied to RAM at reset).
flash_of() {
  local total=0 size_hex
  while read -r _ size_hex; do
    total=$((total + 16#$size_hex))
  done < <(readelf -SW "$1" | sed 's/^ *\[ *[0-9]*\] *//' |
    awk '$1 ~ /^\.(vector_table|text|rodata|data)$/ { print $1, $5 }')
  echo "$total"
}
# Flash budgets, bytes (issue 14), per profile: <= 96 KiB at opt-level 3, <= 64 KiB at "s". They
# apply to the core configuration (--no-default-features: allocation, the three controllers, the
# momentum estimator, the commander; without the optional ekf, mission, geofence and
# param-descriptions, as PX4 builds ekf2 and navigator as modules a board leaves out;
# docs/embedded.md, "Flash") and are enforced: over budget fails the run. The full build (default
# features) is printed with no budget.
declare -A FLASH_BUDGET_B=([embedded]=$((96 * 1024)) [embedded-s]=$((64 * 1024)))
# The core configuration first, so that the ELFs left in target/ are the full build's.
for profile in embedded embedded-s; do
  echo "-- link-time check, profile $profile, core configuration (--no-default-features)"
  cargo build --quiet --profile "$profile" --no-default-features -p firmware-f32 \
    --target thumbv7em-none-eabihf --example embedded_flight ||
    { echo "a panic path survives in the embedded core build, profile $profile"; exit 1; }
  elf="${CARGO_TARGET_DIR:-target}/thumbv7em-none-eabihf/$profile/examples/embedded_flight"
  readelf -SW "$elf" | grep -E " \.(vector_table|text|rodata|data|bss|uninit) "
  flash_b=$(flash_of "$elf")
  budget_b=${FLASH_BUDGET_B[$profile]}
  if [ "$flash_b" -le "$budget_b" ]; then verdict=met; else verdict="NOT MET"; fi
  echo "flash ($profile, core): $flash_b B, budget $budget_b B: $verdict (enforced)"
  [ "$verdict" = met ] || { echo "the core's flash budget at profile $profile is exceeded"; exit 1; }
done
for profile in embedded embedded-s; do
  echo "-- link-time check, profile $profile: no panic path may survive (the default panic handler is an undefined symbol)"
  cargo build --quiet --profile "$profile" -p firmware-f32 --target thumbv7em-none-eabihf \
    --example embedded_flight ||
    { echo "a panic path survives in the embedded build, profile $profile (docs/embedded.md)"; exit 1; }
  elf="${CARGO_TARGET_DIR:-target}/thumbv7em-none-eabihf/$profile/examples/embedded_flight"
  echo "-- sections of $elf (vector_table+text+rodata = flash, data+bss = static RAM)"
  readelf -SW "$elf" | grep -E " \.(vector_table|text|rodata|data|bss|uninit) "
  echo "flash ($profile): $(flash_of "$elf") B (full build: the core + ekf, mission, geofence, param-descriptions; no budget)"
done

if [ "${OCTOLINK_EMBEDDED_TARGETS:-}" = "enforce" ]; then
  grep -q "targets MET" "$log" || { echo "issue 14's budgets NOT MET"; exit 1; }
fi
echo "embedded example: flights pass, no panic path (opt-level 3 and s)"
