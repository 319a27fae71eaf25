# The bench's analysis and report library: synthetic series with known answers, CSV round
# trips, report.json determinism, report.html structure, the CI bands and their file.
file(GLOB SAIL_BENCH_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(sail_bench_tests ${SAIL_BENCH_TEST_SOURCES})
sail_test_pch(sail_bench_tests)
target_link_libraries(sail_bench_tests PRIVATE sail_bench nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_include_directories(sail_bench_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(sail_bench_tests PRIVATE
  SAIL_SHARED_DIR="${SAIL_SHARED_DIR}"
  SAIL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  SAIL_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
# The Chromium render check decodes the screenshot to look at its pixels when libpng is
# there; without it, it falls back to the PNG's size.
find_package(PNG QUIET)
if(PNG_FOUND)
  target_link_libraries(sail_bench_tests PRIVATE PNG::PNG)
  target_compile_definitions(sail_bench_tests PRIVATE SAIL_HAVE_PNG=1)
endif()
include(GoogleTest)
gtest_discover_tests(sail_bench_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
