# The VSL feed's benchmarks: sail-bench-vsl (Google Benchmark: the snapshot build of 67
# gantries and 100,000 postings, target < 20 ms) and vsl_wrk.sh (wrk against sail-vsl
# serve and nginx serving the same bytes; run by hand, not by ctest).
add_executable(sail-bench-vsl ${CMAKE_CURRENT_LIST_DIR}/bench_vsl.cpp)
target_link_libraries(sail-bench-vsl PRIVATE sail_vsl sail_vsl_store benchmark::benchmark)
target_compile_definitions(sail-bench-vsl PRIVATE ${SAIL_BENCH_DEFINES})
set_target_properties(sail-bench-vsl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

add_test(NAME vsl_bench_smoke
  COMMAND $<TARGET_FILE:sail-bench-vsl> --benchmark_filter=^BM_SnapshotCore$ --benchmark_min_time=0.01)
set_tests_properties(vsl_bench_smoke PROPERTIES LABELS bench-smoke TIMEOUT 120)
