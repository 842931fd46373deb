#!/usr/bin/env bash
# The f32 core on a Cortex-M4F: builds firmware/examples/embedded_flight for thumbv7em-none-eabihf
# and runs it on QEMU mps2-an386 (runner in .cargo/config.toml), after the same flight on the host.
# Prints the figures of docs/embedded.md. Exit status:
#   non-zero if a flight fails (host or board), the board run crashes, or a panic path survives
#   in the embedded build (the link-time check, always on);
#   non-zero if a met budget regresses (the control-loop stack <= 8 KiB and the step <= 5,000
#   instructions in flight, tilted, mean, for quad-x and octo-x: always on);
#   with OCTOLINK_EMBEDDED_TARGETS=enforce, also if issue 14's other budgets are not met
#   (start-up stack <= 8 KiB): not met yet, see docs/embedded.md.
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

echo "-- QEMU mps2-an386 (Cortex-M4F), -icount shift=0"
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
set +e
OCTOLINK_PANIC_REPORT=1 timeout 300 cargo run --quiet --release -p firmware-f32 \
  --target thumbv7em-none-eabihf --example embedded_flight | tee "$log"
set -e
grep -q "^embedded_flight: flights PASS" "$log" || { echo "embedded flight FAILED"; exit 1; }
# The budgets already met (the control-loop stack, the step) are enforced by default.
grep -q "^embedded_flight: enforced budgets .* PASS" "$log" ||
  { echo "an enforced budget (control-loop stack or step instructions) is exceeded"; exit 1; }

elf="${CARGO_TARGET_DIR:-target}/thumbv7em-none-eabihf/release/examples/embedded_flight"
echo "-- sections of $elf (text+rodata = flash, data+bss = static RAM)"
readelf -SW "$elf" | grep -E " \.(vector_table|text|rodata|data|bss|uninit) "

echo "-- link-time check: no panic path may survive (the default panic handler is an undefined symbol)"
cargo build --quiet --release -p firmware-f32 --target thumbv7em-none-eabihf --example embedded_flight \
  || { echo "a panic path survives in the embedded build (docs/embedded.md)"; exit 1; }

if [ "${OCTOLINK_EMBEDDED_TARGETS:-}" = "enforce" ]; then
  grep -q "targets MET" "$log" || { echo "issue 14's budgets NOT MET"; exit 1; }
fi
echo "embedded example: flights pass, no panic path"
