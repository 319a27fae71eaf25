#!/usr/bin/env bash
# sail-can replay on a real SocketCAN bus: a generated candump log (500 frames: 11-bit,
# 29-bit, RTR, CAN FD with and without BRS, bursts and pauses) goes out frame for frame,
# as a simultaneous candump -L sees it, and keeps the recorded timing within a loose band
# (TCG timing is coarse: total duration within 20 %, every frame within 100 ms of its
# deadline). Then --speed 2 halves the duration and --loop 2 sends the log twice.
# usage: sail_can_replay.sh [BIN_DIR]
source "$(dirname "$0")/lib.sh"
need_vcan
need_sail_can "$(bin_dir "${1:-}")"
work_dir

read -r mtu </sys/class/net/vcan0/mtu
with_fd=0
[ "$mtu" = 72 ] && with_fd=1
n=500

# A deterministic log, in the canonical form candump -L prints (FD flags include FDF = 4,
# FD payloads have valid FD lengths), recorded on "can0" at 1700000000.
awk -v n=$n -v fd=$with_fd 'function rnd(m) { seed = (seed * 16807) % 2147483647; return int(seed / 7) % m }
  function bytes(k,   s, j) { s = ""; for (j = 0; j < k; j++) s = s sprintf("%02X", rnd(256)); return s }
  BEGIN {
    seed = 42; t = 0; split("12 16 20 24 32 48 64", fdlen, " ")
    for (i = 0; i < n; i++) {
      if (i > 0) { if (i % 100 == 0) t += 100000; else if (i % 5 == 0) t += 0; else t += 2000 + rnd(8000) }
      if (i % 13 == 0) f = sprintf("%03X#R", rnd(2048))
      else if (fd && i % 11 == 5) f = sprintf("%03X##%d%s", rnd(2048), 4 + rnd(2), bytes(rnd(2) ? fdlen[1 + rnd(7)] : rnd(9)))
      else if (fd && i % 17 == 9) f = sprintf("%08X##%d%s", rnd(536870912), 4 + rnd(2), bytes(fdlen[1 + rnd(7)]))
      else if (i % 7 == 3) f = sprintf("%08X#%s", rnd(536870912), bytes(rnd(9)))
      else f = sprintf("%03X#%s", rnd(2048), bytes(rnd(9)))
      printf "(%d.%06d) can0 %s\n", 1700000000 + int(t / 1000000), t % 1000000, f
    }
  }' >"$work/replay.log"
frames "$work/replay.log" >"$work/replay.frames"
span=$(stamps "$work/replay.log" | awk 'NR == 1 { a = $1 } { b = $1 } END { printf "%.3f", b - a }')
log "log: $n frames over ${span}s: $(grep -c '#R' "$work/replay.log") RTR, $(grep -c '##' "$work/replay.log") FD, $(awk 'length($3) > 8 && index($3, "#") == 9' "$work/replay.log" | wc -l) 29-bit"
fd=()
[ $with_fd = 1 ] && fd=(--fd)

# replay_capture NAME COUNT -- REPLAY ARGS...: candump -L while sail-can replays.
replay_capture() {
  local name=$1 count=$2
  shift 3
  local base
  base=$(rx_count)
  timeout 120 candump -L -n "$count" vcan0 >"$work/$name.candump" &
  local dump=$!
  wait_rx $((base + 1))
  local t0=$EPOCHREALTIME rc=0
  timeout 120 "$sail_can" replay --bus socketcan:vcan0 "${fd[@]}" "$@" 2>"$work/$name.err" || rc=$?
  local t1=$EPOCHREALTIME
  check_eq "replay $* exits 0" 0 "$rc"
  [ $rc = 0 ] || sed 's/^/    /' "$work/$name.err"
  wait $dump || bad "candump did not see $count frames (exit $?)"
  log "replay $* took $(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f", b - a }')s wall"
}
# duration_of FILE: last - first timestamp
duration_of() { stamps "$1" | awk 'NR == 1 { a = $1 } { b = $1 } END { printf "%.6f", b - a }'; }
# within PCT ACTUAL EXPECTED
within() { awk -v p="$1" -v a="$2" -v e="$3" 'BEGIN { d = a - e; if (d < 0) d = -d; exit !(d <= e * p / 100) }'; }

# 1. The whole log at speed 1.
replay_capture full $n -- "$work/replay.log"
frames "$work/full.candump" >"$work/full.frames"
if cmp -s "$work/replay.frames" "$work/full.frames"; then
  ok "replay: all $n frames on vcan0 identical to the log (ids, flags, data; order)"
else
  bad "replay frames differ from the log (< log, > candump):"
  show_diff "$work/replay.log" "$work/full.candump"
fi
d=$(duration_of "$work/full.candump")
check "replay duration ${d}s is within 20 % of the recorded ${span}s" within 20 "$d" "$span"
# Per-frame lateness against the recorded offsets (first frame = 0).
paste <(stamps "$work/replay.log") <(stamps "$work/full.candump") |
  awk 'NR == 1 { r0 = $1; a0 = $2 } { e = (($2 - a0) - ($1 - r0)) * 1000; print e }' | sort -g >"$work/full.err_ms"
p50=$(awk '{ v[NR] = $1 } END { printf "%.2f", v[int(NR * 0.5) + 1] }' "$work/full.err_ms")
p99=$(awk '{ v[NR] = $1 } END { i = int(NR * 0.99) + 1; if (i > NR) i = NR; printf "%.2f", v[i] }' "$work/full.err_ms")
lo=$(head -n1 "$work/full.err_ms")
hi=$(tail -n1 "$work/full.err_ms")
log "offset error vs the log (ms): min $lo p50 $p50 p99 $p99 max $hi"
check "every frame within 100 ms of its recorded offset" \
  awk '{ e = $1 < 0 ? -$1 : $1; if (e > 100) bad = 1 } END { exit bad }' "$work/full.err_ms"
check "replay output timestamps are monotone" monotone "$work/full.candump"

# 2. --speed 2 over the first 150 frames: half the recorded span.
head -n 150 "$work/replay.log" >"$work/short.log"
sspan=$(duration_of "$work/short.log")
replay_capture speed2 150 -- --speed 2 "$work/short.log"
d=$(duration_of "$work/speed2.candump")
half=$(awk -v s="$sspan" 'BEGIN { printf "%.6f", s / 2 }')
check "--speed 2: ${d}s is within 20 % of ${half}s (half of ${sspan}s)" within 20 "$d" "$half"
check "--speed 2: same frames" cmp -s <(frames "$work/short.log") <(frames "$work/speed2.candump")

# 3. --loop 2: the short log twice, the second pass right after the first.
replay_capture loop2 300 -- --loop 2 "$work/short.log"
check "--loop 2: the frames twice, in order" cmp -s <(frames "$work/short.log" "$work/short.log") <(frames "$work/loop2.candump")
d=$(duration_of "$work/loop2.candump")
twice=$(awk -v s="$sspan" 'BEGIN { printf "%.6f", 2 * s }')
check "--loop 2: ${d}s is within 20 % of ${twice}s" within 20 "$d" "$twice"
finish
