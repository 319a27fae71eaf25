#!/usr/bin/env bash
# The library's SocketCAN unit tests (tests/can/test_bus_socketcan.cpp, SocketCanVcan.*)
# against a real vcan0: frame exchange with kernel timestamps, kernel filters,
# receive_own, CAN FD opt-in, non-blocking receive on a simulated clock, errors for
# unknown and non-CAN interfaces. They skip on the host, which has no AF_CAN.
# usage: unit_socketcan.sh [BIN_DIR]
source "$(dirname "$0")/lib.sh"
need_vcan
bin=$(bin_dir "${1:-}")
tests="$bin/sail_can_tests"
[ -x "$tests" ] || { echo "FAIL: $tests is missing (build sail_can_tests)"; exit 1; }
out=$("$tests" --gtest_filter='SocketCanVcan.*' 2>&1) || { echo "$out"; bad "SocketCanVcan tests failed"; finish; exit 1; }
echo "$out" | grep -E '^\[ +(OK|SKIPPED|FAILED) +\]' || true
ran=$(echo "$out" | grep -c '^\[       OK \]' || true)
skipped=$(echo "$out" | grep -c '^\[  SKIPPED \]' || true)
check "SocketCanVcan tests ran (not skipped) in the VM" test "$ran" -ge 5
check_eq "none skipped" 0 "$skipped"
finish
