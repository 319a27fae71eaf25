# shellcheck shell=bash
# Helpers for the tests/qemu/*.sh scripts (sourced). They run inside the VM that
# tests/qemu/run boots, or directly on a host that has a vcan0.
set -euo pipefail

test_name=${0##*/}
test_name=${test_name%.sh}
checks_ok=0
checks_failed=0
t_start=$EPOCHREALTIME

log() { echo "[$test_name] $*"; }
ok() {
  checks_ok=$((checks_ok + 1))
  echo "ok: $*"
}
bad() {
  checks_failed=$((checks_failed + 1))
  echo "FAIL: $*"
}
# check DESCRIPTION COMMAND...: runs COMMAND, counts the result.
check() {
  local what=$1
  shift
  if "$@"; then ok "$what"; else bad "$what"; fi
}
# check_eq DESCRIPTION EXPECTED ACTUAL
check_eq() {
  if [ "$2" = "$3" ]; then ok "$1 ($3)"; else bad "$1: expected '$2', got '$3'"; fi
}
skip_test() {
  echo "SKIP: $*"
  exit 77
}
finish() {
  local t
  t=$(awk -v s="$t_start" -v e="$EPOCHREALTIME" 'BEGIN { printf "%.1f", e - s }')
  echo "[$test_name] $checks_ok checks ok, $checks_failed failed (${t}s in the guest)"
  [ "$checks_failed" = 0 ]
}

# Where the project's programs are: $1 of the script, else $SAIL_BIN_DIR, else build/bin.
bin_dir() {
  local d=${1:-${SAIL_BIN_DIR:-}}
  [ -n "$d" ] || d=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)/build/bin
  echo "$d"
}
# need_sail_can BIN_DIR: sets $sail_can. Missing: a failure when the directory was named
# (ctest names it: the build should have made it), else a skip.
need_sail_can() {
  sail_can=$1/sail-can
  [ -x "$sail_can" ] && return 0
  if [ -n "${SAIL_BIN_DIR:-}" ] || [ "${sail_bin_named:-0}" = 1 ]; then
    echo "FAIL: $sail_can is missing (build the sail-can target)"
    exit 1
  fi
  skip_test "$sail_can not built"
}
if [ -n "${1:-}" ]; then sail_bin_named=1; fi

# Fail fast (skip) when there is no vcan0: outside the VM on a host without SocketCAN.
need_vcan() {
  ip link show vcan0 >/dev/null 2>&1 ||
    skip_test "no vcan0 here (run through tests/qemu/run, or create one: ip link add dev vcan0 type vcan)"
  command -v candump >/dev/null || skip_test "can-utils not installed"
}

# A scratch directory on the guest's tmpfs; copied to $SAIL_QEMU_OUT/<test> on exit so a
# failing run can be inspected from the host (SAIL_QEMU_OUT_HOST, SAIL_QEMU_KEEP).
work_dir() {
  work=$(mktemp -d "/tmp/$test_name.XXXXXX")
  trap 'rc=$?; jobs -p | xargs -r kill 2>/dev/null || true; save_work; exit $rc' EXIT
}
save_work() {
  if [ -n "${SAIL_QEMU_OUT:-}" ] && [ -d "${work:-}" ]; then
    mkdir -p "$SAIL_QEMU_OUT/$test_name" && cp -a "$work/." "$SAIL_QEMU_OUT/$test_name/" || true
  fi
}

# nap SECONDS: sleep without a fork (a read timing out on a FIFO nobody writes); process
# start-up is the slow part under TCG.
nap() {
  if [ -z "${nap_fd:-}" ]; then
    local fifo
    fifo=$(mktemp -u /tmp/.nap.XXXXXX)
    mkfifo "$fifo"
    exec {nap_fd}<>"$fifo"
    rm -f "$fifo"
  fi
  read -r -t "$1" -u "$nap_fd" _ || true
}

# Number of raw CAN receivers registered on vcan0 (one per socket filter), from
# /proc/net/can/rcvlist_* (no fork). Used as a start barrier: a listener counts once its
# socket is bound, so senders can start after it. rx_count_unfiltered: those in rx_all only
# (sockets without a filter: candump vcan0, or a socket whose CAN_RAW_FILTER is not set yet).
rx_count() { _rx_lines /proc/net/can/rcvlist_*; }
rx_count_unfiltered() { _rx_lines /proc/net/can/rcvlist_all; }
_rx_lines() {
  local f dev rest n=0
  for f in "$@"; do
    [ -r "$f" ] || continue
    while read -r dev rest; do
      [ "$dev" = vcan0 ] && [ "${rest##* }" = raw ] && n=$((n + 1))
    done <"$f"
  done
  echo $n
}
# wait_rx_state UNFILTERED TOTAL [SECONDS]: wait until exactly UNFILTERED receivers have no
# filter and TOTAL are registered: a filtering recorder is ready once its filters replaced
# the default one (frames queued before that would not have been filtered).
wait_rx_state() {
  local want_all=$1 want=$2 limit=${3:-20} i=0
  [ -r /proc/net/can/rcvlist_all ] || { nap 1; return 0; }
  while [ "$(rx_count_unfiltered)" != "$want_all" ] || [ "$(rx_count)" != "$want" ]; do
    i=$((i + 1))
    [ $i -le $((limit * 20)) ] || {
      bad "vcan0 receivers: $(rx_count_unfiltered) unfiltered of $(rx_count) after ${limit}s, want $want_all of $want"
      return 1
    }
    nap 0.05
  done
}
# wait_rx N [SECONDS]: wait until at least N receivers are registered on vcan0.
wait_rx() {
  local want=$1 limit=${2:-20} i=0
  if [ ! -r /proc/net/can/rcvlist_all ]; then
    nap 1
    return 0
  fi
  while [ "$(rx_count)" -lt "$want" ]; do
    i=$((i + 1))
    [ $i -le $((limit * 20)) ] || { bad "no listener on vcan0 after ${limit}s (have $(rx_count), want $want)"; return 1; }
    nap 0.05
  done
}
# wait_lines FILE N [SECONDS]: wait until FILE has at least N lines.
wait_lines() {
  local f=$1 want=$2 limit=${3:-20} i=0
  while [ "$(wc -l <"$f" 2>/dev/null || echo 0)" -lt "$want" ]; do
    i=$((i + 1))
    [ $i -le $((limit * 10)) ] || return 1
    nap 0.1
  done
}

# candump -L lines "(ts) iface FRAME" -> FRAME only (ids and data; flags stay in FRAME).
frames() { awk '{ print $3 }' "$@"; }
# -> timestamps only
stamps() { awk '{ gsub(/[()]/, "", $1); print $1 }' "$@"; }
# Are the timestamps in FILE non-decreasing?
monotone() { stamps "$1" | awk 'NR > 1 && $1 < p { bad = 1 } { p = $1 } END { exit bad }'; }
# Largest |a-b| of two equally long timestamp columns, in ms.
max_stamp_diff_ms() {
  paste <(stamps "$1") <(stamps "$2") |
    awk '{ d = ($1 - $2) * 1000; if (d < 0) d = -d; if (d > m) m = d } END { printf "%.3f", m + 0 }'
}
# Show the first differing lines of two frame lists.
show_diff() { diff <(frames "$1") <(frames "$2") | head -n "${3:-10}" || true; }
