#!/bin/bash
# qemu_bench_hil (guest side): `sail-bench run step_up --mode hil` with the Raspberry Pi's
# own binary standing in for the Pi. Runs in the VM (tests/qemu/run), where vcan0 is a real
# SocketCAN bus:
#   bench PC   sail-bench --mode hil: sail-vsl serve on 127.0.0.1:PORT, sail-plant on
#              socketcan:vcan0 with its GPS on a pty, candump -L recording the bus
#   "the Pi"   the aarch64 sail-firmware (the cross build's, the one the .deb ships) under
#              qemu-aarch64 user emulation, on the same vcan0, reading the GPS pty and
#              fetching the VSL feed over HTTP: nothing faked but the hardware
# sail-bench starts no firmware in this mode: the test starts the "Pi" itself, after the
# bench, as an operator would; the plant holds the scenario clock until the Pi's first
# ACC_CONTROL. The scenario is the shipped step_up (420 s, three steps up), checked against
# bench/bands.json's step_up bands, loosened for real time (report mode "hil").
# SAIL_HIL_DURATION=S cuts it to S seconds for a quicker run by hand, checked against the bands
# of the steps it keeps (90: the 40 -> 45 mph step at t = 60 s; under 80 s, that step moved
# to t = 20 s: 70 s is what CI runs, room for a first snapshot that comes late on a loaded host).
#   bench_hil.sh HOST_BIN_DIR PI_BIN_DIR
here=$(cd "$(dirname "$0")" && pwd)
source_dir=$(cd "$here/../.." && pwd)
source "$here/lib.sh"
need_vcan
host_bin=${1:?usage: bench_hil.sh HOST_BIN_DIR PI_BIN_DIR}
pi_bin=${2:?usage: bench_hil.sh HOST_BIN_DIR PI_BIN_DIR}
duration=${SAIL_HIL_DURATION:-}
for p in "$host_bin/sail-bench" "$host_bin/sail-plant" "$host_bin/sail-vsl" "$pi_bin/sail-firmware"; do
  [ -x "$p" ] || { echo "skip: $p is not built"; exit 77; }
done
qemu_aarch64=$(command -v qemu-aarch64) || { echo "FAIL: no qemu-aarch64 (Debian qemu-user)"; exit 1; }

work_dir
out=$work/out

machine=$(LC_ALL=C readelf -h "$pi_bin/sail-firmware" | sed -n 's/^ *Machine: *//p')
check_eq "the Pi's sail-firmware is an aarch64 binary" "AArch64" "$machine"

if [ -z "$duration" ]; then
  scenario=$source_dir/vehicle_model/scenarios/step_up.json name=step_up bands=$source_dir/bench/bands.json
  duration=$(python3 -c "import json,sys; print(int(json.load(open(sys.argv[1]))['duration_s']))" "$scenario")
else
  scenario=$work/step_up_hil.json name=step_up_hil bands=$work/bands.json
  python3 - "$source_dir" "$work" "$duration" <<'PY'
import json, sys
src, work, duration = sys.argv[1], sys.argv[2], float(sys.argv[3])
s = json.load(open(f"{src}/vehicle_model/scenarios/step_up.json"))
s["name"] = "step_up_hil"
s["duration_s"] = duration
s["vsl"]["schedule"] = [p for p in s["vsl"]["schedule"] if p["t_s"] < duration - 20]
if duration < 80:
    # Too short for the step at t = 60 s: the same 40 -> 45 mph step at t = 20 s, from the
    # gantry the car starts at on (as qemu_bench's step_up_short).
    s["vsl"]["schedule"] = [p for p in s["vsl"]["schedule"] if p["t_s"] == 0]
    s["vsl"]["schedule"] += [{"t_s": 20, "gantry": g, "mph": 45} for g in (73, 72, 71)]
json.dump(s, open(f"{work}/step_up_hil.json", "w"), indent=1)
bands = json.load(open(f"{src}/bench/bands.json"))
band = bands["scenarios"]["step_up"]
steps = {round(p["mph"] - 40) for p in s["vsl"]["schedule"] if p["t_s"] > 0}
band["rise"]["steps"] = [st for st in band["rise"]["steps"] if any(abs(st["step_mps"] - d * 0.44704) < 1e-3 for d in steps)]
band["rise"]["count_min"] = len(band["rise"]["steps"])
assert band["rise"]["steps"], "no step of the band in the cut scenario"
json.dump({"loosened": bands["loosened"], "scenarios": {"step_up_hil": band}}, open(f"{work}/bands.json", "w"), indent=1)
PY
fi

port=18080
"$host_bin/sail-bench" run "$scenario" --mode hil --seed 5 --bus socketcan:vcan0 --gps "pty:$work/gps" \
  --vsl-listen "127.0.0.1:$port" --controller-timeout 120 --out "$out" >"$work/bench.out" 2>"$work/bench.err" &
bench=$!
# The operator starts the Pi once the bench is up: here, once the plant's GPS pty exists.
for _ in $(seq 600); do
  [ -e "$work/gps" ] && break
  kill -0 $bench 2>/dev/null || break
  nap 0.1
done
check "the plant made its GPS pty" test -e "$work/gps"
"$qemu_aarch64" "$pi_bin/sail-firmware" --bus socketcan:vcan0 --gps "pty:$work/gps" \
  --vsl-url "http://127.0.0.1:$port/vsl/current.json" --telemetry-log "$work/pi-telemetry.log" \
  >"$work/pi.out" 2>"$work/pi.err" &
pi=$!
# A Pi that dies ends the run at once rather than after the bench's controller timeout.
while kill -0 $bench 2>/dev/null; do
  if ! kill -0 $pi 2>/dev/null; then
    log "the emulated Pi ended during the run: stopping the bench"
    kill -INT $bench 2>/dev/null || true
    break
  fi
  nap 0.5
done
rc=0
wait $bench || rc=$?
kill -INT $pi 2>/dev/null || true
pi_rc=0
wait $pi || pi_rc=$?
cat "$work/bench.out"
check "sail-bench run --mode hil exits 0 (got $rc)" test "$rc" = 0
[ "$rc" = 0 ] || { cat "$work/bench.err"; tail -20 "$work/pi.err"; }
check "the emulated Pi stopped cleanly on SIGINT (got $pi_rc)" test "$pi_rc" = 0
check "the bench waited for the Pi" grep -q "waiting up to 120 s for the controller's ACC_CONTROL on socketcan:vcan0" "$work/bench.err"
check "the clock started at the Pi's first ACC_CONTROL" grep -q "ACC_CONTROL after [0-9.]* s: the scenario clock starts" "$work/bench.err"
check "the Pi ran on SocketCAN, read the pty, fetched the feed" grep -q "sail-firmware: bus socketcan:vcan0, gps pty:$work/gps, vsl http://127.0.0.1:$port/vsl/current.json" "$work/pi.err"
for f in bus.log plant.csv gps.nmea timeseries.csv report.json report.html; do
  check "$f written" test -s "$out/$f"
done
acc=$(grep -c ' vcan0 343#' "$out/bus.log" || true)
tel=$(grep -c ' vcan0 6F0#' "$out/bus.log" || true)
speed=$(grep -c ' vcan0 0B4#' "$out/bus.log" || true)
check "candump saw the Pi's ACC_CONTROL ($acc) and telemetry ($tel), the plant's SPEED ($speed)" \
  test "$acc" -gt $((duration * 20)) -a "$tel" -gt $((duration * 5)) -a "$speed" -gt $((duration * 30))
check "the Pi engaged on the feed's limit" grep -q "state: active vsl fresh" "$work/pi.err"
# qemu-user (7.2) does not translate SO_TIMESTAMPNS (setsockopt answers ENOPROTOOPT): the
# emulated Pi's bus stamps frames at receive with its clock; a real Pi's kernel stamps them.
check "the emulated Pi's frames were stamped at receive (qemu-user has no SO_TIMESTAMPNS)" \
  grep -Eq "bus_received=[1-9][0-9]* bus_dropped=0 bus_user_stamped=[1-9]" "$work/pi.err"
check "report.json says mode hil" python3 -c "
import json,sys; r=json.load(open('$out/report.json')); sys.exit(0 if r['mode']=='hil' and r['scenario']=='$name' else 1)"
brc=0
"$host_bin/sail-bench" report --quiet --bands "$bands" "$out" >"$work/bands.out" 2>&1 || brc=$?
cat "$work/bands.out"
check "the loosened step_up bands hold for the hil run" test "$brc" = 0
finish
