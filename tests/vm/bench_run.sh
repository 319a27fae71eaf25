#!/bin/bash
# The guest side of `sail-bench run SCENARIO --mode vm`: sail-bench on the host runs
#   tests/vm/run tests/vm/bench_run.sh BIN_DIR SCENARIO [sail-bench run options...]
# and this runs the same command in the guest, where SAIL_VM=1 makes sail-bench's vm mode
# start sail-vsl serve, sail-plant and sail-firmware on the guest's real vcan0 with
# `candump -L vcan0` recording the bus. The outputs go to $SAIL_VM_OUT, which
# tests/vm/run copies to $SAIL_VM_OUT_HOST (the run's DIR) afterwards.
set -u
if [ "${SAIL_VM:-}" != 1 ] || [ -z "${SAIL_VM_OUT:-}" ]; then
  echo "bench_run.sh: runs in the VM: sail-bench run SCENARIO --mode vm (or tests/vm/run $0 BIN SCENARIO)" >&2
  exit 2
fi
if [ $# -lt 2 ]; then
  echo "usage: bench_run.sh BIN_DIR SCENARIO [sail-bench run options...]" >&2
  exit 2
fi
bin=$1 scenario=$2
shift 2
mkdir -p "$SAIL_VM_OUT"
exec "$bin/sail-bench" run "$scenario" --mode vm --out "$SAIL_VM_OUT" "$@"
