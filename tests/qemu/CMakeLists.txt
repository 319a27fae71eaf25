# VM tests: each script runs in a small qemu guest (TCG) that has a real SocketCAN vcan0,
# through tests/qemu/run. Label "qemu"; `ctest -LE qemu` leaves them out (the sanitizer tree).
# qemu_prepare downloads the kernel and builds the initramfs once (cached in tests/qemu/cache
# or $SAIL_QEMU_CACHE); the others require it as a fixture.
set(SAIL_QEMU_RUN ${CMAKE_CURRENT_SOURCE_DIR}/run)
set(SAIL_QEMU_TEST_TIMEOUT 240)   # ctest's limit; the harness kills qemu first (SAIL_QEMU_TIMEOUT)
set(SAIL_QEMU_GUEST_TIMEOUT 200)

add_test(NAME qemu_prepare COMMAND bash ${SAIL_QEMU_RUN} --prepare)
set_tests_properties(qemu_prepare PROPERTIES
  LABELS qemu
  FIXTURES_SETUP sail_qemu
  TIMEOUT 900
  SKIP_RETURN_CODE 77)

function(sail_qemu_test name script)
  add_test(NAME qemu_${name}
    COMMAND bash ${SAIL_QEMU_RUN} ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${CMAKE_BINARY_DIR}/bin
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(qemu_${name} PROPERTIES
    LABELS qemu
    FIXTURES_REQUIRED sail_qemu
    SKIP_RETURN_CODE 77
    TIMEOUT ${SAIL_QEMU_TEST_TIMEOUT}
    ENVIRONMENT "SAIL_QEMU_TIMEOUT=${SAIL_QEMU_GUEST_TIMEOUT};SAIL_BIN_DIR=${CMAKE_BINARY_DIR}/bin"
    ${ARGN})
endfunction()

sail_qemu_test(smoke smoke.sh)
sail_qemu_test(sail_can_record sail_can_record.sh)
# Checks the recorded timing in loose bands; seen to hold with another VM beside it.
sail_qemu_test(sail_can_replay sail_can_replay.sh)
sail_qemu_test(sail_can_filters sail_can_filters.sh)
sail_qemu_test(python_can python_can.sh)
sail_qemu_test(unit_socketcan unit_socketcan.sh)
sail_qemu_test(canplayer canplayer.sh)

# sail-bench run --mode vm end to end: runs on the host (sail-bench boots the VM itself
# through run + bench_run.sh), a 45 s real-time scenario in the guest on vcan0, the
# outputs checked against the loosened step_up bands. About 60 s alone.
add_test(NAME qemu_bench
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench_vm.sh ${CMAKE_BINARY_DIR}/bin
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(qemu_bench PROPERTIES
  LABELS qemu
  FIXTURES_REQUIRED sail_qemu
  SKIP_RETURN_CODE 77
  TIMEOUT ${SAIL_QEMU_TEST_TIMEOUT}
  ENVIRONMENT "SAIL_QEMU_TIMEOUT=${SAIL_QEMU_GUEST_TIMEOUT};SAIL_BIN_DIR=${CMAKE_BINARY_DIR}/bin")
