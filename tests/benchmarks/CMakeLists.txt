# Benchmarks (SAIL_BENCHMARKS=ON): Google Benchmark programs and the log generator they
# and compare.sh share. They are not ctest tests; one quick smoke test (label
# bench-smoke) runs each program briefly so they cannot rot.
find_package(benchmark REQUIRED)

set(SAIL_BENCH_DEFINES
  SAIL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  SAIL_SHARED_DIR="${SAIL_SHARED_DIR}")

add_executable(sail-bench-genlog gen_rav4_log.cpp)
target_link_libraries(sail-bench-genlog PRIVATE sail_can CLI11::CLI11)
target_compile_definitions(sail-bench-genlog PRIVATE ${SAIL_BENCH_DEFINES})

add_executable(sail-bench-codec bench_codec.cpp)
target_link_libraries(sail-bench-codec PRIVATE sail_can benchmark::benchmark)
target_compile_definitions(sail-bench-codec PRIVATE ${SAIL_BENCH_DEFINES})

add_executable(sail-bench-plant bench_plant.cpp)
target_link_libraries(sail-bench-plant PRIVATE sail_vehicle_model benchmark::benchmark)

set_target_properties(sail-bench-genlog sail-bench-codec sail-bench-plant PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

add_test(NAME bench_smoke
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/smoke.sh
    $<TARGET_FILE:sail-bench-genlog> $<TARGET_FILE:sail-bench-codec> $<TARGET_FILE:sail-can>
    ${CMAKE_SOURCE_DIR}/dbc/toyota_rav4_tss2.dbc ${CMAKE_CURRENT_BINARY_DIR}/smoke)
set_tests_properties(bench_smoke PROPERTIES LABELS bench-smoke TIMEOUT 120)

# The firmware loop's latency, the VSL feed and the closed loop, each in its own file.
include(${CMAKE_CURRENT_SOURCE_DIR}/firmware.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/vsl.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/bench.cmake)
