# sail-bench-lockstep (included from tests/benchmarks/CMakeLists.txt): the closed loop in
# lockstep, i24_morning (1,500 simulated s) as simulated seconds per wall second, without
# and with the recordings, and a sweep on one thread against two (the scaling ratio).
add_executable(sail-bench-lockstep ${CMAKE_CURRENT_LIST_DIR}/bench_lockstep.cpp)
target_link_libraries(sail-bench-lockstep PRIVATE sail_bench benchmark::benchmark)
set_target_properties(sail-bench-lockstep PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
add_test(NAME bench_lockstep_smoke COMMAND sail-bench-lockstep --benchmark_filter=Lockstep/60 --benchmark_min_time=0.001)
set_tests_properties(bench_lockstep_smoke PROPERTIES LABELS bench-smoke TIMEOUT 120)
