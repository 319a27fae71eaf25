#!/usr/bin/env bash
# sail-can record on a real SocketCAN bus: what cansend and cangen put on vcan0 lands in
# the log frame for frame (ids, flags, data), the same as a simultaneous candump -L.
# Two recorders: one stops by itself (--count), one on SIGINT (must flush its file).
# usage: sail_can_record.sh [BIN_DIR]
source "$(dirname "$0")/lib.sh"
need_vcan
need_sail_can "$(bin_dir "${1:-}")"
work_dir

fd=()
read -r mtu </sys/class/net/vcan0/mtu
sent=(123#DEADBEEF 7FF# 000#00 12345678#0102030405060708 1FFFFFFF#11 321#R 00000321#R 5A5#1122334455667788)
if [ "$mtu" = 72 ]; then
  fd=(--fd)
  sent+=(456##0 456##1112233445566778899AA 18DAF110##30011223344556677 18DAF110##2AABBCCDDEEFF00112233445566778899AABBCCDDEEFF00112233445566778899AABBCCDDEEFF001122)
fi
gen_std=200 gen_ext=50
total=$((${#sent[@]} + gen_std + gen_ext))
log "sending ${#sent[@]} cansend frames, cangen $gen_std standard + $gen_ext extended (${fd[*]:-classic only})"

base=$(rx_count)
timeout 120 "$sail_can" record --bus socketcan:vcan0 "${fd[@]}" -o "$work/count.log" --count "$total" 2>"$work/count.err" &
rec_count=$!
timeout 120 "$sail_can" record --bus socketcan:vcan0 "${fd[@]}" -o "$work/sigint.log" 2>"$work/sigint.err" &
rec_int=$!
timeout 120 candump -L -n "$total" vcan0 >"$work/candump.log" &
dump=$!
wait_rx $((base + 3))

for f in "${sent[@]}"; do cansend vcan0 "$f"; done
cangen vcan0 -g 1 -n "$gen_std" -I i -L 8 -D i
cangen vcan0 -g 1 -n "$gen_ext" -e -I i -L i -D i

wait $dump || bad "candump did not get $total frames (exit $?)"
rc=0
wait $rec_count || rc=$?
check_eq "record --count $total exits 0 by itself" 0 "$rc"
# Interrupt the other recorder once it has written everything (sail-can flushes at least
# every second; if it does not, this waits 10 s and the checks below say what is missing).
wait_lines "$work/sigint.log" "$total" 10 || log "sigint.log has $(wc -l <"$work/sigint.log") of $total lines before SIGINT"
kill -INT $rec_int
rc=0
wait $rec_int || rc=$?
check_eq "record stops on SIGINT with status 0" 0 "$rc"

frames "$work/candump.log" >"$work/candump.frames"
frames "$work/count.log" >"$work/count.frames"
frames "$work/sigint.log" >"$work/sigint.frames"
mapfile -t want <"$work/candump.frames"
check_eq "candump saw every frame" "$total" "${#want[@]}"
mismatch=0
for i in "${!sent[@]}"; do
  [ "${want[$i]:-}" = "${sent[$i]}" ] || [ "${sent[$i]}" != "${sent[$i]/\#\#/}" ] || {
    bad "candump line $((i + 1)) '${want[$i]:-}' is not what cansend sent ('${sent[$i]}')"
    mismatch=1
  }
done
[ $mismatch = 0 ] && ok "candump reference holds the classic cansend frames exactly"

for r in count sigint; do
  n=$(wc -l <"$work/$r.frames")
  check_eq "record ($r) wrote every frame" "$total" "$n"
  if cmp -s "$work/candump.frames" "$work/$r.frames"; then
    ok "record ($r): all $n frames identical to candump -L (ids, flags, data)"
  else
    bad "record ($r) differs from candump -L (< candump, > sail-can):"
    show_diff "$work/candump.log" "$work/$r.log"
  fi
  check "record ($r) log timestamps are monotone" monotone "$work/$r.log"
  # Format: "(seconds.micro) iface frame", as candump -L writes it.
  if awk 'NF != 3 || $1 !~ /^\([0-9]+\.[0-9][0-9][0-9][0-9][0-9][0-9]\)$/ { bad = 1 } END { exit bad }' "$work/$r.log"; then
    ok "record ($r) lines are candump -L format"
  else
    bad "record ($r) lines are not '(sec.usec) iface frame': $(head -n 2 "$work/$r.log" | tr '\n' '|')"
  fi
done
finish
