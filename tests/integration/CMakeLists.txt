# Across the parts: the built programs (sail-can, sail-plant, sail-bench, sail-firmware,
# sail-vsl, sail-calibrate) and the peers our logs must interoperate with (can-utils,
# python-can); every test here is labelled integration.
sail_test_binary(sail_integration_tests NO_UNITY
  LIBS sail_can nlohmann_json::nlohmann_json
  DEPENDS sail-can sail-plant sail-bench sail-firmware sail-vsl sail-calibrate
  TSAN_SOURCES test_bench_processes.cpp test_bench_hil.cpp test_sail_bench_lockstep.cpp
  TSAN_DEPENDS sail-bench sail-plant sail-firmware sail-vsl
  ONE_PROCESS CalibrateDrive)

# CI closed-loop checks: the standard scenarios in lockstep against bench/bands.json, and
# i24_morning twice: with the default firmware (rise and fall in regression bands around
# the bench's own figures, which miss the paper's) and with the paper's deployed timing
# (rise in the paper's band, fall in a regression band); both files say why.
add_test(NAME bench_check_standard_scenarios
  COMMAND sail-bench check step_up step_down lead_brake cut_in fault_acc_timeout)
add_test(NAME bench_check_i24_morning
  COMMAND sail-bench check i24_morning)
add_test(NAME bench_check_i24_morning_paper_deployment
  COMMAND sail-bench check i24_morning
    --firmware-config ${CMAKE_SOURCE_DIR}/firmware/configs/paper_deployment.json
    --bands ${CMAKE_SOURCE_DIR}/bench/bands_paper_deployment.json)
set_tests_properties(bench_check_standard_scenarios bench_check_i24_morning bench_check_i24_morning_paper_deployment
  PROPERTIES LABELS closed-loop TIMEOUT 300)

# The install rules: every program and the data its users read, and nothing of the tests.
add_test(NAME install_layout
  COMMAND ${CMAKE_COMMAND} -E env CMAKE=${CMAKE_COMMAND} bash ${CMAKE_CURRENT_SOURCE_DIR}/check_install.sh ${CMAKE_BINARY_DIR})
set_tests_properties(install_layout PROPERTIES LABELS integration TIMEOUT 120)

# The reduced safety sweep (bench/sweeps/safety_ci.json: 22 short runs of lead braking,
# cut-ins and a speed step) in the Release tree: no avoidable collision, a finite bound on
# the CBF gap's violation. The full sweep (bench/sweeps/safety.json) is run by hand (README).
if(CMAKE_BUILD_TYPE STREQUAL "Release" AND NOT SAIL_SANITIZE AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME bench_safety_sweep_ci
    COMMAND ${CMAKE_COMMAND} -DBENCH=$<TARGET_FILE:sail-bench>
      -DMATRIX=${CMAKE_SOURCE_DIR}/bench/sweeps/safety_ci.json
      -DOUT=${CMAKE_CURRENT_BINARY_DIR}/safety_sweep_ci -P ${CMAKE_CURRENT_SOURCE_DIR}/check_safety_sweep.cmake)
  set_tests_properties(bench_safety_sweep_ci PROPERTIES LABELS "sweep;closed-loop" TIMEOUT 300)
endif()

# The fault matrix (bench/faults/matrix.json): each fault alone and in pairs, in lockstep,
# each variant's expected fallback, log lines and invariants checked; the table in
# faults/faults.md of this folder (label faults; about 50 runs of 90 simulated s).
add_test(NAME bench_fault_matrix
  COMMAND sail-bench faults --out ${CMAKE_CURRENT_BINARY_DIR}/faults)
set_tests_properties(bench_fault_matrix PROPERTIES LABELS "faults;closed-loop" TIMEOUT 240)
