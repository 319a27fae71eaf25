# VM tests: each script runs in a small qemu guest (TCG) that has a real SocketCAN vcan0,
# through tests/vm/run. Label "vm"; `ctest -LE vm` leaves them out (the sanitizer tree).
# vm_prepare downloads the kernel and builds the initramfs once (cached in tests/vm/cache
# or $SAIL_VM_CACHE); the others require it as a fixture.
set(SAIL_VM_RUN ${CMAKE_CURRENT_SOURCE_DIR}/run)
set(SAIL_VM_TEST_TIMEOUT 240)   # ctest's limit; the harness kills qemu first (SAIL_VM_TIMEOUT)
set(SAIL_VM_GUEST_TIMEOUT 200)

add_test(NAME vm_prepare COMMAND bash ${SAIL_VM_RUN} --prepare)
set_tests_properties(vm_prepare PROPERTIES
  LABELS vm
  FIXTURES_SETUP sail_vm
  TIMEOUT 900
  SKIP_RETURN_CODE 77)

function(sail_vm_test name script)
  add_test(NAME vm_${name}
    COMMAND bash ${SAIL_VM_RUN} ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${CMAKE_BINARY_DIR}/bin
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(vm_${name} PROPERTIES
    LABELS vm
    FIXTURES_REQUIRED sail_vm
    SKIP_RETURN_CODE 77
    TIMEOUT ${SAIL_VM_TEST_TIMEOUT}
    ENVIRONMENT "SAIL_VM_TIMEOUT=${SAIL_VM_GUEST_TIMEOUT};SAIL_BIN_DIR=${CMAKE_BINARY_DIR}/bin"
    ${ARGN})
endfunction()

sail_vm_test(smoke smoke.sh)
sail_vm_test(sail_can_record sail_can_record.sh)
# Checks the recorded timing in loose bands; seen to hold with another VM beside it.
sail_vm_test(sail_can_replay sail_can_replay.sh)
sail_vm_test(sail_can_filters sail_can_filters.sh)
sail_vm_test(python_can python_can.sh)
sail_vm_test(unit_socketcan unit_socketcan.sh)
sail_vm_test(canplayer canplayer.sh)

# sail-bench run --mode vm end to end: runs on the host (sail-bench boots the VM itself
# through run + bench_run.sh), a 45 s real-time scenario in the guest on vcan0, the
# outputs checked against the loosened step_up bands. About 60 s alone.
add_test(NAME vm_bench
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench_vm.sh ${CMAKE_BINARY_DIR}/bin
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(vm_bench PROPERTIES
  LABELS vm
  FIXTURES_REQUIRED sail_vm
  SKIP_RETURN_CODE 77
  TIMEOUT ${SAIL_VM_TEST_TIMEOUT}
  ENVIRONMENT "SAIL_VM_TIMEOUT=${SAIL_VM_GUEST_TIMEOUT};SAIL_BIN_DIR=${CMAKE_BINARY_DIR}/bin")
