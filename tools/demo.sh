#!/usr/bin/env bash
# The main job: the paper's I-24 morning drive closed loop in lockstep (the RAV4 plant,
# the production firmware core and the VSL feed in one process, deterministic), ending in
# the summary table and report.html; then a check that the recorded bus is the car's
# (rates, counters, Toyota checksums) and that a replay of the drive reproduces the
# firmware's ACC_CONTROL stream exactly.
set -euo pipefail
build=${1:?usage: tools/demo.sh BUILD_DIR}
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out="$root/build/demo"
mkdir -p "$out"

echo "== sail-bench run i24_morning (lockstep) -> $out/i24_morning"
"$build/bin/sail-bench" run i24_morning --out "$out/i24_morning"

echo
echo "== sail-can check: the recorded bus, message by message"
"$build/bin/sail-can" check --dbc "$root/dbc/toyota_rav4_tss2.dbc" "$out/i24_morning/bus.log" >"$out/bus_check.txt" || true
head -8 "$out/bus_check.txt"
echo "   ... (every message: $out/bus_check.txt)"

echo
echo "== sail-bench replay: the recorded inputs through the firmware core again"
"$build/bin/sail-bench" replay "$out/i24_morning" | tail -2

echo
echo "report: $out/i24_morning/report.html"
