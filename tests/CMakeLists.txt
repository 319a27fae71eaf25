include(GoogleTest)

# One GoogleTest binary per folder (tests/<part>/ and tests/integration/), built from every
# *.cpp in it, so adding a test file needs no CMake edit. Each test knows where the reference
# data (SAIL_SHARED_DIR), the sources and the programs are, and finds the shared helpers
# (tests/support/) by name and another folder's helpers by path ("can/log_test_util.hpp"). ctest labels every test by its name after discovery
# (tests/labels.cmake).
#
#   sail_test_binary(NAME LIBS lib... [DEPENDS program...] [TSAN_SOURCES file... [TSAN_DEPENDS program...]]
#                    [PROPERTIES prop value...] [NO_UNITY] [ONE_PROCESS suite...])
#
# TSAN_SOURCES: the binary's files with tests that start threads, labelled tsan
# (tests/labels.cmake); TSAN_DEPENDS: the programs those tests run. A SAIL_TSAN tree builds
# such a binary from those files alone, depending on those programs alone, and target
# sail_tsan_tests builds them all (a quarter of the test files: the TSan step's budget).
#
# ONE_PROCESS: test suites whose SetUpTestSuite does the expensive work all their tests
# check (sail-calibrate's fit of a recorded drive): each runs as one ctest test
# (<folder>.<Suite>, --gtest_filter=<Suite>.*), so the work is done once, not once per
# test process.
#
# Each binary precompiles GoogleTest, nlohmann/json and the common standard headers once
# (about 2 s a file otherwise).
#
# The files of a binary are compiled eight at a time as one unity file (CMake's UNITY_BUILD):
# what they share (gtest's and nlohmann's templates, the standard library's) is instantiated
# and compiled once per eight files, a third less compile time (tests/vehicle_model at -O1:
# 63 s alone, 40 s in unity files). So the files of a binary must not define the same name in
# their anonymous namespaces (the shared helpers belong in a header). NO_UNITY: a binary
# whose files still do (vehicle_model, integration), compiled file by file.
#
# Test code is compiled at -O1 (-O0 in the sanitizer trees), whatever the tree's level: the
# libraries and programs under test keep the tree's own (-O3 Release, -O1 under the
# sanitizers), while the test files, most of the compile time (gtest's macros and the
# JSON and string templates they instantiate), gain nothing from -O3: half the compile time
# at -O1, and under ASan+UBSan -O0 halves it again (measured: tests/bench/test_bands.cpp
# 16 s at -O3, 9 s at -O1; 31 s at ASan -O1, 17 s at ASan -O0). -Wno-array-bounds and
# -Wno-stringop-overflow: GCC 12 raises false ones on std::string concatenations once they
# are inlined into gtest's code (GCC PR 105651, 105329); a test-code-only waiver, the
# libraries and programs keep both warnings.
function(sail_test_binary name)
  cmake_parse_arguments(PARSE_ARGV 1 T "NO_UNITY" "" "LIBS;DEPENDS;TSAN_SOURCES;TSAN_DEPENDS;PROPERTIES;ONE_PROCESS")
  set(tsan FALSE)
  if(SAIL_TSAN AND T_TSAN_SOURCES)
    set(tsan TRUE)
    list(TRANSFORM T_TSAN_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/ OUTPUT_VARIABLE sources)
  else()
    file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  endif()
  if(NOT sources)
    message(FATAL_ERROR "no test sources in ${CMAKE_CURRENT_SOURCE_DIR}")
  endif()
  add_executable(${name} ${sources})
  if(T_NO_UNITY OR NOT SAIL_UNITY)
    set_target_properties(${name} PROPERTIES UNITY_BUILD OFF)
  else()
    set_target_properties(${name} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${SAIL_TEST_UNITY_BATCH})
  endif()
  if(SAIL_SANITIZE OR SAIL_TSAN)
    target_compile_options(${name} PRIVATE -O0 -Wno-array-bounds -Wno-stringop-overflow)
  else()
    target_compile_options(${name} PRIVATE -O1 -Wno-array-bounds -Wno-stringop-overflow)
  endif()
  target_precompile_headers(${name} PRIVATE <gtest/gtest.h> <nlohmann/json.hpp> <filesystem> <string> <vector>)
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${SAIL_TESTS_DIR}/support ${SAIL_TESTS_DIR})
  target_compile_definitions(${name} PRIVATE
    SAIL_SHARED_DIR="${SAIL_SHARED_DIR}"
    SAIL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    SAIL_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  # Programs built with the sanitizers run fits about ten times slower: a test may then do
  # less of the same work (it says what it leaves to the Release tree).
  if(SAIL_SANITIZE OR SAIL_TSAN)
    target_compile_definitions(${name} PRIVATE SAIL_SANITIZED=1)
  endif()
  if(CMAKE_CROSSCOMPILING)
    list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " emulator)
    target_compile_definitions(${name} PRIVATE SAIL_TEST_EMULATOR="${emulator}")
  endif()
  if(tsan)
    add_dependencies(sail_tsan_tests ${name})
    if(T_TSAN_DEPENDS)
      add_dependencies(${name} ${T_TSAN_DEPENDS})
    endif()
  elseif(T_DEPENDS)
    add_dependencies(${name} ${T_DEPENDS})
  endif()
  set(properties "")
  if(T_PROPERTIES)
    set(properties PROPERTIES ${T_PROPERTIES})
  endif()
  # Test names start with the folder ("firmware.FwRamp.HoldsTheRate"): `ctest -R '^vsl\.'`
  # runs a part's tests, and the labels go by it.
  get_filename_component(folder ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  set(filter "")
  if(T_ONE_PROCESS AND NOT tsan)
    list(TRANSFORM T_ONE_PROCESS APPEND ".*" OUTPUT_VARIABLE suites)
    list(JOIN suites ":" suites)
    set(filter TEST_FILTER "-${suites}")
    foreach(suite IN LISTS T_ONE_PROCESS)
      add_test(NAME ${folder}.${suite} COMMAND ${name} --gtest_filter=${suite}.*)
      # The label labels.cmake would give its tests (it sees only the discovered ones).
      if(folder STREQUAL "integration" OR suite MATCHES "Integration")
        set_tests_properties(${folder}.${suite} PROPERTIES LABELS integration)
      else()
        set_tests_properties(${folder}.${suite} PROPERTIES LABELS unit)
      endif()
      if(T_PROPERTIES)
        set_tests_properties(${folder}.${suite} PROPERTIES ${T_PROPERTIES})
      endif()
    endforeach()
  endif()
  gtest_discover_tests(${name} TEST_PREFIX "${folder}." TEST_LIST SAIL_TESTS DISCOVERY_TIMEOUT 60 ${filter} ${properties})
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${SAIL_TESTS_DIR}/labels.cmake)
endfunction()
set(SAIL_TESTS_DIR ${CMAKE_CURRENT_SOURCE_DIR})
# Files per unity file (0: a binary's files all in one, which shows any clash of names).
set(SAIL_TEST_UNITY_BATCH 8 CACHE STRING "Test files compiled together as one unity file")
if(SAIL_TSAN)
  # The binaries with tests labelled tsan and the programs those run: what build-tsan builds
  # before `ctest -L tsan` (tools/sail test).
  add_custom_target(sail_tsan_tests)
endif()

# A folder per part, in the order the parts depend on each other.
add_subdirectory(text)
add_subdirectory(can)
add_subdirectory(corridor)
add_subdirectory(firmware)
add_subdirectory(cli)
if(SAIL_HOST_PARTS)
  add_subdirectory(vehicle_model)
  add_subdirectory(calibration)
  add_subdirectory(vsl)
  add_subdirectory(bench)
  # Across the parts: the programs, the peers our logs interoperate with, the closed loop.
  add_subdirectory(integration)
  add_subdirectory(fuzz)
  add_subdirectory(qemu)
endif()
if(CMAKE_CROSSCOMPILING)
  # The cross-built programs as the target runs them: the closed loop, the replay against
  # the host build's, and their dynamic dependencies.
  add_subdirectory(cross)
  # The firmware loop's latency on the target (no Google Benchmark needed).
  include(${CMAKE_CURRENT_SOURCE_DIR}/benchmarks/firmware.cmake)
endif()
if(SAIL_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
