# A cross build's programs as the target runs them (under CMAKE_CROSSCOMPILING_EMULATOR):
#   cross_bench_check     the standard scenarios closed loop in lockstep, the target's
#                         plant + firmware core + VSL core, against bench/bands.json
#   cross_replay_matches_host
#                         the host build records i24_morning; the host's and the target's
#                         `sail-bench replay --out` of it give the same ACC_CONTROL stream,
#                         byte for byte (skips when the host build is missing)
#   cross_dependencies    every library the target's programs load is an arm64 Debian
#                         package's, none from the host, no RUNPATH, no Ceres/SQLite
#   cross_package         the Pi's .deb (cpack -G DEB): its files in a scratch root,
#                         systemd-analyze verify, lintian without errors
set(SAIL_HOST_BIN_DIR ${CMAKE_SOURCE_DIR}/build/bin CACHE PATH "The host build's programs (for the replay comparison)")
list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " sail_emulator)

add_test(NAME cross_bench_check
  COMMAND sail-bench check step_up step_down lead_brake cut_in fault_acc_timeout)
add_test(NAME cross_replay_matches_host
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/replay_matches_host.sh ${SAIL_HOST_BIN_DIR} ${CMAKE_BINARY_DIR}/bin "${sail_emulator}")
add_test(NAME cross_dependencies
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_dependencies.sh ${CMAKE_LIBRARY_ARCHITECTURE}
    ${CMAKE_BINARY_DIR}/bin/sail-firmware ${CMAKE_BINARY_DIR}/bin/sail-can ${CMAKE_BINARY_DIR}/bin/sail-bench)
add_test(NAME cross_package
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_package.sh ${CMAKE_BINARY_DIR} ${PROJECT_VERSION} ${SAIL_DEB_ARCH})
# cpack installs the tree again: not beside the tests that run its programs.
set_tests_properties(cross_package PROPERTIES RUN_SERIAL TRUE)
set_tests_properties(cross_bench_check cross_replay_matches_host cross_dependencies cross_package PROPERTIES
  LABELS cross TIMEOUT 600 SKIP_RETURN_CODE 77)

# sail-bench run step_up --mode hil in the VM harness (tests/qemu): the host build's bench PC
# side (sail-bench, sail-plant, sail-vsl) and this build's sail-firmware under qemu-aarch64
# as the Pi, both on the guest's real vcan0, the GPS over a pty.
#   qemu_bench_hil        step_up cut to 70 s (its first step, 40 -> 45 mph, moved to
#                         t = 20 s) against that step's band: about 100 s, in tools/sail test
#   qemu_bench_hil_full   the whole step_up (420 s of real time, three steps) against
#                         bench/bands.json's step_up bands: about 8 min; label long, which
#                         tools/sail test leaves out to keep CI under 45 minutes
#                         (cd build-aarch64 && ctest -L long)
# COST: started first, so the real-time run overlaps the other tests.
add_test(NAME qemu_bench_hil
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/qemu/run ${CMAKE_SOURCE_DIR}/tests/qemu/bench_hil.sh ${SAIL_HOST_BIN_DIR} ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(qemu_bench_hil PROPERTIES
  LABELS "cross;qemu" TIMEOUT 420 SKIP_RETURN_CODE 77 COST 1000
  ENVIRONMENT "SAIL_QEMU_TIMEOUT=360;SAIL_HIL_DURATION=70")
add_test(NAME qemu_bench_hil_full
  COMMAND bash ${CMAKE_SOURCE_DIR}/tests/qemu/run ${CMAKE_SOURCE_DIR}/tests/qemu/bench_hil.sh ${SAIL_HOST_BIN_DIR} ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(qemu_bench_hil_full PROPERTIES
  LABELS "cross;qemu;long" TIMEOUT 780 SKIP_RETURN_CODE 77 COST 2000
  ENVIRONMENT "SAIL_QEMU_TIMEOUT=660")
