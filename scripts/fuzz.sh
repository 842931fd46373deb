#!/usr/bin/env bash
# Bounded run of the fuzz targets in fuzz/ (cargo-fuzz, libFuzzer, nightly Rust); installs nightly
# and cargo-fuzz when missing. Fails on the first crash, panic, timeout (10 s per input) or memory
# blow-up (2 GB); the crashing input is left in fuzz/artifacts/<target>/.
# Usage: scripts/fuzz.sh [seconds per target, default 30] [target...]   (default: every target)
#        FUZZ_RUNS=10000000 scripts/fuzz.sh 0 bridge   (a number of executions instead of a time)
# New inputs go to a temporary corpus; the seeds in fuzz/corpus/<target>/ are only read.
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
secs="${1:-30}"
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(decode_datagram bridge bridge_f32 mission scenario airframe_file ftp swarm)
fi
rustup toolchain list | grep -q '^nightly' || rustup toolchain install nightly --profile minimal
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked
# Its own target dir: the sanitizer-coverage build must not invalidate the main one.
export CARGO_TARGET_DIR="$PWD/target"
cargo +nightly fuzz build -s none
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
for t in "${targets[@]}"; do
  mkdir -p "$work/$t"
  limit=(-max_total_time="$secs")
  if [ -n "${FUZZ_RUNS:-}" ]; then limit=(-runs="$FUZZ_RUNS"); fi
  start=$(date +%s)
  if ! cargo +nightly fuzz run -s none "$t" "$work/$t" "corpus/$t" -- \
      "${limit[@]}" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 >"$work/$t.log" 2>&1; then
    tail -n 60 "$work/$t.log"
    echo "fuzz target $t FAILED; input in fuzz/artifacts/$t/" >&2
    exit 1
  fi
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$work/$t.log")
  speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$work/$t.log")
  printf '%-16s %12s executions in %4d s (%s exec/s), no crash\n' "$t" "$runs" "$(( $(date +%s) - start ))" "$speed"
done
