#!/usr/bin/env bash
# sail-can record --filter on a real SocketCAN bus: each recorder gets exactly the frames
# its filters accept (the kernel's rule, candump's syntax), the same frames a candump with
# the same filters gets, with kernel timestamps: monotone, equal to candump's (within 50 ms)
# and taken on arrival, not when the recorder reads (checked by stopping a recorder with
# SIGSTOP while frames arrive). Also: --duration stops the recorder by itself, SIGTERM
# stops it with its file flushed.
# usage: sail_can_filters.sh [BIN_DIR]
source "$(dirname "$0")/lib.sh"
need_vcan
need_sail_can "$(bin_dir "${1:-}")"
work_dir

# The traffic: probes around each filter's edges, 8 rounds with the round in the data.
probes=(343 343:R 743 342 00000343 18DAF110 18DAF1F1 18DAF200 18DAF100:R 7E0 7E8 7EF 7DF 7F0
  123 000007E0 1FFFFFFF 000 7FF)
: >"$work/traffic.log"
for r in 0 1 2 3 4 5 6 7; do
  for p in "${probes[@]}"; do
    if [ "${p%:R}" != "$p" ]; then f="${p%:R}#R"; else printf -v f '%s#%02X%02X' "$p" "$r" "$((r * 17))"; fi
    echo "(1700000000.000000) vcan0 $f" >>"$work/traffic.log"
  done
done
n_traffic=$(wc -l <"$work/traffic.log")

# Filter sets: name and filters (several = union, as candump takes them after a comma).
names=(std343 ext18daf1 obd_union not343)
declare -A sets=([std343]="343:7FF" [ext18daf1]="18DAF100:1FFFFF00" [obd_union]="7E0:7F0 18DAF110:1FFFFFFF" [not343]="343~7FF")

# filter_frames FILTERS... <FRAMES: the frames the kernel accepts (raw.c): (id & mask) ==
# (fid & mask), where id carries the EFF (bit 31) and RTR (bit 30) flags, an 8-digit fid
# sets EFF, "~" inverts; several filters are a union. (awk on hex nibbles: mawk has no and())
filter_frames() {
  awk -v spec="$*" '
    function hv(c) { return index("0123456789ABCDEF", toupper(c)) - 1 }
    function pad8(h) { while (length(h) < 8) h = "0" h; return h }
    function band(a, b,   i, r) { r = ""; for (i = 1; i <= 8; i++) r = r AND[hv(substr(a, i, 1)), hv(substr(b, i, 1))]; return r }
    function flagged(h, add,   t) { t = hv(substr(h, 1, 1)) + add; return substr("0123456789ABCDEF", t + 1, 1) substr(h, 2) }
    BEGIN {
      for (x = 0; x < 16; x++) for (y = 0; y < 16; y++) {
        r = 0; bit = 1; xx = x; yy = y
        for (k = 0; k < 4; k++) { if (xx % 2 && yy % 2) r += bit; xx = int(xx / 2); yy = int(yy / 2); bit *= 2 }
        AND[x, y] = substr("0123456789ABCDEF", r + 1, 1)
      }
      nf = split(spec, fs, " ")
      for (i = 1; i <= nf; i++) {
        inv[i] = index(fs[i], "~") > 0
        split(fs[i], p, /[:~]/)
        fid = pad8(p[1]); if (length(p[1]) == 8) fid = flagged(fid, 8)
        mask[i] = pad8(p[2]); want[i] = band(fid, mask[i])
      }
    }
    {
      h = substr($0, 1, index($0, "#") - 1)
      id = pad8(h)
      id = flagged(id, (length(h) == 8 ? 8 : 0) + (substr($0, index($0, "#") + 1) == "R" ? 4 : 0))
      for (i = 1; i <= nf; i++) if ((band(id, mask[i]) == want[i]) != inv[i]) { print; next }
    }'
}

n_ref=$((n_traffic + 5))
base=$(rx_count)
base_all=$(rx_count_unfiltered)
pids=()
timeout 120 candump -L -n $n_ref vcan0 >"$work/ref.candump" &
ref_pid=$!
entries=0
for s in "${names[@]}"; do
  args=()
  for f in ${sets[$s]}; do args+=(--filter "$f"); entries=$((entries + 1)); done
  timeout 120 "$sail_can" record --bus socketcan:vcan0 "${args[@]}" -o "$work/$s.log" 2>"$work/$s.err" &
  pids+=($!)
  spec=${sets[$s]}
  # Line-buffered, so we can see when it has everything.
  timeout 120 stdbuf -oL candump -L "vcan0,${spec// /,}" >"$work/$s.candump" &
  pids+=($!)
done
# The recorder that is stopped (SIGSTOP) while its frames arrive.
"$sail_can" record --bus socketcan:vcan0 --filter 555:7FF -o "$work/stopped.log" 2>"$work/stopped.err" &
stopped=$!
# Ready: 1 unfiltered socket (candump) and every filter in place.
wait_rx_state $((base_all + 1)) $((base + 1 + 2 * entries + 1))
# --duration 2: stops by itself (the subshell notes when); the traffic below lasts longer.
(
  t0=$EPOCHREALTIME rc=0
  timeout 120 "$sail_can" record --bus socketcan:vcan0 --duration 2 -o "$work/duration.log" 2>"$work/duration.err" || rc=$?
  echo "$rc $t0 $EPOCHREALTIME" >"$work/duration.exit"
) &
dur=$!
wait_rx_state $((base_all + 2)) $((base + 2 + 2 * entries + 1))
log "$((${#names[@]} + 2)) recorders, $((${#names[@]} + 1)) candumps listening; sending $n_ref frames"

kill -STOP $stopped
canplayer -t -g 1 -I "$work/traffic.log"
for i in 1 2 3 4 5; do
  cansend vcan0 "555#0$i"
  nap 0.3
done
nap 1
kill -CONT $stopped

wait $dur || true
read -r rc t0 t1 <"$work/duration.exit"
check_eq "record --duration 2 exits 0 by itself" 0 "$rc"
took=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.2f", b - a }')
# 2 s after its start, plus process start-up under TCG.
check "record --duration 2 stopped after 2 s (${took}s from exec to exit)" awk -v t="$took" 'BEGIN { exit !(t >= 2 && t < 15) }'
check "record --duration wrote a candump -L log" awk 'NF != 3 { bad = 1 } END { exit bad || NR == 0 }' "$work/duration.log"

rc=0
wait $ref_pid || rc=$?
check_eq "the unfiltered candump saw all $n_ref frames (exit)" 0 "$rc"
mapfile -t ref < <(frames "$work/ref.candump")
declare -A expected=()
for s in "${names[@]}"; do
  # shellcheck disable=SC2086
  expected[$s]=$(printf '%s\n' "${ref[@]}" | filter_frames ${sets[$s]})
  # Stop the listeners once they have written what they should (sail-can flushes at
  # least every second; if it does not, this waits 10 s and the check below says so).
  n=$(grep -c . <<<"${expected[$s]}" || true)
  wait_lines "$work/$s.candump" "$n" 10 || true
  wait_lines "$work/$s.log" "$n" 10 || true
done
wait_lines "$work/stopped.log" 5 10 || true
kill -TERM $stopped "${pids[@]}"
for p in "${pids[@]}" $stopped; do
  rc=0
  wait "$p" || rc=$?
  [ $rc = 0 ] || [ $rc = 143 ] || bad "a listener exited with status $rc"
done

for s in "${names[@]}"; do
  expect=${expected[$s]}
  want_n=$(grep -c . <<<"$expect" || true)
  got=$(frames "$work/$s.log")
  if [ "$got" = "$expect" ]; then
    ok "record ${sets[$s]// / + }: exactly the $want_n matching frames, in order"
  else
    bad "record ${sets[$s]// / + }: frames differ from the kernel's rule (< expected, > got):"
    diff <(echo "$expect") <(echo "$got") | head -n 8 || true
  fi
  check "record ${sets[$s]// / + }: same frames as candump vcan0,${sets[$s]// /,}" \
    cmp -s <(frames "$work/$s.candump") <(echo "$got")
  check "record ${sets[$s]// / + }: timestamps monotone" monotone "$work/$s.log"
  if [ "$(wc -l <"$work/$s.log")" = "$(wc -l <"$work/$s.candump")" ]; then
    d=$(max_stamp_diff_ms "$work/$s.log" "$work/$s.candump")
    check "record ${sets[$s]// / + }: timestamps within 50 ms of candump's (max ${d} ms)" \
      awk -v d="$d" 'BEGIN { exit !(d <= 50) }'
  fi
done

# The stopped recorder: 5 frames 200 ms apart arrived while it could not read; kernel
# timestamps keep their spacing (a read-time clock would bunch them after SIGCONT).
grep ' 555#' "$work/ref.candump" >"$work/stopped.ref"
check_eq "stopped recorder got the 5 frames after SIGCONT" "$(frames "$work/stopped.ref" | tr '\n' ' ')" "$(frames "$work/stopped.log" | tr '\n' ' ')"
if [ "$(wc -l <"$work/stopped.log")" = 5 ]; then
  d=$(max_stamp_diff_ms "$work/stopped.log" "$work/stopped.ref")
  check "stopped recorder: arrival (kernel) timestamps, within 50 ms of candump's (max ${d} ms)" \
    awk -v d="$d" 'BEGIN { exit !(d <= 50) }'
  span=$(stamps "$work/stopped.log" | awk 'NR == 1 { a = $1 } { b = $1 } END { printf "%.3f", b - a }')
  check "stopped recorder: the 5 frames span ${span}s (sent 0.3 s apart)" awk -v s="$span" 'BEGIN { exit !(s >= 1.0) }'
fi
finish
