#!/usr/bin/env bash
# python-can (Debian's python3-can, interface socketcan) and sail-can on one real bus:
# frames python-can sends are what sail-can record writes, and frames sail-can replay sends
# are what python-can receives (ids, flags, data, and the same kernel timestamps candump
# sees). One python process does both directions (python start-up under TCG is slow).
# usage: python_can.sh [BIN_DIR]
source "$(dirname "$0")/lib.sh"
need_vcan
need_sail_can "$(bin_dir "${1:-}")"
py=/usr/bin/python3
[ -x $py ] && [ -f /usr/lib/python3/dist-packages/can/__init__.py ] || skip_test "$py with python-can (python3-can) not installed"
work_dir

read -r mtu </sys/class/net/vcan0/mtu
fd=0
fdopt=()
[ "$mtu" = 72 ] && fd=1 && fdopt=(--fd)

# What sail-can replays to python-can (timestamps 5 ms apart).
back=(100#11 7FF# 18DAF110#0102030405060708 00000042#R 321#R 5A5#A1A2A3A4A5A6A7A8)
[ $fd = 1 ] && back+=(600##5000102030405060708090A0B 18DB33F1##4112233445566778899AABBCCDDEEFF00)
for i in "${!back[@]}"; do
  printf '(1700000000.%06d) can0 %s\n' $((i * 5000)) "${back[$i]}"
done >"$work/back.log"

cat >"$work/peer.py" <<'PY'
import os, sys, time
import can

work, fd, n_back = sys.argv[1], sys.argv[2] == "1", int(sys.argv[3])

def text(m):  # candump -L frame text, FD flags with FDF (4) as candump prints them
    ident = ("%08X" if m.is_extended_id else "%03X") % m.arbitration_id
    if m.is_remote_frame:
        return ident + "#R"
    data = bytes(m.data).hex().upper()
    if m.is_fd:
        return "%s##%X%s" % (ident, 4 | (1 if m.bitrate_switch else 0) | (2 if m.error_state_indicator else 0), data)
    return ident + "#" + data

bus = can.Bus(interface="socketcan", channel="vcan0", fd=fd, receive_own_messages=False)
out = [
    can.Message(arbitration_id=0x123, data=bytes.fromhex("DEADBEEF"), is_extended_id=False),
    can.Message(arbitration_id=0x7FF, data=b"", is_extended_id=False),
    can.Message(arbitration_id=0x18DAF110, data=bytes(range(8)), is_extended_id=True),
    can.Message(arbitration_id=0x1FFFFFFF, data=b"\x11", is_extended_id=True),
    can.Message(arbitration_id=0x321, is_remote_frame=True, dlc=0, is_extended_id=False),
    can.Message(arbitration_id=0x00000321, is_remote_frame=True, dlc=0, is_extended_id=True),
]
if fd:
    out += [
        can.Message(arbitration_id=0x456, data=bytes(range(12)), is_fd=True, bitrate_switch=True, is_extended_id=False),
        can.Message(arbitration_id=0x18DAF110, data=bytes(range(64)), is_fd=True, is_extended_id=True),
    ]
for i in range(40):  # a short stream, 2 ms apart
    out.append(can.Message(arbitration_id=0x200 + i, data=bytes([i, 255 - i]), is_extended_id=False))
with open(os.path.join(work, "py_sent.frames"), "w") as f:
    for m in out:
        f.write(text(m) + "\n")
for i, m in enumerate(out):
    bus.send(m)
    if i >= 8:
        time.sleep(0.002)
open(os.path.join(work, "py_sent.done"), "w").close()

# The other direction: the shell replays once we said we are listening (we already are).
got = []
deadline = time.monotonic() + 60
while len(got) < n_back and time.monotonic() < deadline:
    m = bus.recv(timeout=1.0)
    if m is not None:
        got.append(m)
with open(os.path.join(work, "py_recv.log"), "w") as f:
    for m in got:
        f.write("(%.6f) vcan0 %s\n" % (m.timestamp, text(m)))
bus.shutdown()
print("python-can %s: sent %d, received %d" % (can.__version__, len(out), len(got)))
PY

n_back=${#back[@]}
n_py=$((6 + 40 + (fd ? 2 : 0)))
base=$(rx_count)
timeout 120 "$sail_can" record --bus socketcan:vcan0 "${fdopt[@]}" --count $n_py -o "$work/rec.log" 2>"$work/rec.err" &
rec=$!
timeout 120 candump -L -n $((n_py + n_back)) vcan0 >"$work/ref.candump" &
dump=$!
wait_rx $((base + 2))

t0=$EPOCHREALTIME
timeout 120 $py "$work/peer.py" "$work" $fd $n_back >"$work/peer.out" 2>&1 &
peer=$!
for ((i = 0; i < 1200; i++)); do
  [ -e "$work/py_sent.done" ] || ! kill -0 $peer 2>/dev/null && break
  nap 0.1
done
log "python-can up and sending after $(awk -v a="$t0" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.1f", b - a }')s"
rc=0
wait $rec || rc=$?
check_eq "sail-can record got the $n_py python-can frames (exit)" 0 "$rc"
if cmp -s "$work/py_sent.frames" <(frames "$work/rec.log"); then
  ok "python-can -> sail-can record: $n_py frames identical (std, ext, RTR$([ $fd = 1 ] && echo ', FD'))"
else
  bad "python-can -> sail-can record differs (< sent, > recorded):"
  diff "$work/py_sent.frames" <(frames "$work/rec.log") | head -n 8 || true
fi

"$sail_can" replay --bus socketcan:vcan0 "${fdopt[@]}" "$work/back.log" 2>"$work/replay.err" ||
  bad "sail-can replay failed: $(cat "$work/replay.err")"
rc=0
wait $peer || rc=$?
sed 's/^/  /' "$work/peer.out"
check_eq "python-can peer exit" 0 "$rc"
wait $dump || bad "candump did not see $((n_py + n_back)) frames"
if cmp -s <(frames "$work/back.log") <(frames "$work/py_recv.log"); then
  ok "sail-can replay -> python-can: $n_back frames identical"
else
  bad "sail-can replay -> python-can differs (< replayed, > received):"
  diff <(frames "$work/back.log") <(frames "$work/py_recv.log") | head -n 8 || true
fi
tail -n "$n_back" "$work/ref.candump" >"$work/ref_back.candump"
if [ "$(wc -l <"$work/py_recv.log")" = "$n_back" ]; then
  d=$(max_stamp_diff_ms "$work/py_recv.log" "$work/ref_back.candump")
  check "python-can's receive timestamps are candump's (max diff ${d} ms)" awk -v d="$d" 'BEGIN { exit !(d <= 50) }'
fi
finish
