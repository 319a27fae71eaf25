#!/usr/bin/env bash
# The target build computes what the host build computes: the host sail-bench records
# i24_morning (bus, GPS, VSL responses); `sail-bench replay --out` of that recording by the
# host build and by the target build (under the emulator) must write the same firmware
# frames (ACC_CONTROL and telemetry), byte for byte; and the target's own lockstep run of
# i24_morning (its plant, firmware core and VSL core) must record the same bus.
#   usage: replay_matches_host.sh HOST_BIN_DIR TARGET_BIN_DIR EMULATOR
set -euo pipefail
host=$1 target=$2 emulator=$3
if [ ! -x "$host/sail-bench" ]; then
  echo "SKIP: no host build at $host (build it first: tools/sail build)"
  exit 77
fi
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$host/sail-bench" run i24_morning --out "$dir/run" --quiet
"$host/sail-bench" replay "$dir/run" --out "$dir/host.log" | tail -1
# shellcheck disable=SC2086
$emulator "$target/sail-bench" replay "$dir/run" --out "$dir/target.log" | tail -1
frames=$(wc -l <"$dir/host.log")
if ! cmp -s "$dir/host.log" "$dir/target.log"; then
  echo "FAIL: the target's replay differs from the host's (first differences):"
  diff "$dir/host.log" "$dir/target.log" | head -10
  exit 1
fi
# shellcheck disable=SC2086
$emulator "$target/sail-bench" run i24_morning --out "$dir/target_run" --quiet
cmp -s "$dir/run/bus.log" "$dir/target_run/bus.log" ||
  { echo "FAIL: the target's lockstep i24_morning records another bus.log than the host's"; exit 1; }
acc=$(grep -c ' 343#' "$dir/host.log" || true)
[ "$acc" -gt 1000 ] || { echo "FAIL: only $acc ACC_CONTROL frames in the replay"; exit 1; }
echo "ok: $frames replayed firmware frames ($acc ACC_CONTROL) and the $(wc -l <"$dir/run/bus.log")-frame lockstep bus.log identical from the host and the target build"
