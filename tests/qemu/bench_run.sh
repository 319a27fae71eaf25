#!/bin/bash
# The guest side of `sail-bench run SCENARIO --mode vm`: sail-bench on the host runs
#   tests/qemu/run tests/qemu/bench_run.sh BIN_DIR SCENARIO [sail-bench run options...]
# and this runs the same command in the guest, where SAIL_QEMU_GUEST=1 makes sail-bench's vm mode
# start sail-vsl serve, sail-plant and sail-firmware on the guest's real vcan0 with
# `candump -L vcan0` recording the bus. The outputs go to $SAIL_QEMU_OUT, which
# tests/qemu/run copies to $SAIL_QEMU_OUT_HOST (the run's DIR) afterwards.
set -u
if [ "${SAIL_QEMU_GUEST:-}" != 1 ] || [ -z "${SAIL_QEMU_OUT:-}" ]; then
  echo "bench_run.sh: runs in the VM: sail-bench run SCENARIO --mode vm (or tests/qemu/run $0 BIN SCENARIO)" >&2
  exit 2
fi
if [ $# -lt 2 ]; then
  echo "usage: bench_run.sh BIN_DIR SCENARIO [sail-bench run options...]" >&2
  exit 2
fi
bin=$1 scenario=$2
shift 2
mkdir -p "$SAIL_QEMU_OUT"
exec "$bin/sail-bench" run "$scenario" --mode vm --out "$SAIL_QEMU_OUT" "$@"
