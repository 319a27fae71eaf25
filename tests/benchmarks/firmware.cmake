# sail-bench-firmware (included from tests/benchmarks/CMakeLists.txt, and from
# tests/CMakeLists.txt in a cross build): SPEED -> ACC_CONTROL latency p50/p99 of the real
# shell loop on sim: and udp:// loopback, ACC_CONTROL period jitter, and the pure core's
# step time. A short ctest smoke run keeps it from rotting; the full figures:
# build/bin/sail-bench-firmware (10,000 cycles per transport, ~6 min).
add_executable(sail-bench-firmware ${CMAKE_CURRENT_LIST_DIR}/bench_firmware_latency.cpp)
target_link_libraries(sail-bench-firmware PRIVATE sail_firmware)
set_target_properties(sail-bench-firmware PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
add_test(NAME bench_firmware_smoke COMMAND sail-bench-firmware --cycles 30)
set_tests_properties(bench_firmware_smoke PROPERTIES LABELS bench-smoke TIMEOUT 120)
