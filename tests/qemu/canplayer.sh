#!/usr/bin/env bash
# can-utils canplayer plays logs that sail-can wrote: `sail-can gen -o` (RAV4 traffic
# from the project DBC, candump format) and `sail-can convert` of it from ASC back to
# candump. What canplayer puts on vcan0, as candump -L sees it, is the log frame for
# frame; and `sail-can check` finds every checksum and counter of the capture intact.
# usage: canplayer.sh [BIN_DIR]
source "$(dirname "$0")/lib.sh"
need_vcan
need_sail_can "$(bin_dir "${1:-}")"
work_dir
command -v canplayer >/dev/null || skip_test "canplayer not installed"
dbc=$(cd "$(dirname "$0")/../.." && pwd)/dbc/toyota_rav4_tss2.dbc
n=300

"$sail_can" gen --dbc "$dbc" --count $n --seed 3 --log-bus vcan0 -o "$work/gen.log" 2>/dev/null
"$sail_can" convert "$work/gen.log" "$work/gen.asc" 2>/dev/null
"$sail_can" convert --to candump "$work/gen.asc" "$work/from_asc.log" 2>/dev/null
check_eq "the ASC round trip keeps every frame" "$(frames "$work/gen.log")" "$(frames "$work/from_asc.log")"

play() {  # play NAME LOG: canplayer LOG onto vcan0 while candump -L records it
  local name=$1 file=$2 base
  base=$(rx_count)
  timeout 60 candump -L -n $n vcan0 >"$work/$name.candump" &
  local dump=$!
  wait_rx $((base + 1))
  timeout 60 canplayer -I "$file" vcan0=vcan0 || bad "canplayer $name exited $?"
  wait $dump || bad "candump did not see $n frames from canplayer $name (exit $?)"
  check_eq "canplayer plays sail-can's $name log frame for frame" "$(frames "$file")" "$(frames "$work/$name.candump")"
}
play gen "$work/gen.log"
# The ASC log converted back carries the interface name canplayer maps: can0 -> rename.
sed 's/ can0 / vcan0 /' "$work/from_asc.log" >"$work/from_asc_vcan0.log"
play from_asc "$work/from_asc_vcan0.log"

"$sail_can" check --dbc "$dbc" "$work/gen.candump" >"$work/check.txt" 2>&1
check_eq "sail-can check finds no checksum, counter or length fault in canplayer's output" 0 $?
finish
