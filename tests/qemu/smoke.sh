#!/usr/bin/env bash
# The VM works: vcan0 is up and can-utils' candump -L sees exactly what cansend sends
# (classic, 29-bit, RTR, empty, CAN FD) and every frame cangen sends.
# usage: smoke.sh [BIN_DIR]   (BIN_DIR unused; can-utils only)
source "$(dirname "$0")/lib.sh"
need_vcan
work_dir

read -r flags </sys/class/net/vcan0/flags
check "vcan0 is up (flags $flags)" test $((flags & 1)) = 1
read -r mtu </sys/class/net/vcan0/mtu
log "vcan0 mtu $mtu ($([ "$mtu" = 72 ] && echo 'CAN FD capable' || echo classic))"

sent=(123#DEADBEEF 7FF# 000#00 12345678#0102030405060708 1FFFFFFF#11 321#R 00000321#R)
expect=("${sent[@]}")
if [ "$mtu" = 72 ]; then
  sent+=(456##0 456##1112233445566778899AA 18DAF110##30011223344556677)
  # candump shows the FDF flag (4) and pads FD payloads to the next valid length.
  expect+=(456##4 456##5112233445566778899AA0000 18DAF110##70011223344556677)
fi
gen_n=50
total=$((${#sent[@]} + gen_n))

base=$(rx_count)
timeout 60 candump -L -n "$total" vcan0 >"$work/candump.log" &
dump=$!
wait_rx $((base + 1))
for f in "${sent[@]}"; do cansend vcan0 "$f"; done
cangen vcan0 -g 1 -n "$gen_n" -I 2A5 -L 8 -D i
wait $dump || bad "candump did not see $total frames (exit $?)"

mapfile -t lines <"$work/candump.log"
check_eq "candump captured every frame" "$total" "${#lines[@]}"
mismatch=0
for i in "${!expect[@]}"; do
  read -r _ iface frame <<<"${lines[$i]:-}"
  if [ "$frame" != "${expect[$i]}" ] || [ "$iface" != vcan0 ]; then
    bad "cansend ${sent[$i]}: candump shows '$iface $frame', expected 'vcan0 ${expect[$i]}'"
    mismatch=1
  fi
done
[ $mismatch = 0 ] && ok "cansend: ${#sent[@]} frames exact (${sent[*]})"

# cangen -I 2A5 -L 8 -D i: id 2A5, 8 bytes, the first byte counts up from 0.
mismatch=0
for ((i = 0; i < gen_n; i++)); do
  read -r _ _ frame <<<"${lines[$((${#sent[@]} + i))]:-}"
  printf -v want '2A5#%02X00000000000000' "$i"
  if [ "$frame" != "$want" ]; then
    bad "cangen frame $i: got '$frame', expected '$want'"
    mismatch=1
    break
  fi
done
[ $mismatch = 0 ] && ok "cangen: $gen_n frames 2A5#<counter> in order"
check "candump timestamps are monotone" monotone "$work/candump.log"
finish
