#!/bin/bash
# qemu_bench: `sail-bench run --mode vm` end to end, from the host: sail-bench boots the VM
# (tests/qemu/run + bench_run.sh), runs sail-vsl serve, sail-plant and sail-firmware in the
# guest on its real vcan0 with candump -L recording the bus, and gets the outputs back.
# The scenario is step_up cut to 45 s (40 mph, one 5 mph step up at t = 20 s); its
# figures are checked against bench/bands.json's step_up bands for that step, loosened
# for real time (the report's mode is "vm"), by `sail-bench report --bands`.
#   bench_vm.sh [BIN_DIR]     (default $SAIL_BIN_DIR, else build/bin)
# Runs on the host (it starts the VM itself); exit 77 (skip) when sail-bench is not built.
set -u
here=$(cd "$(dirname "$0")" && pwd)
source_dir=$(cd "$here/../.." && pwd)
bin=${1:-${SAIL_BIN_DIR:-$source_dir/build/bin}}
bin=$(cd "$bin" 2>/dev/null && pwd) || { echo "skip: no $1"; exit 77; }
for p in sail-bench sail-plant sail-firmware sail-vsl; do
  [ -x "$bin/$p" ] || { echo "skip: $bin/$p is not built"; exit 77; }
done
if [ "${SAIL_QEMU_GUEST:-}" = 1 ]; then echo "bench_vm.sh runs on the host (it boots the VM itself)" >&2; exit 2; fi

work=$(mktemp -d /tmp/sail-vm-bench.XXXXXX)
trap 'rm -rf "$work"' EXIT
fails=0
check() {  # check WHAT COMMAND...: runs the command, prints ok/FAIL
  local what=$1
  shift
  if "$@"; then echo "ok: $what"; else echo "FAIL: $what"; fails=$((fails + 1)); fi
}

python3 - "$source_dir" "$work" <<'PY'
import json, sys
src, work = sys.argv[1], sys.argv[2]
s = json.load(open(f"{src}/vehicle_model/scenarios/step_up.json"))
s["name"] = "step_up_short"
s["duration_s"] = 45
sched = [p for p in s["vsl"]["schedule"] if p["t_s"] == 0]
sched += [{"t_s": 20, "gantry": g, "mph": 45} for g in (73, 72, 71)]
s["vsl"]["schedule"] = sched
json.dump(s, open(f"{work}/step_up_short.json", "w"), indent=1)
bands = json.load(open(f"{src}/bench/bands.json"))
band = bands["scenarios"]["step_up"]
band["rise"]["steps"] = [st for st in band["rise"]["steps"] if abs(st["step_mps"] - 2.2352) < 1e-6]
assert len(band["rise"]["steps"]) == 1
band["rise"]["count_min"] = 1
json.dump({"loosened": bands["loosened"], "scenarios": {"step_up_short": band}}, open(f"{work}/bands.json", "w"), indent=1)
PY

out=$work/out
"$bin/sail-bench" run "$work/step_up_short.json" --mode vm --seed 5 --out "$out" >"$work/run.out" 2>"$work/run.err"
rc=$?
cat "$work/run.out"
# tests/qemu/run exits 77 only when this host cannot boot a TCG guest at all: a skip.
if grep -q "tests/qemu/run exit 77" "$work/run.err"; then cat "$work/run.err"; echo "skip: no VM on this host"; exit 77; fi
check "sail-bench run --mode vm exits 0 (got $rc)" test "$rc" = 0
[ "$rc" = 0 ] || cat "$work/run.err" "$out/logs/vm.stderr" 2>/dev/null
for f in bus.log plant.csv gps.nmea telemetry.log timeseries.csv report.json report.html logs/candump.stderr; do
  check "$f came back from the guest" test -s "$out/$f" -o "$f" = logs/candump.stderr -a -e "$out/$f"
done
check "the guest ran on vcan0 with candump" grep -q "running step_up_short in real time (socketcan:vcan0, candump -L, 4 processes)" "$out/logs/vm.stderr"
speed=$(grep -c ' vcan0 0B4#' "$out/bus.log" 2>/dev/null)
acc=$(grep -c ' vcan0 343#' "$out/bus.log" 2>/dev/null)
tel=$(grep -c ' vcan0 6F0#' "$out/bus.log" 2>/dev/null)
# Nominal: SPEED 2250 (50 Hz), telemetry 450 (10 Hz). A starved guest loses frames when the
# late plant catches up in bursts (ENOBUFS, counted by the plant): seen 1963 SPEED frames
# with two builds beside the VM. The bands below are the check of the behaviour; this one
# only says that the recorder heard each sender through the run.
check "candump saw SPEED ($speed > 1500), ACC_CONTROL ($acc > 700), telemetry ($tel > 250)" \
  test "${speed:-0}" -gt 1500 -a "${acc:-0}" -gt 700 -a "${tel:-0}" -gt 250
check "the postings reached sail-vsl" grep -q "VSL postings: 2 POSTs accepted, 0 failed, 0 not sent" "$out/logs/sail-plant.stderr"
check "report.json says mode vm, seed 5" python3 -c "
import json,sys; r=json.load(open('$out/report.json')); sys.exit(0 if r['mode']=='vm' and r['seed']==5 and r['scenario']=='step_up_short' else 1)"
"$bin/sail-bench" report --quiet --bands "$work/bands.json" "$out" >"$work/bands.out" 2>&1
brc=$?
cat "$work/bands.out"
check "the loosened step_up bands hold" test "$brc" = 0
check "one counted rise" grep -q "^step_up_short        ok    (mode vm, rise 1, fall 0, collisions 0" "$work/bands.out"

if [ -n "${SAIL_QEMU_OUT_HOST:-}" ]; then mkdir -p "$SAIL_QEMU_OUT_HOST/bench_vm" && cp -a "$out/." "$SAIL_QEMU_OUT_HOST/bench_vm/"; fi
echo "bench_vm: $fails failure(s)"
[ "$fails" = 0 ]
