# The plant fit: drive extraction from frames with known answers, and fits of synthetic
# drives simulated with known coefficients (recovered over several seeds). The controller
# fit: the lockstep bench's own telemetry, run in process (so it links sail_bench).
file(GLOB SAIL_CAL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(sail_calibration_tests ${SAIL_CAL_TEST_SOURCES})
sail_test_pch(sail_calibration_tests)
target_link_libraries(sail_calibration_tests PRIVATE sail_calibration sail_bench GTest::gtest GTest::gtest_main)
target_compile_definitions(sail_calibration_tests PRIVATE
  SAIL_SHARED_DIR="${SAIL_SHARED_DIR}"
  SAIL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
include(GoogleTest)
# COST: ctest -j starts these first. The recovery test is the longest of the suite (it
# profiles the dead time of four drives; a minute and more under the sanitizers), and
# started last it would be the whole run's tail.
gtest_discover_tests(sail_calibration_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit COST 1000)
