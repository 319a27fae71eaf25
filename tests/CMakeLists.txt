include(GoogleTest)

# Unit tests: every tests/unit/*.cpp goes into one binary so adding a test file needs no
# CMake edit. Each test knows where the reference data and the binaries are.
file(GLOB SAIL_UNIT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
if(NOT SAIL_UNIT_SOURCES)
  message(FATAL_ERROR "no unit tests found in tests/unit")
endif()
# Every test file includes GoogleTest: each test binary parses it once, as a precompiled
# header, instead of once per file (about 1.4 s less per file; the unit tests' Release build
# went from 90 s to 76 s). Not for the integration and VSL test binaries: with it, GCC 12
# raises its false -Warray-bounds on their string concatenations.
function(sail_test_pch target)
  target_precompile_headers(${target} PRIVATE <gtest/gtest.h> <string> <vector>)
endfunction()

add_executable(sail_unit_tests ${SAIL_UNIT_SOURCES})
sail_test_pch(sail_unit_tests)
target_link_libraries(sail_unit_tests PRIVATE sail_can sail_vehicle_model sail_firmware_core nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main GTest::gmock)
target_include_directories(sail_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(sail_unit_tests PRIVATE
  SAIL_SHARED_DIR="${SAIL_SHARED_DIR}"
  SAIL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  SAIL_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
gtest_discover_tests(sail_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# Integration tests drive the built programs (sail-can, can-utils, python-can).
file(GLOB SAIL_INTEGRATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/*.cpp)
if(SAIL_INTEGRATION_SOURCES)
  add_executable(sail_integration_tests ${SAIL_INTEGRATION_SOURCES})
  target_link_libraries(sail_integration_tests PRIVATE sail_can nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
  target_include_directories(sail_integration_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(sail_integration_tests PRIVATE
    SAIL_SHARED_DIR="${SAIL_SHARED_DIR}"
    SAIL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    SAIL_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  # Programs built with the sanitizers run fits about ten times slower: a test may then do
  # less of the same work (it says what it leaves to the Release tree).
  if(SAIL_SANITIZE)
    target_compile_definitions(sail_integration_tests PRIVATE SAIL_SANITIZED=1)
  endif()
  add_dependencies(sail_integration_tests sail-can sail-plant)
  # The programs of the parts above the libraries, when they have landed.
  foreach(dep sail-bench sail-firmware sail-vsl sail-calibrate)
    if(TARGET ${dep})
      add_dependencies(sail_integration_tests ${dep})
    endif()
  endforeach()
  gtest_discover_tests(sail_integration_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS integration)
endif()

# Each part above the libraries keeps its tests in its own folder and binary
# (tests/firmware, tests/vsl, tests/bench), with its own CMakeLists.txt.
foreach(part firmware vsl bench calibration)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/vm/CMakeLists.txt)
  add_subdirectory(vm)
endif()
add_subdirectory(fuzz)
if(SAIL_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/benchmarks/CMakeLists.txt)
  add_subdirectory(benchmarks)
endif()

# CI closed-loop checks: the standard scenarios in lockstep against bench/bands.json, and
# i24_morning twice: with the default firmware (rise and fall in regression bands around
# the bench's own figures, which miss the paper's) and with the paper's deployed timing
# (rise in the paper's band, fall in a regression band); both files say why.
if(TARGET sail-bench)
  add_test(NAME bench_check_standard_scenarios
    COMMAND sail-bench check step_up step_down lead_brake cut_in fault_acc_timeout)
  add_test(NAME bench_check_i24_morning
    COMMAND sail-bench check i24_morning)
  add_test(NAME bench_check_i24_morning_paper_deployment
    COMMAND sail-bench check i24_morning
      --firmware-config ${CMAKE_SOURCE_DIR}/firmware_shim/configs/paper_deployment.json
      --bands ${CMAKE_SOURCE_DIR}/bench/bands_paper_deployment.json)
  set_tests_properties(bench_check_standard_scenarios bench_check_i24_morning bench_check_i24_morning_paper_deployment
    PROPERTIES LABELS closed-loop TIMEOUT 300)
endif()
